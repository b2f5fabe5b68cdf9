"""``random``: uniform random actions from the policy's own seeded generator."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from agents.base import Policy
from stigmergy.constants import N_MOTIONS, encode_action


class RandomPolicy(Policy):
    """Uniform random motion and deposit level each step."""

    name = "random"

    def act(self, observation: Mapping[str, np.ndarray]) -> int:
        self.behaviour = "random"
        levels = self.knowledge.n_deposit_levels
        return encode_action(self.rng.integers(N_MOTIONS), self.rng.integers(levels))
