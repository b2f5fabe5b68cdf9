"""The heat field: what the thermal sensor reads.

Each resource on the floor emits a gradient that falls linearly from 1 on its own
cell to 0 at ``heat_radius + 1`` cells (Euclidean), and reaches only the cells it
has a line of sight to: walls and obstacles cast shadows. Gradients add. Carried
resources sit in the robot's cooler and emit nothing.

The field changes only when a resource is grabbed or dropped. The stamp of each
cell (gradient × line of sight) depends only on the static obstacles and is
memoised per layout. Gradients are rounded to multiples of 2⁻²⁰, so that sums of
stamps are exact in float64 whatever their order: adding a stamp when a resource
is dropped and subtracting it when one is grabbed gives exactly the field summed
afresh, and the fast engine updates the field that way.

:func:`line_of_sight` defines the shadows; :func:`add_stamps` computes the same
stamps in compiled code, straight into a field, so that a world's heat costs a few
microseconds to build (a test holds the two equal on every cell of many layouts).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numba import njit

#: Heat values are whole multiples of this, which keeps float64 sums exact.
QUANTUM = 2.0**-20


@cache
def gradient_offsets(radius: int) -> tuple[np.ndarray, np.ndarray]:
    """Offsets within ``radius`` of a source and the gradient at each (read-only arrays,
    computed once per radius).

    Returns:
        offsets: (K, 2) int64 — (d_row, d_col), the source's own cell included.
        gradient: (K,) float64 — ``1 - distance / (radius + 1)``, rounded to a
            multiple of :data:`QUANTUM`.
    """
    span = np.arange(-radius, radius + 1)
    d_row, d_col = (a.ravel() for a in np.meshgrid(span, span, indexing="ij"))
    distance = np.hypot(d_row, d_col)
    inside = distance <= radius
    offsets = np.stack([d_row[inside], d_col[inside]], axis=1).astype(np.int64)
    gradient = np.round((1.0 - distance[inside] / (radius + 1)) / QUANTUM) * QUANTUM
    offsets.flags.writeable = gradient.flags.writeable = False
    return offsets, gradient


def segment_samples(offsets: np.ndarray) -> np.ndarray:
    """(K, S, 2) float64 — the interior sample points of the segment from a source to
    each of ``offsets``, relative to the source: ``t · offset`` for ``t = 1/S' … (S'−1)/S'``
    with ``S'`` twice the longest Chebyshev offset, the same for every segment."""
    steps = 2 * max(int(np.abs(offsets).max(initial=0)), 1)
    t = np.arange(1, steps) / steps
    return t[None, :, None] * offsets[:, None, :]


@cache
def sight_shifts(radius: int) -> np.ndarray:
    """:func:`segment_samples` of the offsets of ``radius`` (read-only, once per radius)."""
    shifts = segment_samples(gradient_offsets(radius)[0])
    shifts.flags.writeable = False
    return shifts


def line_of_sight(solid: np.ndarray, source: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Whether each ``source + offset`` cell sees the source past the solid cells.

    The segment between the two cell centres is sampled at twice its Chebyshev
    length; the cells it passes through, endpoints excluded, must all be free.

    Args:
        solid: (H, W) bool.
        source: (2,) int — the emitting cell.
        offsets: (K, 2) int — target offsets from the source.

    Returns:
        (K,) bool; a target outside the grid or on a solid cell is never visible.
    """
    height, width = solid.shape
    target = source + offsets
    inside = (target[:, 0] >= 0) & (target[:, 0] < height) & (target[:, 1] >= 0)
    inside &= target[:, 1] < width
    points = np.rint(source + segment_samples(offsets)).astype(np.int64)
    points[..., 0] = points[..., 0].clip(0, height - 1)
    points[..., 1] = points[..., 1].clip(0, width - 1)
    shadowed = solid[points[..., 0], points[..., 1]].any(axis=1)
    clipped = target.clip(0, [height - 1, width - 1])
    return inside & ~shadowed & ~solid[clipped[:, 0], clipped[:, 1]]


@njit(cache=True, nogil=True)
def add_stamps(heat, solid, sources, signs, offsets, gradient, shifts):
    """Add ``signs[m]`` times the stamp of each source to ``heat``, in place.

    The stamps are those of :func:`line_of_sight` × the gradient, computed the same
    way: the same sample points, rounded half to even, clipped to the grid.

    Args:
        heat: (H, W) float64 field, updated in place.
        solid: (H, W) bool.
        sources: (M, 2) int64 — emitting cells.
        signs: (M,) float64 — 1 to add a stamp, -1 to remove it.
        offsets: (K, 2) int64 and gradient: (K,) float64, from :func:`gradient_offsets`.
        shifts: (K, S, 2) float64 sample points, from :func:`sight_shifts`.
    """
    for m in range(sources.shape[0]):
        add_stamp(heat, solid, sources[m, 0], sources[m, 1], signs[m], offsets, gradient, shifts)


@njit(cache=True, nogil=True)
def add_stamp(heat, solid, row, col, sign, offsets, gradient, shifts):
    """:func:`add_stamps` of the one source at ``(row, col)`` with ``sign`` ±1."""
    height, width = solid.shape
    for k in range(offsets.shape[0]):
        target_row, target_col = row + offsets[k, 0], col + offsets[k, 1]
        if target_row < 0 or target_row >= height or target_col < 0 or target_col >= width:
            continue
        if solid[target_row, target_col]:
            continue
        visible = True
        for i in range(shifts.shape[1]):
            r = min(max(int(np.rint(row + shifts[k, i, 0])), 0), height - 1)
            c = min(max(int(np.rint(col + shifts[k, i, 1])), 0), width - 1)
            if solid[r, c]:
                visible = False
                break
        if visible:
            heat[target_row, target_col] += sign * gradient[k]


class HeatModel:
    """Heat stamps of one static layout, and the field they add up to.

    Args:
        solid: (H, W) bool — walls and obstacles.
        radius: ``heat_radius`` of the config.
        compiled: Build fields with :func:`add_stamps` (True) or from the memoised
            numpy stamps of :meth:`stamp` (False, the reference); the values are equal.
    """

    def __init__(self, solid: np.ndarray, radius: int, compiled: bool = True) -> None:
        self.solid = solid
        self.radius = radius
        self.compiled = compiled
        self.offsets, self.gradient = gradient_offsets(radius)
        self.shifts = sight_shifts(radius)
        self._width = solid.shape[1]
        self._stamps: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def stamp(self, cell: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat indices of the cells a source at ``cell`` heats, and their heat."""
        key = int(cell[0]) * self._width + int(cell[1])
        found = self._stamps.get(key)
        if found is None:
            visible = line_of_sight(self.solid, np.asarray(cell), self.offsets)
            target = np.asarray(cell) + self.offsets[visible]
            found = (target[:, 0] * self._width + target[:, 1], self.gradient[visible])
            self._stamps[key] = found
        return found

    def field(self, sources: np.ndarray) -> np.ndarray:
        """(H, W) float64 heat of sources at the (M, 2) cells ``sources``."""
        if self.compiled:
            heat = np.zeros(self.solid.shape)
            self.add_many(heat, sources, np.ones(len(sources)))
            return heat
        if len(sources) == 0:
            return np.zeros(self.solid.shape)
        stamps = [self.stamp(cell) for cell in sources]
        index = np.concatenate([s[0] for s in stamps])
        value = np.concatenate([s[1] for s in stamps])
        return np.bincount(index, weights=value, minlength=self.solid.size).reshape(
            self.solid.shape
        )

    def add(self, heat: np.ndarray, cell: np.ndarray, sign: float) -> None:
        """Add (``sign`` 1) or remove (-1) the stamp of ``cell`` in the float64 field
        ``heat``, in place; exact, so the result equals :meth:`field` afresh."""
        if self.compiled:
            self.add_many(heat, np.asarray(cell).reshape(1, 2), np.array([float(sign)]))
            return
        index, value = self.stamp(cell)
        flat = heat.reshape(-1)
        flat[index] += sign * value

    def add_many(self, heat: np.ndarray, cells: np.ndarray, signs: np.ndarray) -> None:
        """:meth:`add` for the (M, 2) ``cells`` at once, with (M,) ``signs`` ±1."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        signs = np.asarray(signs, dtype=np.float64)
        if not self.compiled:
            for cell, sign in zip(cells, signs.tolist(), strict=True):
                self.add(heat, cell, sign)
            return
        add_stamps(heat, self.solid, cells, signs, self.offsets, self.gradient, self.shifts)
