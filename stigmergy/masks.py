"""Action masks: which actions can change the world, in PettingZoo's convention.

A mask is one int8 per action id of ``Discrete(6 · n_deposit_levels)``: 1 where the
action is allowed, 0 where it is not. An action's motion decides (:func:`motion_masks`);
its deposit level does not, so a masked motion is masked at every level, and the same
deposit stays available through ``stay`` at that level.

========  ===============================================================================
motion    allowed when
========  ===============================================================================
stay      always: the one action that never changes the world, so a mask never empties
forward   the cell ahead is free: no wall, obstacle or robot there (the laser reads > 0);
          robots aiming at the same cell may still block each other
turns     always: the heading changes
grab      the robot carries nothing and a resource lies under it
drop      the robot carries a load and either delivers it (a target on the goal of its
          type) or can leave it (no resource lies under the robot)
========  ===============================================================================

Every other action is one the world would ignore: grabbing with a load or on an empty
cell, dropping with nothing or onto another resource, moving into a wall or a robot.
"""

from __future__ import annotations

import numpy as np

from stigmergy.config import ForagingConfig
from stigmergy.constants import HEADINGS, N_MOTIONS, Item, Motion
from stigmergy.dynamics import type_b_is_target
from stigmergy.types import WorldState


def motion_masks(state: WorldState, config: ForagingConfig) -> np.ndarray:
    """(n, 6) bool — which motions can change the world for each robot (module docstring)."""
    n = state.n_robots
    rows, cols = state.robot_pos[:, 0], state.robot_pos[:, 1]
    ahead = state.robot_pos + HEADINGS[state.robot_heading]
    loaded = state.robot_load >= 0
    lying = state.resource_at[rows, cols] >= 0
    kind = state.carried_type()
    is_target = (kind == Item.TYPE_A) | ((kind == Item.TYPE_B) & type_b_is_target(state, config))
    delivers = loaded & is_target & (state.goal[rows, cols] == kind)

    masks = np.ones((n, N_MOTIONS), dtype=bool)
    masks[:, Motion.FORWARD] = ~state.solid[ahead[:, 0], ahead[:, 1]] & (
        state.occupancy[ahead[:, 0], ahead[:, 1]] < 0
    )
    masks[:, Motion.GRAB] = ~loaded & lying
    masks[:, Motion.DROP] = loaded & (delivers | ~lying)
    return masks


def action_masks(state: WorldState, config: ForagingConfig) -> np.ndarray:
    """(n, 6 · n_deposit_levels) int8 — the mask of every action id, one row per robot."""
    return np.tile(motion_masks(state, config), (1, config.n_deposit_levels)).astype(np.int8)
