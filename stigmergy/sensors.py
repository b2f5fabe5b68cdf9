"""The robots' sensors (paper §3–4), read for every robot at once after all moves.

Each sensor is a pure function of the world state (and, for the noisy ones, the
episode's sensor-noise generator) that returns one row per robot:

* laser range finder — free cells straight ahead before a wall, an obstacle or a
  robot, 0 … ``laser_range``, no error;
* colour sensors — a [green, blue] pair, 0 … 10, of what lies under the robot,
  with Gaussian noise of ``colour_noise`` of full scale;
* thermal sensor — the 3×3 cells in front of the robot, turned with its heading,
  rows far to near and columns left to right, each with ±``thermal_noise``
  multiplicative noise. A cell hidden from the robot by a wall or an obstacle
  reads 0, so a resource behind an obstacle goes unseen (paper §4);
* pheromone sensor — the robot's own field and the sum of the others' fields in a
  ``(2r+1)²`` window centred on it, turned with its heading (row 0 ahead).

Egocentric grids use the robot's forward step ``f`` and its right-hand step ``r``
(the heading turned 90° clockwise); the cell at row ``i``, column ``j`` is
``pos + d_i·f + c_j·r``. For a diagonal heading these cells form a diamond, the
grid's version of a turned square.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from stigmergy.constants import COLOUR_FULL_SCALE, COLOUR_SIGNATURES, HEADINGS, N_HEADINGS, Surface
from stigmergy.pheromone import dense_stack
from stigmergy.types import WorldState

THERMAL_DEPTH = 3


@lru_cache(maxsize=16)
def egocentric_offsets(ahead: tuple[int, ...], across: tuple[int, ...]) -> np.ndarray:
    """(8, len(ahead) * len(across), 2) int64 cell offsets per heading, row-major."""
    forward = HEADINGS
    right = HEADINGS[(np.arange(N_HEADINGS) + 2) % N_HEADINGS]
    d = np.repeat(np.array(ahead), len(across))
    c = np.tile(np.array(across), len(ahead))
    offsets = d[None, :, None] * forward[:, None, :] + c[None, :, None] * right[:, None, :]
    offsets.setflags(write=False)
    return offsets


def laser_offsets(laser_range: int) -> np.ndarray:
    """(8, laser_range, 2) — the cells the laser looks at, nearest first."""
    return egocentric_offsets(tuple(range(1, laser_range + 1)), (0,))


def thermal_offsets() -> np.ndarray:
    """(8, 9, 2) — the thermal cells, rows far to near, columns left to right."""
    return egocentric_offsets(tuple(range(THERMAL_DEPTH, 0, -1)), (-1, 0, 1))


def window_offsets(radius: int) -> np.ndarray:
    """(8, (2r+1)², 2) — the pheromone window, row 0 ahead, columns left to right."""
    span = tuple(range(-radius, radius + 1))
    return egocentric_offsets(span[::-1], span)


def _gather_cells(state: WorldState, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of ``pos + offsets[heading]`` per robot, clipped to the grid.

    Clipping is exact here: every border cell is a wall, solid and without heat or
    pheromone, and any cell beyond it reads the same as the wall itself.
    """
    height, width = state.solid.shape
    cells = state.robot_pos[:, None, :] + offsets[state.robot_heading]
    return cells[..., 0].clip(0, height - 1), cells[..., 1].clip(0, width - 1)


def laser(state: WorldState, laser_range: int) -> np.ndarray:
    """(n,) int64 — free cells ahead before the first wall, obstacle or robot."""
    offsets = laser_offsets(laser_range)
    rows, cols = _gather_cells(state, offsets)
    hit = state.solid[rows, cols] | (state.occupancy[rows, cols] >= 0)
    return np.where(hit.any(axis=1), hit.argmax(axis=1), laser_range).astype(np.int64)


def surface_under(state: WorldState) -> np.ndarray:
    """(n,) int64 Surface code of each robot's cell; a resource hides the goal."""
    rows, cols = state.robot_pos[:, 0], state.robot_pos[:, 1]
    resource = state.resource_at[rows, cols]
    lying = np.where(resource >= 0, state.resource_type[np.maximum(resource, 0)], 0)
    goal = state.goal[rows, cols].astype(np.int64)
    goal_surface = np.where(goal > 0, goal + (Surface.GOAL_A - 1), Surface.FLOOR)
    return np.where(lying > 0, lying, goal_surface).astype(np.int64)


def colour_noise(noise: float, rng: np.random.Generator, n_robots: int) -> np.ndarray:
    """(n, 2) float64 Gaussian noise of the colour sensors, ``noise`` of full scale."""
    return rng.normal(0.0, noise * COLOUR_FULL_SCALE, size=(n_robots, 2))


def colour(surface: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """(n, 2) float32 [green, blue] readings of the given surfaces plus ``noise`` (n, 2)."""
    noisy = COLOUR_SIGNATURES[surface] + noise
    return noisy.clip(0.0, COLOUR_FULL_SCALE).astype(np.float32)


def classify_colour(reading: np.ndarray) -> np.ndarray:
    """Surface codes from [green, blue] readings, by the paper's thresholds.

    Both sensors above a third of full scale means a goal (the paper's half-scale
    threshold, lowered so that the goals' mixed colours clear it with noise); the
    stronger channel tells which goal. Otherwise one channel above half scale is a
    resource of that colour.

    Args:
        reading: (..., 2) array of [green, blue].

    Returns:
        (...) int64 array of :class:`~stigmergy.constants.Surface` values.
    """
    reading = np.asarray(reading, dtype=np.float64)
    green, blue = reading[..., 0], reading[..., 1]
    half, third = COLOUR_FULL_SCALE / 2, COLOUR_FULL_SCALE / 3
    goal = (green > third) & (blue > third)
    return np.select(
        [goal & (green >= blue), goal, green > half, blue > half],
        [Surface.GOAL_A, Surface.GOAL_B, Surface.TYPE_A, Surface.TYPE_B],
        default=Surface.FLOOR,
    ).astype(np.int64)


@lru_cache(maxsize=1)
def thermal_sightlines() -> np.ndarray:
    """(8, 9, S, 2) offsets of the cells between the robot and each thermal cell.

    Sampled like :func:`stigmergy.heat.line_of_sight`; padded with the robot's own
    cell, which is never solid.
    """
    offsets = thermal_offsets()
    steps = 2 * THERMAL_DEPTH
    t = np.arange(1, steps) / steps
    between = np.rint(t[None, None, :, None] * offsets[:, :, None, :]).astype(np.int64)
    # The cell itself is not in the way of its own reading.
    own = (between == offsets[:, :, None, :]).all(axis=-1)
    between[own] = 0
    between.setflags(write=False)
    return between


def thermal_noise(noise: float, rng: np.random.Generator, n_robots: int) -> np.ndarray | None:
    """(n, 9) float64 factors in ``1 ± noise`` of the thermal cells; None without noise."""
    if not noise:
        return None
    return rng.uniform(1.0 - noise, 1.0 + noise, size=(n_robots, THERMAL_DEPTH * 3))


def pheromone_noise(
    noise: float, rng: np.random.Generator, n_robots: int, cells: int
) -> np.ndarray | None:
    """(n, cells) float64 factors in ``1 ± noise`` of one pheromone window's cells;
    None without noise."""
    if not noise:
        return None
    return rng.uniform(1.0 - noise, 1.0 + noise, size=(n_robots, cells))


def noisy_window(window: np.ndarray, noise: np.ndarray | None) -> np.ndarray:
    """(n, k, k) float32 ``window`` times its factors (``noise`` (n, k²)), computed in
    float64 as the compiled engine does; the window itself without noise."""
    if noise is None:
        return window
    return (window.astype(np.float64) * noise.reshape(window.shape)).astype(np.float32)


def thermal(state: WorldState, noise: np.ndarray | None) -> np.ndarray:
    """(n, 3, 3) float32 heat ahead; rows far to near, columns left to right.

    Args:
        state: The world.
        noise: (n, 9) factors from :func:`thermal_noise`, or None.
    """
    offsets = thermal_offsets()
    rows, cols = _gather_cells(state, offsets)
    heat = state.heat[rows, cols]
    sight = thermal_sightlines()[state.robot_heading]  # (n, 9, S, 2)
    height, width = state.solid.shape
    between = state.robot_pos[:, None, None, :] + sight
    hidden = state.solid[
        between[..., 0].clip(0, height - 1), between[..., 1].clip(0, width - 1)
    ].any(axis=2)
    heat = np.where(hidden, 0.0, heat)
    if noise is not None:
        heat = heat * noise
    return heat.reshape(-1, THERMAL_DEPTH, 3).astype(np.float32)


def pheromone_window(state: WorldState, radius: int) -> tuple[np.ndarray, np.ndarray]:
    """Own and others' pheromone around each robot.

    Returns:
        own: (n, k, k) float32, k = 2·radius + 1 — the robot's own field.
        others: (n, k, k) float32 — the sum of every other robot's field.
    """
    offsets = window_offsets(radius)
    rows, cols = _gather_cells(state, offsets)  # (n, k²)
    n, side = state.n_robots, 2 * radius + 1
    every = dense_stack(state.pheromone)[:, rows, cols]  # (fields, n, k²)
    own = every[np.arange(n), np.arange(n)]
    every[np.arange(n), np.arange(n)] = 0.0  # a fresh gather: leave each robot's own out
    others = every.sum(axis=0, dtype=np.float64).astype(np.float32)
    return own.reshape(n, side, side), others.reshape(n, side, side)


def laser_on_robot(state: WorldState, laser_range: int) -> np.ndarray:
    """(n,) bool — whether the laser's first hit within range is a robot (not a wall or
    an obstacle): what the robot sees as an obstacle is another robot."""
    rows, cols = _gather_cells(state, laser_offsets(laser_range))
    solid = state.solid[rows, cols]
    robot = state.occupancy[rows, cols] >= 0
    hit = solid | robot
    first = hit.argmax(axis=1)
    index = np.arange(len(first))
    return hit.any(axis=1) & robot[index, first] & ~solid[index, first]
