"""``random``: uniform random actions from the policy's own seeded generator.

:class:`RandomPolicy` drives one robot; :class:`RandomBatch`, its batched form, draws
every robot's action in one compiled call and gives each robot exactly the actions
its own ``RandomPolicy`` would: the same generator, the same values, in the same
order. It reads each generator's raw 64-bit words in blocks and maps them to
integers as ``Generator.integers`` does (PCG64's 32-bit halves, low half first,
through Lemire's multiply-and-reject bounded draw); a whole-episode test holds the
two equal.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from agents.base import Policy
from agents.batch import BatchPolicy
from stigmergy.constants import N_MOTIONS, encode_action

#: 32-bit words read ahead per robot and refill (two per 64-bit draw of the generator).
_WORDS = 1024
#: Words a robot must have left before a step: far more than one step's two draws need.
_MARGIN = 64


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
    """:class:`RandomPolicy` for many robots at once, with the same draws per robot."""

    name = "random"
    behaviours = ("random",)

    def on_reset(self) -> None:
        n = self.n_robots
        self._levels = self.knowledge[0].n_deposit_levels if n else 1
        # Only PCG64's layout of 32-bit draws is mirrored; other generators draw in Python.
        self._exact = all(type(rng.bit_generator) is np.random.PCG64 for rng in self.rngs)
        self._exact = self._exact and not any(
            rng.bit_generator.state["has_uint32"] for rng in self.rngs
        )
        self._words = np.zeros((n, _WORDS), dtype=np.uint32)
        self._cursor = np.full(n, _WORDS, dtype=np.int64)  # every buffer empty
        self._end = np.full(n, _WORDS, dtype=np.int64)

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        actions = np.empty(self.n_robots, dtype=np.int64)
        mask = observations.get("action_mask")
        if not self._exact:
            return self._act_in_python(observations, actions)
        if mask is not None and (np.asarray(mask).sum(axis=1) == 0).any():
            raise ValueError("an action_mask allows no action")
        self._refill(self._end - self._cursor < _MARGIN)
        masks = _NO_MASK if mask is None else np.ascontiguousarray(mask, dtype=np.int8)
        while not _draw_actions(self._words, self._cursor, self._end, self._levels, masks, actions):
            self._refill(np.ones(self.n_robots, dtype=bool))  # a run of rejections: read on
        return actions

    def _refill(self, robots: np.ndarray) -> None:
        """Move the unread words of ``robots`` to the front and read their generators on."""
        for i in np.flatnonzero(robots).tolist():
            left = int(self._end[i] - self._cursor[i])
            self._words[i, :left] = self._words[i, self._cursor[i] : self._end[i]]
            fresh = (_WORDS - left) // 2
            raw = self.rngs[i].bit_generator.random_raw(fresh).astype("<u8")
            self._words[i, left : left + 2 * fresh] = raw.view("<u4")
            self._cursor[i], self._end[i] = 0, left + 2 * fresh

    def _act_in_python(self, observations: Mapping[str, np.ndarray], out: np.ndarray) -> np.ndarray:
        mask = observations.get("action_mask")
        for i, rng in enumerate(self.rngs):
            if mask is not None:
                allowed = np.flatnonzero(mask[i])
                out[i] = allowed[rng.integers(len(allowed))]
            else:
                out[i] = encode_action(rng.integers(N_MOTIONS), rng.integers(self._levels))
        return out


_NO_MASK = np.zeros((0, 0), dtype=np.int8)


@njit(cache=True, nogil=True)
def _bounded(words, cursor, end, highest):
    """A uniform integer in ``0 … highest`` from the words at ``cursor`` (Lemire's
    method, as numpy's ``integers`` for a range below 2³²), and the new cursor; the
    cursor is -1 when the words ran out first."""
    none, out = np.int64(0), np.int64(-1)
    if highest == 0:
        return none, np.int64(cursor)  # numpy draws nothing for a one-value range
    span = np.uint64(highest) + np.uint64(1)
    low_bits = np.uint64(0xFFFFFFFF)
    if cursor >= end:
        return none, out
    product = np.uint64(words[cursor]) * span
    cursor += 1
    leftover = product & low_bits
    if leftover < span:
        threshold = (low_bits - np.uint64(highest)) % span
        while leftover < threshold:
            if cursor >= end:
                return none, out
            product = np.uint64(words[cursor]) * span
            cursor += 1
            leftover = product & low_bits
    return np.int64(product >> np.uint64(32)), np.int64(cursor)


@njit(cache=True, nogil=True)
def _draw_actions(words, cursor, end, n_levels, masks, actions):
    """Every robot's action, drawn as ``RandomPolicy.act`` draws it; False (and no
    cursor moved) when some robot's words ran out, so that the caller reads on and
    draws the step again."""
    n = words.shape[0]
    after = cursor.copy()
    for i in range(n):
        c = cursor[i]
        if masks.shape[0] > 0:
            allowed = np.flatnonzero(masks[i])
            pick, c = _bounded(words[i], c, end[i], allowed.size - 1)
            if c < 0:
                return False
            actions[i] = allowed[pick]
        else:
            motion, c = _bounded(words[i], c, end[i], N_MOTIONS - 1)
            if c < 0:
                return False
            level, c = _bounded(words[i], c, end[i], n_levels - 1)
            if c < 0:
                return False
            actions[i] = motion + N_MOTIONS * level
        after[i] = c
    cursor[:] = after
    return True
