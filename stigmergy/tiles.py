"""Pheromone fields stored in tiles, which cost what their trails cover.

A robot's field is non-zero only near where it has been lately: evaporation shrinks
every value and the floor flush (``pheromone_floor``) sets what is left below it to
exactly 0. :class:`TiledFields` cuts the grid into square tiles of ``tile × tile``
cells and keeps, per robot, only the tiles that hold a value other than 0; memory and
the time of a step follow the trails, not ``n_robots × H × W``.

One step (:func:`advance`) computes exactly what
:func:`stigmergy.kernels.deposit_and_diffuse` computes on the dense stack — the same
float32 operations in the same order, the same flush — over the active tiles:

1. **Deposits** open the robot's tile under it if it was closed.
2. **Spread**: a tile whose edge or corner cells carry pheromone opens the closed
   neighbour beyond them, which diffusion reaches this step.
3. **Physics**: every open tile is computed from a halo of its own cells and the
   facing cells of its 8 neighbours (0 for a closed one), into a second pool.
4. **Close**: tiles left all 0 by the flush are closed; their slots are reused.

A closed tile holds only zeros, so every value of the dense stack is the value of
its tile or 0: the two storages give the same bits (tests hold them equal). Readers
that want the dense stack ask for it (:meth:`TiledFields.dense`,
:meth:`TiledFields.field`); the sensors read the tiles directly
(:func:`read_windows`).

Dense storage stays where it is faster: small arenas, which a robot's trail covers
almost whole. :func:`choose_storage` picks one for a config.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from stigmergy.config import ForagingConfig

#: The storages a config may ask for; ``"auto"`` picks one by :func:`choose_storage`.
STORAGES = ("auto", "dense", "tiled")
#: Side of a tile in cells.
TILE = 8
#: ``"auto"`` stores fields in tiles when a robot's trail is expected to cover at most
#: this share of the arena's tiles. A tiled step costs about 1.5–2× the dense step per
#: cell it computes (halos, slot look-ups), measured by ``benchmarks/swarm_tiles.py``.
CROSSOVER_COVER = 0.35
#: Slots a store starts with per robot; the pool doubles when full.
_START_SLOTS = 4


def trail_lifetime(config: ForagingConfig) -> float:
    """Steps a deposit at the highest level stays above the floor (at most an episode)."""
    top = max(config.n_deposit_levels - 1, 1) * config.deposit_unit
    decay = 1.0 - config.evaporation_rate
    if config.pheromone_floor <= 0 or top <= config.pheromone_floor or not 0 < decay < 1:
        return float(config.max_cycles) if top > config.pheromone_floor else 1.0
    return min(math.log(config.pheromone_floor / top) / math.log(decay), config.max_cycles)


def expected_cover(config: ForagingConfig, tile: int = TILE) -> float:
    """Share of the arena's tiles one robot's trail is expected to keep open.

    A trail is at most one cell per step of :func:`trail_lifetime`; diffusion widens
    it to about three tiles across. Random and sweeping paths cover less; this is the
    straight path's bound, which is what the choice of storage needs.
    """
    tiles = math.ceil((config.height + 2) / tile) * math.ceil((config.width + 2) / tile)
    along = trail_lifetime(config) / tile + 2
    return min(3 * along / tiles, 1.0)


def choose_storage(config: ForagingConfig) -> str:
    """``"dense"`` or ``"tiled"``: the config's choice, or the faster one for ``"auto"``."""
    storage = getattr(config, "pheromone_storage", "auto")
    if storage != "auto":
        return storage
    return "tiled" if expected_cover(config) <= CROSSOVER_COVER else "dense"


def tiled_bytes(config: ForagingConfig, tile: int = TILE) -> int:
    """Expected bytes of a :class:`TiledFields` of ``config``: the tile map, and two pools
    of the expected open tiles with room to double."""
    rows, cols = math.ceil((config.height + 2) / tile), math.ceil((config.width + 2) / tile)
    open_tiles = math.ceil(expected_cover(config, tile) * rows * cols) * config.n_robots
    return 4 * config.n_robots * rows * cols + 2 * 2 * (4 * tile * tile + 12) * open_tiles


class TiledFields:
    """One pheromone field per robot, stored in the tiles that hold pheromone.

    Args:
        n_robots: Fields in the store.
        shape: (H, W) of the grid, walls included.
        keep, share: (H-2, W-2) float32 interior weights of
            :class:`~stigmergy.pheromone.PheromonePhysics` (evaporation folded in).
        flush_below: Values below it become 0 (``pheromone_floor``).
        tile: Side of a tile in cells.

    Attributes:
        tile_map: (n, rows, cols) int32 — slot of each robot's tile, -1 when closed.
        values: (capacity, tile, tile) float32 — the cells of the open tiles; slots
            ``0 … count − 1`` are in use.
        owner, tile_row, tile_col: (capacity,) int32 — whose tile each slot holds, where.
        count: Open tiles.
    """

    def __init__(
        self,
        n_robots: int,
        shape: tuple[int, int],
        keep: np.ndarray,
        share: np.ndarray,
        flush_below: float,
        tile: int = TILE,
    ) -> None:
        height, width = shape
        self.shape = (n_robots, height, width)
        self.tile = tile
        rows, cols = -(-height // tile), -(-width // tile)
        # Weights on the whole tile grid: 0 on the walls and the padding beyond them,
        # which keeps those cells at 0 exactly as the dense stack never writes them.
        self.keep = np.zeros((rows * tile, cols * tile), dtype=np.float32)
        self.share = np.zeros_like(self.keep)
        self.keep[1 : height - 1, 1 : width - 1] = keep
        self.share[1 : height - 1, 1 : width - 1] = share
        self.flush_below = np.float32(flush_below)
        # Without diffusion nothing crosses a tile's edge: no tile needs opening for it.
        self.spreads = bool(self.share.any())
        self.tile_map = np.full((n_robots, rows, cols), -1, dtype=np.int32)
        self._allocate(max(_START_SLOTS * n_robots, 16))
        self.count = 0

    def _allocate(self, capacity: int) -> None:
        """Pools of ``capacity`` slots, keeping the open tiles."""
        used = getattr(self, "count", 0)
        values = np.zeros((capacity, self.tile, self.tile), dtype=np.float32)
        owner, tile_row, tile_col = (np.empty(capacity, dtype=np.int32) for _ in range(3))
        if used:
            values[:used] = self.values[:used]
            owner[:used], tile_row[:used] = self.owner[:used], self.tile_row[:used]
            tile_col[:used] = self.tile_col[:used]
        self.values, self.owner, self.tile_row, self.tile_col = values, owner, tile_row, tile_col
        # The physics writes every slot in use of the spare pool: it needs no copy.
        self.spare = np.empty_like(values)

    def advance(
        self,
        robot_pos: np.ndarray,
        deposit_level: np.ndarray,
        deposit_unit: np.float32,
        total: np.ndarray,
    ) -> None:
        """Deposit ``level[i] · unit`` into field ``i`` at robot ``i``'s cell, then one
        physics step of every field; see :func:`advance`."""
        self.values, self.spare, self.owner, self.tile_row, self.tile_col, self.count = advance(
            self.values, self.spare, self.owner, self.tile_row, self.tile_col, self.count,
            self.tile_map, robot_pos, deposit_level, deposit_unit, self.keep, self.share,
            self.flush_below, self.spreads, total,
        )  # fmt: skip
        capacity = self.values.shape[0]
        if capacity > 4 * max(self.count, 16):
            # Trails shrank: give back the slots, keeping room to grow again.
            self._allocate(2 * max(self.count, 16))

    @property
    def nbytes(self) -> int:
        """Bytes the store holds: pools, slot tables and the tile map."""
        arrays = (self.values, self.spare, self.owner, self.tile_row, self.tile_col)
        return sum(a.nbytes for a in arrays) + self.tile_map.nbytes

    def _blocks(self, robots: np.ndarray) -> np.ndarray:
        """(len(robots), H, W) float32 dense fields of ``robots``."""
        rows, cols = self.tile_map.shape[1:]
        used = slice(0, self.count)
        index = np.full(self.shape[0], -1, dtype=np.int64)
        index[robots] = np.arange(len(robots))
        slots = np.flatnonzero(index[self.owner[used]] >= 0)
        blocks = np.zeros((len(robots), rows, cols, self.tile, self.tile), dtype=np.float32)
        where = index[self.owner[slots]], self.tile_row[slots], self.tile_col[slots]
        blocks[where] = self.values[slots]
        grid = blocks.transpose(0, 1, 3, 2, 4).reshape(len(robots), rows * self.tile, -1)
        return np.ascontiguousarray(grid[:, : self.shape[1], : self.shape[2]])

    def dense(self) -> np.ndarray:
        """(n, H, W) float32 — every field as the dense stack holds it, in a new array."""
        return self._blocks(np.arange(self.shape[0]))

    def field(self, robot: int) -> np.ndarray:
        """(H, W) float32 — robot ``robot``'s field, in a new array."""
        return self._blocks(np.array([robot]))[0]

    def summed(self) -> np.ndarray:
        """(H, W) float32 — the sum of all fields, as ``dense().sum(axis=0)`` gives it."""
        return self.dense().sum(axis=0)


# -- kernels -------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def advance(
    values, spare, owner, tile_row, tile_col, count, tile_map, robot_pos, deposit_level,
    deposit_unit, keep, share, flush_below, spreads, total,
):  # fmt: skip
    """Deposits, spread, physics and close, over the open tiles; see the module.

    Args:
        values, spare: (capacity, t, t) float32 pools: the fields now, and scratch.
        owner, tile_row, tile_col: (capacity,) int32 slot tables.
        count: Slots in use.
        tile_map: (n, rows, cols) int32, updated in place.
        robot_pos: (n, 2) int64 robot cells.
        deposit_level: (n,) int64 levels; ``deposit_unit`` float32 per level.
        keep, share: (rows·t, cols·t) float32 weights, 0 on walls and padding.
        flush_below: float32 floor.
        spreads: Whether diffusion may carry pheromone across a tile's edge.
        total: (H, W) float64 receiving the sum of all fields after the step (fields
            added in robot order, as the dense kernel adds them), or a (1, 1) array.

    Returns:
        ``(values, spare, owner, tile_row, tile_col, count)`` after the step: the
        pools swapped, and new arrays if they had to grow.
    """
    size = values.shape[1]
    for i in range(robot_pos.shape[0]):
        if deposit_level[i]:
            # The dense kernel's expression, for the same float32 amount.
            amount = np.float32(deposit_level[i] * deposit_unit)
            r, c = robot_pos[i, 0], robot_pos[i, 1]
            slot = tile_map[i, r // size, c // size]
            if slot < 0:
                if count == values.shape[0]:
                    values, spare, owner, tile_row, tile_col = _grown(
                        values, owner, tile_row, tile_col
                    )
                slot = _open(values, owner, tile_row, tile_col, tile_map, count, i, r, c)
                count += 1
            values[slot, r % size, c % size] += amount
    if spreads:
        rows, cols = tile_map.shape[1], tile_map.shape[2]
        # Tiles opened here hold zeros: they spread nothing this step.
        for s in range(count):
            robot, tr, tc = owner[s], tile_row[s], tile_col[s]
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    nr, nc = tr + dr, tc + dc
                    if (dr == 0 and dc == 0) or not (0 <= nr < rows and 0 <= nc < cols):
                        continue
                    if tile_map[robot, nr, nc] >= 0 or not _edge_carries(values[s], dr, dc):
                        continue
                    if count == values.shape[0]:
                        values, spare, owner, tile_row, tile_col = _grown(
                            values, owner, tile_row, tile_col
                        )
                    _open(values, owner, tile_row, tile_col, tile_map, count, robot,
                          nr * size, nc * size)  # fmt: skip
                    count += 1
    alive = np.empty(count, dtype=np.bool_)
    halo = np.zeros((size + 2, size + 2), dtype=values.dtype)
    for s in range(count):
        _fill_halo(halo, values, tile_map[owner[s]], tile_row[s], tile_col[s], s)
        alive[s] = _diffuse_tile(
            halo, keep, share, tile_row[s] * size, tile_col[s] * size, flush_below, spare[s]
        )
    count = _close_empty(spare, owner, tile_row, tile_col, tile_map, alive, count)
    if total.shape[0] > 1:
        _sum_fields(spare, owner, tile_row, tile_col, count, tile_map.shape[0], total)
    return spare, values, owner, tile_row, tile_col, count


@njit(cache=True, nogil=True)
def _grown(values, owner, tile_row, tile_col):
    """Pools and tables of twice the capacity, the slots in use copied."""
    capacity = values.shape[0]
    grown = np.zeros((2 * capacity, values.shape[1], values.shape[2]), dtype=values.dtype)
    grown[:capacity] = values
    return grown, np.empty_like(grown), _doubled(owner), _doubled(tile_row), _doubled(tile_col)


@njit(cache=True, nogil=True, inline="always")
def _doubled(table):
    bigger = np.empty(2 * table.shape[0], dtype=table.dtype)
    bigger[: table.shape[0]] = table
    return bigger


@njit(cache=True, nogil=True, inline="always")
def _open(values, owner, tile_row, tile_col, tile_map, slot, robot, r, c):
    """Open robot ``robot``'s tile holding cell (r, c) in ``slot``, all zeros."""
    size = values.shape[1]
    tr, tc = r // size, c // size
    values[slot] = 0.0
    owner[slot], tile_row[slot], tile_col[slot] = robot, tr, tc
    tile_map[robot, tr, tc] = slot
    return slot


@njit(cache=True, nogil=True, inline="always")
def _edge_carries(cells, dr, dc):
    """Whether the cells of a tile that face its neighbour (dr, dc) hold pheromone."""
    last = cells.shape[0] - 1
    if dr != 0 and dc != 0:
        return cells[0 if dr < 0 else last, 0 if dc < 0 else last] != 0
    if dr != 0:
        row = cells[0 if dr < 0 else last]
        for x in range(row.shape[0]):
            if row[x] != 0:
                return True
        return False
    col = 0 if dc < 0 else last
    for y in range(cells.shape[0]):
        if cells[y, col] != 0:
            return True
    return False


@njit(cache=True, nogil=True, inline="always")
def _fill_halo(halo, values, robot_tiles, tr, tc, s):
    """(t+2, t+2) cells around tile ``s``: its own and its neighbours' facing cells."""
    size = values.shape[1]
    rows, cols = robot_tiles.shape
    last = size - 1
    halo[1 : size + 1, 1 : size + 1] = values[s]
    for dr in range(-1, 2):
        for dc in range(-1, 2):
            if dr == 0 and dc == 0:
                continue
            nr, nc = tr + dr, tc + dc
            slot = robot_tiles[nr, nc] if 0 <= nr < rows and 0 <= nc < cols else -1
            # Halo rows/cols covered by this neighbour, and the cells they copy.
            y0, y1 = (0, 1) if dr < 0 else ((size + 1, size + 2) if dr > 0 else (1, size + 1))
            x0, x1 = (0, 1) if dc < 0 else ((size + 1, size + 2) if dc > 0 else (1, size + 1))
            if slot < 0:
                halo[y0:y1, x0:x1] = 0.0
                continue
            sy = last if dr < 0 else 0
            sx = last if dc < 0 else 0
            for y in range(y0, y1):
                for x in range(x0, x1):
                    # A side neighbour gives a whole row or column; a corner one cell.
                    cy = sy if dr != 0 else y - 1
                    cx = sx if dc != 0 else x - 1
                    halo[y, x] = values[slot, cy, cx]


@njit(cache=True, nogil=True, inline="always")
def _diffuse_tile(halo, keep, share, r0, c0, flush_below, out):
    """One physics step of a tile from its halo, into ``out``; True if any value stays.

    The same float32 expression as :func:`stigmergy.kernels._diffuse_row`, neighbours
    added in the same order, so both storages give the same bits.
    """
    size = out.shape[0]
    zero = out.dtype.type(0.0)
    carries = False
    for y in range(size):
        above, here, below = halo[y], halo[y + 1], halo[y + 2]
        w_keep, w_share = keep[r0 + y], share[r0 + y]
        for x in range(size):
            around = (
                above[x] + above[x + 1] + above[x + 2]
                + here[x] + here[x + 2]
                + below[x] + below[x + 1] + below[x + 2]
            )  # fmt: skip
            value = w_keep[c0 + x] * here[x + 1] + w_share[c0 + x] * around
            if value >= flush_below and value != zero:
                out[y, x] = value
                carries = True
            else:
                out[y, x] = zero
    return carries


@njit(cache=True, nogil=True, inline="always")
def _close_empty(values, owner, tile_row, tile_col, tile_map, alive, count):
    """Close the tiles not ``alive``, moving the last slots into their place."""
    s = 0
    while s < count:
        if alive[s]:
            s += 1
            continue
        tile_map[owner[s], tile_row[s], tile_col[s]] = -1
        count -= 1
        if s < count:
            values[s] = values[count]
            owner[s], tile_row[s], tile_col[s] = owner[count], tile_row[count], tile_col[count]
            alive[s] = alive[count]
            tile_map[owner[s], tile_row[s], tile_col[s]] = s
    return count


@njit(cache=True, nogil=True, inline="always")
def _by_robot(owner, count, n_robots):
    """Slots in use ordered by robot (counting sort; a robot's tiles keep their order)."""
    starts = np.zeros(n_robots + 1, dtype=np.int64)
    for s in range(count):
        starts[owner[s] + 1] += 1
    for i in range(n_robots):
        starts[i + 1] += starts[i]
    order = np.empty(count, dtype=np.int64)
    for s in range(count):
        order[starts[owner[s]]] = s
        starts[owner[s]] += 1
    return order


@njit(cache=True, nogil=True)
def _sum_fields(values, owner, tile_row, tile_col, count, n_robots, total):
    """``total`` = the sum of all fields in float64, fields added in robot order."""
    total[:] = 0.0
    height, width = total.shape
    size = values.shape[1]
    for s in _by_robot(owner, count, n_robots):
        r0, c0 = tile_row[s] * size, tile_col[s] * size
        for y in range(min(size, height - r0)):
            sums, cells = total[r0 + y], values[s, y]
            for x in range(min(size, width - c0)):
                sums[c0 + x] += cells[x]


@njit(cache=True, nogil=True)
def read_windows(
    values, owner, tile_row, tile_col, count, tile_map, total, robot_pos, robot_heading,
    window, grid_shape, own_out, others_out,
):  # fmt: skip
    """The pheromone sensor of every robot, read from the tiles; the values of
    :func:`stigmergy.kernels.read_sensors`.

    Args:
        values, owner, tile_row, tile_col, count, tile_map: A :class:`TiledFields`'
            pool and tables.
        total: (H, W) float64 sum of all fields (from :func:`advance`), or a (1, 1)
            array: sum the others' fields per window cell.
        robot_pos: (n, 2) int64; robot_heading: (n,) int64.
        window: (8, k², 2) int64 offsets of the window per heading.
        grid_shape: (H, W) of the grid.
        own_out, others_out: (n, k²) float32 outputs, written in place.
    """
    height, width = grid_shape
    size = values.shape[1]
    use_total = total.shape[0] == height and total.shape[1] == width
    n, rows, cols = tile_map.shape
    if not use_total:
        # Per grid tile, the slots of the robots that have it open, in robot order: the
        # others' sum adds the same non-zero values in the same order as the dense one.
        starts = np.zeros(rows * cols + 1, dtype=np.int64)
        for s in range(count):
            starts[1 + tile_row[s] * cols + tile_col[s]] += 1
        for t in range(rows * cols):
            starts[t + 1] += starts[t]
        members = np.empty(count, dtype=np.int64)
        filled = starts[:-1].copy()
        for s in _by_robot(owner, count, n):
            t = tile_row[s] * cols + tile_col[s]
            members[filled[t]] = s
            filled[t] += 1
    zero = values.dtype.type(0.0)
    for i in range(n):
        r0, c0, offsets = robot_pos[i, 0], robot_pos[i, 1], window[robot_heading[i]]
        for cell in range(offsets.shape[0]):
            r = min(max(r0 + offsets[cell, 0], 0), height - 1)
            c = min(max(c0 + offsets[cell, 1], 0), width - 1)
            tr, tc, y, x = r // size, c // size, r % size, c % size
            slot = tile_map[i, tr, tc]
            own = values[slot, y, x] if slot >= 0 else zero
            if use_total:
                others = max(total[r, c] - own, 0.0)
            else:
                others = 0.0
                t = tr * cols + tc
                for k in range(starts[t], starts[t + 1]):
                    s = members[k]
                    if owner[s] != i:
                        others += values[s, y, x]
            own_out[i, cell] = own
            others_out[i, cell] = others
