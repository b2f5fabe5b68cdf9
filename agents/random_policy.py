"""``random``: uniform random actions from the policy's own seeded generator.

:class:`RandomPolicy` drives one robot; :class:`RandomBatch`, its batched form, draws
every robot's action in one compiled call and gives each robot exactly the actions
its own ``RandomPolicy`` would: it advances copies of the robots' own PCG64
generators (:mod:`stigmergy.draws`) through the same bounded draws, in the
same order. A whole-episode test holds the two equal.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from agents.base import Policy
from agents.batch import BatchPolicy
from stigmergy import draws
from stigmergy.constants import N_MOTIONS, encode_action


class RandomPolicy(Policy):
    """Uniform random motion and deposit level each step; with an ``action_mask`` in the
    observation (``action_masks=True``), uniform over the actions it allows."""

    name = "random"
    batched = "agents.random_policy:RandomBatch"

    def act(self, observation: Mapping[str, np.ndarray]) -> int:
        self.behaviour = "random"
        mask = observation.get("action_mask")
        if mask is not None:
            allowed = np.flatnonzero(mask)
            return int(allowed[self.rng.integers(len(allowed))])
        levels = self.knowledge.n_deposit_levels
        return encode_action(self.rng.integers(N_MOTIONS), self.rng.integers(levels))


class RandomBatch(BatchPolicy):
    """:class:`RandomPolicy` for many robots at once, with the same draws per robot.

    Generators other than PCG64 (numpy's default) are drawn from in Python, one robot
    at a time, with the same result.
    """

    name = "random"
    behaviours = ("random",)

    def on_reset(self) -> None:
        self._levels = self.knowledge[0].n_deposit_levels if self.n_robots else 1
        try:
            self._states = draws.pack(self.rngs)
        except ValueError:
            self._states = None

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        actions = np.empty(self.n_robots, dtype=np.int64)
        mask = observations.get("action_mask")
        if mask is not None and (np.asarray(mask).sum(axis=1) == 0).any():
            raise ValueError("an action_mask allows no action")
        if self._states is None:
            return self._act_in_python(mask, actions)
        masks = _NO_MASK if mask is None else np.ascontiguousarray(mask, dtype=np.int8)
        _draw_actions(self._states, self._levels, masks, actions)
        return actions

    def kernel(self) -> tuple[object, tuple] | None:
        """``(act, state)``: the compiled step, called as ``act(state, readings,
        actions_out, codes_out)`` (the convention of :mod:`agents.compiled_reactive`: every
        sensor's reading array, none of which it reads), and its state."""
        if self._states is None:
            return None
        return _random_kernel, (self._states, np.int64(self._levels))

    def sync_generators(self) -> None:
        """Bring the robots' generators up to the compiled draws (after :meth:`kernel` use)."""
        if self._states is not None:
            draws.unpack(self._states, self.rngs)

    def _act_in_python(self, mask: np.ndarray | None, out: np.ndarray) -> np.ndarray:
        for i, rng in enumerate(self.rngs):
            if mask is not None:
                allowed = np.flatnonzero(mask[i])
                out[i] = allowed[rng.integers(len(allowed))]
            else:
                out[i] = encode_action(rng.integers(N_MOTIONS), rng.integers(self._levels))
        return out


_NO_MASK = np.zeros((0, 0), dtype=np.int8)


@njit(cache=True, nogil=True)
def _draw_actions(states, n_levels, masks, actions):
    """Every robot's action, drawn from its generator's state as ``RandomPolicy.act``
    draws it: a motion then a level, or one of the actions its mask allows."""
    for i in range(states.shape[0]):
        if masks.shape[0] > 0:
            allowed = np.flatnonzero(masks[i])
            actions[i] = allowed[draws.integers(states[i], 0, allowed.size)]
        else:
            motion = draws.integers(states[i], 0, N_MOTIONS)
            level = draws.integers(states[i], 0, n_levels)
            actions[i] = motion + N_MOTIONS * level


@njit(cache=True, nogil=True)
def _random_kernel(state, readings, actions, codes):
    states, n_levels = state
    _draw_actions(states, n_levels, _NO_MASK, actions)
