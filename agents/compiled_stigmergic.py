"""``stigmergic`` compiled over all its robots: :class:`StigmergicBatch`.

:class:`StigmergicBatch` is the batched twin of :class:`agents.stigmergic.StigmergicPolicy`
and of the controls built on it (``no_pheromone``, ``no_own_trail``, ``no_avoidance``,
``no_return_trail``, ``no_recruitment``: the same class with one switch off): the same
parameters, checked the same way, and for every robot the same actions (deposit level
included) and behaviour labels as a ``StigmergicPolicy`` reset with that robot's
generator and knowledge, step for step over whole episodes
(``tests/agents/test_compiled_stigmergic.py``). The Python policy stays the readable
reference.

It is :class:`~agents.compiled_reactive.ReactiveBatch` with the stigmergic rules' columns
set: the one compiled step ``act_all`` runs both, the pheromone rules
(:mod:`agents.compiled.stigmergic_rules`) reading the observation's pheromone windows,
which every kernel receives (the kernel contract is in :mod:`agents.compiled_reactive`).
"""

from __future__ import annotations

import numpy as np

from agents.compiled import layout
from agents.compiled_reactive import ReactiveBatch
from agents.stigmergic import StigmergicPolicy

#: Parameters of StigmergicPolicy beyond ReactivePolicy's: the compiled rules implement
#: all of them.
_STIGMERGIC_PARAMS = frozenset(
    {
        "travel_level", "trail_level", "sense_pheromone", "avoid_own", "avoid_others",
        "shared_lanes", "follow_trail", "recruit", "avoid_threshold", "covered_run",
        "follow_threshold", "follow_ratio", "recruit_threshold", "recruit_cooldown",
        "recruit_distance",
    }
)  # fmt: skip


class StigmergicBatch(ReactiveBatch):
    """``stigmergic`` for many robots at once, compiled; see the module docstring.

    Args:
        **params: The parameters of :class:`~agents.stigmergic.StigmergicPolicy`, with
            its defaults and its checks (a bad value raises the same ``ValueError``).

    Raises:
        ValueError: for a parameter the compiled rules do not implement (the reactive
            robot's switches to other readings of the paper: see
            :meth:`~agents.compiled_reactive.ReactiveBatch.supports`).
    """

    name = "stigmergic"
    behaviours = layout.LABELS
    reference_class = StigmergicPolicy
    compiled_params = ReactiveBatch.compiled_params | _STIGMERGIC_PARAMS

    def set_parameters(self, params: np.ndarray, thresholds: np.ndarray) -> None:
        reference = self.reference
        params[layout.P_SENSE] = reference.sense_pheromone
        params[layout.P_AVOID_OWN] = reference.avoid_own
        params[layout.P_AVOID_OTHERS] = reference.avoid_others
        params[layout.P_SHARED_LANES] = reference.use_shared_lanes
        params[layout.P_FOLLOW_TRAIL] = reference.follow_trail
        params[layout.P_RECRUIT] = reference.recruit
        params[layout.P_TRAVEL_LEVEL] = reference.travel_level
        params[layout.P_TRAIL_LEVEL] = reference._trail  # the level on_reset resolved
        params[layout.P_COVERED_RUN] = reference.covered_run
        params[layout.P_RECRUIT_COOLDOWN] = reference.recruit_cooldown
        params[layout.P_RECRUIT_DISTANCE] = reference.recruit_distance
        thresholds[layout.T_AVOID] = reference.avoid_threshold
        thresholds[layout.T_FOLLOW] = reference.follow_threshold
        thresholds[layout.T_FOLLOW_RATIO] = reference.follow_ratio
        thresholds[layout.T_RECRUIT] = reference.recruit_threshold
