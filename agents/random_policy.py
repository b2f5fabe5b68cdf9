"""``random``: uniform random actions from each robot's own seeded generator.

One definition, compiled (:mod:`agents.compiled_policy`): each step a robot draws a motion
then a deposit level, uniformly, from its own generator, the numbers numpy's
``Generator`` of that robot gives; with an ``action_mask`` in the observation
(``action_masks=True``), one of the actions the mask allows. Generators other than PCG64
(numpy's default) are drawn from in Python, with the same result.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit

from agents.compiled_policy import CompiledPolicy
from stigmergy import draws
from stigmergy.constants import N_MOTIONS, encode_action
from stigmergy.knowledge import Knowledge


@njit(nogil=True)
def decide(robot, params, sensed, rng):
    """A motion, then a deposit level, each uniform."""
    motion = draws.integers(rng, 0, N_MOTIONS)
    level = draws.integers(rng, 0, params.n_levels)
    return motion + N_MOTIONS * level, 0


@njit(cache=True, nogil=True)
def _masked(rng_states, masks, actions) -> None:
    """Each robot's action, uniform over those its mask allows."""
    for i in range(rng_states.shape[0]):
        allowed = np.flatnonzero(masks[i])
        actions[i] = allowed[draws.integers(rng_states[i], 0, allowed.size)]


class RandomPolicy(CompiledPolicy):
    """Uniform random motion and deposit level each step (see the module docstring)."""

    name = "random"
    behaviours = ("random",)
    derived = (("n_levels", np.int64),)
    decide = decide

    def derive(self, values: Mapping[str, Any], knowledge: Knowledge) -> dict[str, Any]:
        return {"n_levels": knowledge.n_deposit_levels}

    def prepare_reset(self) -> None:
        #: Whether the robots' generators are PCG64 (drawn compiled) or not (in Python).
        self.compiled = all(
            rng.bit_generator.state.get("bit_generator") == "PCG64" for rng in self.rngs
        )
        if self.compiled:
            super().prepare_reset()
        else:
            self.state, self.actions = (), np.zeros(self.n_robots, dtype=np.int64)

    def kernel(self) -> tuple[Any, tuple] | None:
        return super().kernel() if self.compiled else None

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        mask = observations.get("action_mask")
        if mask is not None and (np.asarray(mask).sum(axis=1) == 0).any():
            raise ValueError("an action_mask allows no action")
        if not self.compiled:
            return self._act_in_python(mask)
        if mask is None:
            return super().act_batch(observations)
        _masked(self.rng_states, np.ascontiguousarray(mask, dtype=np.int8), self.actions)
        return self.actions.copy()

    def act_one(self, observation: Mapping[str, np.ndarray]) -> int:
        if "action_mask" in observation or not self.compiled:
            rows = {key: np.asarray(value)[None] for key, value in observation.items()}
            return int(self.act_batch(rows)[0])
        return super().act_one(observation)

    def sync_generators(self) -> None:
        if self.compiled:
            super().sync_generators()

    def _act_in_python(self, mask: np.ndarray | None) -> np.ndarray:
        levels = self.knowledge[0].n_deposit_levels
        for i, rng in enumerate(self.rngs):
            if mask is not None:
                allowed = np.flatnonzero(mask[i])
                self.actions[i] = allowed[rng.integers(len(allowed))]
            else:
                self.actions[i] = encode_action(rng.integers(N_MOTIONS), rng.integers(levels))
        return self.actions.copy()
