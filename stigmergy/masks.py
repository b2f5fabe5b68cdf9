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
    return motion_masks_of(
        state.solid, state.occupancy, state.resource_at, state.goal, state.resource_type,
        state.robot_pos, state.robot_heading, state.robot_load,
        np.asarray(type_b_is_target(state, config)),
    )  # fmt: skip


def motion_masks_of(
    solid: np.ndarray, occupancy: np.ndarray, resource_at: np.ndarray, goal: np.ndarray,
    resource_type: np.ndarray, robot_pos: np.ndarray, robot_heading: np.ndarray,
    robot_load: np.ndarray, type_b_target: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """:func:`motion_masks` of the world's arrays, with any leading world axes ``…``: the
    grids ``(…, H, W)``, ``resource_type`` ``(…, N)``, ``robot_pos`` ``(…, n, 2)``, the
    other robot arrays ``(…, n)`` and ``type_b_target`` ``(…)`` bool; returns
    ``(…, n, 6)`` bool."""
    width = solid.shape[-1]

    def at(grid: np.ndarray, cells: np.ndarray) -> np.ndarray:
        flat = grid.reshape(*grid.shape[:-2], -1)
        return np.take_along_axis(flat, cells[..., 0] * width + cells[..., 1], axis=-1)

    ahead = robot_pos + HEADINGS[robot_heading]
    loaded = robot_load >= 0
    lying = at(resource_at, robot_pos) >= 0
    carried = np.take_along_axis(resource_type, np.maximum(robot_load, 0), axis=-1)
    kind = np.where(loaded, carried, 0)
    is_target = (kind == Item.TYPE_A) | ((kind == Item.TYPE_B) & type_b_target[..., None])
    delivers = loaded & is_target & (at(goal, robot_pos) == kind)

    masks = np.ones((*robot_load.shape, N_MOTIONS), dtype=bool)
    masks[..., Motion.FORWARD] = ~at(solid, ahead) & (at(occupancy, ahead) < 0)
    masks[..., Motion.GRAB] = ~loaded & lying
    masks[..., Motion.DROP] = loaded & (delivers | ~lying)
    return masks


def action_masks(state: WorldState, config: ForagingConfig) -> np.ndarray:
    """(n, 6 · n_deposit_levels) int8 — the mask of every action id, one row per robot."""
    return np.tile(motion_masks(state, config), (1, config.n_deposit_levels)).astype(np.int8)
