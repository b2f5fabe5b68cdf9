"""The world's data: a static layout and the state that changes every step.

Grids include the surrounding walls, so an arena of ``height × width`` cells is held
in arrays of shape ``(H, W) = (height + 2, width + 2)`` and arena cells have
coordinates ``1 … height`` and ``1 … width``. Every border cell is solid, carries no
heat and no pheromone, which lets sensors clip their look-ups to the grid instead
of testing bounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from stigmergy.constants import Item
from stigmergy.counters import Counter

if TYPE_CHECKING:
    from stigmergy.tiles import TiledFields


@dataclass(frozen=True)
class WorldLayout:
    """Everything an episode starts from; generated from the seed or drawn by hand.

    Attributes:
        solid: (H, W) bool — walls and obstacles.
        goal: (H, W) int8 — the resource type a goal cell accepts (1 A, 2 B), 0 elsewhere.
        resource_pos: (N, 2) int64 — (row, col) of each resource.
        resource_type: (N,) int8 — 1 type A, 2 type B.
        robot_pos: (n, 2) int64 — start cell of each robot.
        robot_heading: (n,) int64 — start heading of each robot, 0..7.
    """

    solid: np.ndarray
    goal: np.ndarray
    resource_pos: np.ndarray
    resource_type: np.ndarray
    robot_pos: np.ndarray
    robot_heading: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.solid.shape  # type: ignore[return-value]


@dataclass
class WorldState:
    """The mutable state of one episode, owned by the environment.

    Attributes:
        solid: (H, W) bool — walls and obstacles (static).
        goal: (H, W) int8 — goal type per cell (static).
        resource_type: (N,) int8 — 1 A, 2 B.
        resource_status: (N,) int8 — a :class:`~stigmergy.constants.ResourceStatus`.
        resource_at: (H, W) int64 — index of the resource lying on a cell, -1 for none.
        robot_pos: (n, 2) int64 — current cell of each robot.
        robot_heading: (n,) int64 — heading 0..7 (0 north, clockwise).
        robot_load: (n,) int64 — index of the carried resource, -1 for none.
        occupancy: (H, W) int64 — index of the robot on a cell, -1 for none.
        heat: (H, W) float64 — heat field of the resources on the floor.
        pheromone: (n, H, W) float32 — one pheromone field per robot; on large arenas
            a :class:`~stigmergy.tiles.TiledFields` holding the same values (read
            either with :func:`stigmergy.pheromone.dense_stack`).
        blocked: (n,) bool — whether each robot's last forward move was blocked.
        counters: (n, N_COUNTERS) int64 — cumulative per-robot counters, one column
            per :class:`~stigmergy.counters.Counter`.
        odometry: (n, 2) int64 — where each robot's odometry puts it: (row, col)
            offset from its start cell, by its recorded steps (exact unless
            ``odometry_drift``; see :func:`stigmergy.dynamics.record_odometry`).
        works_for: (n,) int64 — steps each robot still works; a robot at 0 has
            failed (:func:`stigmergy.dynamics.hold_failed`).
        step: steps taken in this episode.
    """

    solid: np.ndarray
    goal: np.ndarray
    resource_type: np.ndarray
    resource_status: np.ndarray
    resource_at: np.ndarray
    robot_pos: np.ndarray
    robot_heading: np.ndarray
    robot_load: np.ndarray
    occupancy: np.ndarray
    heat: np.ndarray
    pheromone: np.ndarray | TiledFields
    blocked: np.ndarray
    counters: np.ndarray
    odometry: np.ndarray
    works_for: np.ndarray
    step: int = 0

    @property
    def n_robots(self) -> int:
        return len(self.robot_pos)

    def carried_type(self) -> np.ndarray:
        """(n,) int64 — type of what each robot carries, 0 for nothing."""
        load = self.robot_load
        return np.where(load >= 0, self.resource_type[np.maximum(load, 0)], 0).astype(np.int64)

    def delivered(self, resource_type: int) -> int:
        """Resources of ``resource_type`` (1 A, 2 B) delivered so far, by all robots."""
        column = Counter.DELIVERIES_A + resource_type - Item.TYPE_A
        return int(self.counters[:, column].sum())
