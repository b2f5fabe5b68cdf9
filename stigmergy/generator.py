"""Random worlds, generated from a seeded generator alone.

Obstacles keep a free ring of one cell to the walls and to each other, so the free
cells always form one 4-connected region (checked once more by a compiled flood
fill, which a test holds to :func:`scipy.ndimage.label`). Goals are straight runs of
cells along a wall; resources and robots sit on distinct free non-goal cells.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numba import njit

from stigmergy.config import ForagingConfig
from stigmergy.constants import CARDINAL_HEADINGS, Item
from stigmergy.types import WorldLayout

#: Random obstacle draws before the lattice fallback, which bounds the time a dense
#: world takes (well under a second); sparse worlds place theirs within far fewer.
_MAX_OBSTACLE_TRIES = 20_000
_CARDINAL = np.array(CARDINAL_HEADINGS, dtype=np.int64)


def generate_layout(config: ForagingConfig, rng: np.random.Generator) -> WorldLayout:
    """Draw a world for ``config``.

    Args:
        config: The world parameters.
        rng: The episode's world-generation stream; nothing else is read.

    Returns:
        A layout whose grids have shape ``(height + 2, width + 2)``.
    """
    shape = (config.height + 2, config.width + 2)
    solid = np.zeros(shape, dtype=bool)
    solid[0, :] = solid[-1, :] = solid[:, 0] = solid[:, -1] = True
    for top, left in _obstacle_corners(config, rng):
        solid[top : top + config.obstacle_size, left : left + config.obstacle_size] = True
    if not is_connected(solid):  # unreachable by construction; guards future changes
        raise RuntimeError("generated obstacles split the arena")

    goal = _place_goals(config, shape, rng)
    free = ~solid & (goal == 0)
    resource_cells, resource_type = _place_resources(config, free, rng)
    free.flat[resource_cells] = False
    robot_cells = rng.choice(np.flatnonzero(free), size=config.n_robots, replace=False)
    # Indexing by integers() draws what choice() of the same array draws, for less.
    heading = _CARDINAL[rng.integers(len(_CARDINAL), size=config.n_robots)]
    return WorldLayout(
        solid=solid,
        goal=goal,
        resource_pos=_cells_to_pos(resource_cells, shape),
        resource_type=resource_type,
        robot_pos=_cells_to_pos(robot_cells, shape),
        robot_heading=heading,
    )


def is_connected(solid: np.ndarray) -> bool:
    """Whether the non-solid cells form a single 4-connected region."""
    return bool(_one_free_region(solid))


@njit(cache=True, nogil=True)
def _one_free_region(solid):
    """Flood fill from the first free cell; True when it reaches every free cell."""
    height, width = solid.shape
    seen = solid.copy().ravel()  # a solid cell counts as already seen
    free = seen.size - np.count_nonzero(seen)
    if free == 0:
        return True
    stack = np.empty(free, dtype=np.int64)
    stack[0] = np.argmin(seen)  # the first free cell
    seen[stack[0]] = True
    top, reached = 1, 0
    while top > 0:
        top -= 1
        cell = stack[top]
        row = cell // width
        col = cell - row * width
        # Unrolled: the four neighbours, each inside the grid and not yet seen.
        if row > 0 and not seen[cell - width]:
            seen[cell - width] = True
            stack[top], top = cell - width, top + 1
        if row < height - 1 and not seen[cell + width]:
            seen[cell + width] = True
            stack[top], top = cell + width, top + 1
        if col > 0 and not seen[cell - 1]:
            seen[cell - 1] = True
            stack[top], top = cell - 1, top + 1
        if col < width - 1 and not seen[cell + 1]:
            seen[cell + 1] = True
            stack[top], top = cell + 1, top + 1
        reached += 1
    return reached == free


def _obstacle_corners(config: ForagingConfig, rng: np.random.Generator) -> list[tuple[int, int]]:
    """Top-left cells of the obstacles, in grid coordinates.

    Tries random placement first; when that paints itself into a corner (dense
    worlds), falls back to a random subset of the densest lattice, which the config
    has already checked to be large enough.
    """
    size, n = config.obstacle_size, config.n_obstacles
    if n == 0:
        return []
    # Arena cells are 1..height; an obstacle keeps a free cell to the wall.
    rows = np.arange(2, config.height - size + 1)
    cols = np.arange(2, config.width - size + 1)
    tries = 0
    for _attempt in range(20):
        corners: list[tuple[int, int]] = []
        for _ in range(200 * n):
            tries += 1
            if tries > _MAX_OBSTACLE_TRIES:
                break
            # rows[integers(len)] is the draw of choice(rows), without its overhead.
            top = int(rows[rng.integers(len(rows))])
            left = int(cols[rng.integers(len(cols))])
            # A gap of at least one cell in the Chebyshev sense between squares.
            if all(abs(top - t) > size or abs(left - c) > size for t, c in corners):
                corners.append((top, left))
                if len(corners) == n:
                    return corners
    lattice = [(int(t), int(c)) for t in rows[:: size + 1] for c in cols[:: size + 1]]
    chosen = rng.choice(len(lattice), size=n, replace=False)
    return [lattice[i] for i in chosen]


@cache
def _wall_runs(height: int, width: int) -> tuple[np.ndarray, ...]:
    """The arena cells along each wall as read-only (L, 2) arrays: north, east, south,
    west (built once per arena size)."""
    cols, rows = np.arange(1, width + 1), np.arange(1, height + 1)
    runs = (
        np.stack([np.ones_like(cols), cols], axis=1),
        np.stack([rows, np.full_like(rows, width)], axis=1),
        np.stack([np.full_like(cols, height), cols], axis=1),
        np.stack([rows, np.ones_like(rows)], axis=1),
    )
    for run in runs:
        run.flags.writeable = False
    return runs


def _place_goals(
    config: ForagingConfig, shape: tuple[int, int], rng: np.random.Generator
) -> np.ndarray:
    goal = np.zeros(shape, dtype=np.int8)
    length = config.goal_length
    runs = [run for run in _wall_runs(config.height, config.width) if len(run) >= length]
    for item in (Item.TYPE_A, Item.TYPE_B):
        for _ in range(1000):
            run = runs[rng.integers(len(runs))]
            start = int(rng.integers(len(run) - length + 1))
            cells = run[start : start + length]
            if not goal[cells[:, 0], cells[:, 1]].any():
                goal[cells[:, 0], cells[:, 1]] = item
                break
        else:
            raise RuntimeError(f"no room for two goals of {length} cells along the walls")
    return goal


def _place_resources(
    config: ForagingConfig, free: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Flat cell indices and types of the resources (type A first)."""
    if config.layout == "clustered":
        cells_a = _clustered_cells(config, free, rng)
    elif config.layout == "power_law":
        cells_a = _power_law_cells(config, free, rng)
    else:
        cells_a = rng.choice(np.flatnonzero(free), size=config.n_type_a, replace=False)
    remaining = free.copy()
    remaining.flat[cells_a] = False
    cells_b = rng.choice(np.flatnonzero(remaining), size=config.n_type_b, replace=False)
    cells = np.concatenate([cells_a, cells_b]).astype(np.int64)
    types = np.repeat(
        np.array([Item.TYPE_A, Item.TYPE_B], dtype=np.int8), [config.n_type_a, config.n_type_b]
    )
    return cells, types


def _clustered_cells(
    config: ForagingConfig, free: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Type-A cells inside ``n_clusters`` square patches around random centres."""
    free_cells = np.flatnonzero(free)
    rows, cols = np.indices(free.shape)
    # Patches cut by walls and obstacles are widened until they fit; once a patch
    # spans the grid every free cell is a candidate, and the config has checked that
    # there are at least twice as many as resources — so the loop always returns.
    for radius in range(config.cluster_radius, max(free.shape) + 1):
        for _ in range(50):
            centres = _cells_to_pos(
                rng.choice(free_cells, size=config.n_clusters, replace=False), free.shape
            )
            near = np.zeros(free.shape, dtype=bool)
            for r, c in centres:
                near |= (np.abs(rows - r) <= radius) & (np.abs(cols - c) <= radius)
            candidates = np.flatnonzero(near & free)
            if len(candidates) >= 2 * config.n_type_a:
                return rng.choice(candidates, size=config.n_type_a, replace=False)
    raise ValueError(
        f"clustered layout: cannot place n_type_a={config.n_type_a} resources on the "
        f"{len(free_cells)} free cells of a {config.width}×{config.height} arena; "
        "lower n_type_a or use layout='uniform'"
    )


def pile_sizes(config: ForagingConfig, rng: np.random.Generator) -> list[int]:
    """Sizes of the power-law layout's piles of type A, in the order they are placed.

    Each size is drawn from ``1 … n_type_a`` with weight ``s ** -pile_exponent`` (the
    CPFA experiments' power-law resource distribution), and cut to the resources still to
    place, until every type-A resource has its pile.
    """
    sizes = np.arange(1, config.n_type_a + 1)
    weights = sizes ** -float(config.pile_exponent)
    chances = weights / weights.sum()
    piles, left = [], config.n_type_a
    while left > 0:
        size = min(int(rng.choice(sizes, p=chances)), left)
        piles.append(size)
        left -= size
    return piles


def _power_law_cells(
    config: ForagingConfig, free: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Type-A cells in piles of :func:`pile_sizes`: each pile fills the free cells nearest
    (Chebyshev, ties in random order) to a centre drawn among the cells still free."""
    available = free.copy()
    cells: list[np.ndarray] = []
    for size in pile_sizes(config, rng):
        candidates = np.flatnonzero(available)
        centre = _cells_to_pos(candidates[rng.integers(len(candidates), size=1)], free.shape)
        pos = _cells_to_pos(candidates, free.shape)
        distance = np.abs(pos - centre).max(axis=1) + rng.random(len(candidates))
        pile = candidates[np.argsort(distance, kind="stable")[:size]]
        available.flat[pile] = False
        cells.append(pile)
    return np.concatenate(cells)


def _cells_to_pos(cells: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(k, 2) int64 (row, col) of flat cell indices into a grid of ``shape``."""
    cells = np.asarray(cells, dtype=np.int64)
    pos = np.empty((len(cells), 2), dtype=np.int64)
    np.divmod(cells, shape[1], out=(pos[:, 0], pos[:, 1]))
    return pos
