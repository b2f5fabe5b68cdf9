"""Pheromone physics: deposit, diffusion and evaporation over the whole stack.

A stack holds one field per robot, shape ``(n, H, W)``, on the walled grid of
:mod:`stigmergy.types`. One step of the physics, applied to every field at once:

1. **Diffusion** (NetLogo's ``diffuse``): each free cell gives the share
   ``diffusion_rate`` of its value to its 8 neighbours in equal parts. Nothing
   flows into a wall or an obstacle; the part meant for one stays where it was, so
   diffusion alone conserves every field's total.
2. **Evaporation**: every value is multiplied by ``1 - evaporation_rate``.
3. **Flush**: values below ``pheromone_floor`` become 0 — they carry no signal, and
   denormal floats would slow the arithmetic many times.

:func:`step_reference` is the definition, written with :func:`scipy.ndimage.convolve`;
:class:`PheromonePhysics` is the fast path the environment uses, and tests hold the
two equal.

A world keeps its fields either as that dense stack or, on large arenas, in the
tiles of :class:`stigmergy.tiles.TiledFields`, which hold the same values;
:func:`dense_stack`, :func:`dense_field` and :func:`summed_field` read either.
"""

from __future__ import annotations

import numpy as np

from stigmergy.tiles import TiledFields

#: A world's pheromone fields: the (n, H, W) float32 stack, or its tiles.
Fields = np.ndarray | TiledFields

#: Weights of the 8 neighbours of a cell.
NEIGHBOURS = np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]], dtype=np.float64)


def free_neighbours(solid: np.ndarray) -> np.ndarray:
    """(H, W) float64 — how many of each cell's 8 neighbours are free (outside the grid
    counts as solid). Whole numbers, so the sum of shifted views equals the reference's
    convolution exactly, without importing SciPy where only the fast engine runs."""
    free = np.pad(~solid, 1).astype(np.float64)
    height, width = solid.shape
    count = np.zeros((height, width))
    for dr in range(3):
        for dc in range(3):
            if NEIGHBOURS[dr, dc]:
                count += free[dr : dr + height, dc : dc + width]
    return count


def step_reference(
    fields: np.ndarray,
    solid: np.ndarray,
    diffusion_rate: float,
    evaporation_rate: float,
    flush_below: float = 0.0,
) -> np.ndarray:
    """One physics step by convolution, in float64; the definition of the physics.

    Args:
        fields: (n, H, W) pheromone stack, zero on solid cells.
        solid: (H, W) bool — walls and obstacles.
        diffusion_rate: Share of each cell's value spread to its neighbours.
        evaporation_rate: Share of every value lost.
        flush_below: Values below it become 0 (``pheromone_floor``).

    Returns:
        (n, H, W) float64, a new array.
    """
    free = ~solid
    values = np.where(free, fields, 0.0).astype(np.float64)
    from scipy import ndimage  # the reference's definition; the fast engine never needs it

    inflow = ndimage.convolve(values, NEIGHBOURS[None], mode="constant") * (diffusion_rate / 8)
    outflow = values * (diffusion_rate / 8) * free_neighbours(solid)
    diffused = np.where(free, values - outflow + inflow, 0.0)
    evaporated = diffused * (1.0 - evaporation_rate)
    return np.where(evaporated < flush_below, 0.0, evaporated)


class PheromonePhysics:
    """The physics of one static layout, with its per-cell weights precomputed.

    Writes new values into the stack in place with shifted slices: no Python loop
    over robots or cells, and one scratch buffer reused across steps.

    Args:
        solid: (H, W) bool — walls and obstacles. The border must be solid.
        diffusion_rate: Share of each cell's value spread to its neighbours.
        evaporation_rate: Share of every value lost per step.
        flush_below: Values below it become 0 (``pheromone_floor``).
    """

    def __init__(
        self,
        solid: np.ndarray,
        diffusion_rate: float,
        evaporation_rate: float,
        flush_below: float,
    ) -> None:
        if not (solid[[0, -1], :].all() and solid[:, [0, -1]].all()):
            raise ValueError("the border of the grid must be solid")
        decay = 1.0 - evaporation_rate
        free = ~solid
        kept = 1.0 - diffusion_rate * free_neighbours(solid) / 8
        # Evaporation and the obstacle mask fold into the weights of the stencil.
        #: (H, W) float32 weights of a cell's own value and of each neighbour's: 0 on
        #: every solid cell, the border included, which keeps those cells at 0.
        self.keep = np.where(free, kept * decay, 0.0).astype(np.float32)
        self.share = np.where(free, diffusion_rate / 8 * decay, 0.0).astype(np.float32)
        self._inner = (self.keep[1:-1, 1:-1], self.share[1:-1, 1:-1])
        self.flush_below = np.float32(flush_below)
        self._scratch: np.ndarray | None = None

    def step(self, fields: np.ndarray) -> None:
        """Advance the (n, H, W) float32 stack ``fields`` by one step, in place."""
        if self._scratch is None or self._scratch.shape[0] != fields.shape[0]:
            self._scratch = np.empty(fields[:, 1:-1, 1:-1].shape, dtype=np.float32)
        acc = self._scratch
        np.add(fields[:, :-2, :-2], fields[:, :-2, 1:-1], out=acc)
        np.add(acc, fields[:, :-2, 2:], out=acc)
        np.add(acc, fields[:, 1:-1, :-2], out=acc)
        np.add(acc, fields[:, 1:-1, 2:], out=acc)
        np.add(acc, fields[:, 2:, :-2], out=acc)
        np.add(acc, fields[:, 2:, 1:-1], out=acc)
        np.add(acc, fields[:, 2:, 2:], out=acc)
        keep, share = self._inner
        np.multiply(acc, share, out=acc)
        centre = fields[:, 1:-1, 1:-1]
        np.multiply(centre, keep, out=centre)
        np.add(centre, acc, out=centre)
        centre[centre < self.flush_below] = 0.0


def deposit(fields: np.ndarray, robot_pos: np.ndarray, amount: np.ndarray) -> None:
    """Add ``amount[i]`` to field ``i`` at robot ``i``'s cell, in place.

    Args:
        fields: (n, H, W) float32 stack.
        robot_pos: (n, 2) int — robot cells (distinct).
        amount: (n,) float — pheromone each robot lays this step.
    """
    robots = np.arange(len(robot_pos))
    fields[robots, robot_pos[:, 0], robot_pos[:, 1]] += amount.astype(fields.dtype)


def dense_stack(fields: Fields) -> np.ndarray:
    """(n, H, W) float32 — every field; the stack itself when dense, a new array when
    tiled (``n · H · W · 4`` bytes: for views and checks, not for every step)."""
    return fields.dense() if isinstance(fields, TiledFields) else fields


def dense_field(fields: Fields, robot: int) -> np.ndarray:
    """(H, W) float32 — robot ``robot``'s field (a view of the stack when dense)."""
    return fields.field(robot) if isinstance(fields, TiledFields) else fields[robot]


def summed_field(fields: Fields) -> np.ndarray:
    """(H, W) float32 — the sum of every robot's field."""
    return fields.summed() if isinstance(fields, TiledFields) else fields.sum(axis=0)
