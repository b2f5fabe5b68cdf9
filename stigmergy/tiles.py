"""Pheromone fields stored in tiles, which cost what their trails cover.

A robot's field is non-zero only near where it has been lately: evaporation shrinks
every value and the floor flush (``pheromone_floor``) sets what is left below it to
exactly 0. :class:`TiledFields` cuts the grid into square tiles of :data:`TILE` ×
:data:`TILE` cells and keeps, per robot, only the tiles that hold a value other than
0; memory and the time of a step follow the trails, not ``n_robots × H × W``. What
stays dense is a map of 4 bytes per robot and tile (1/64 of the dense stack), which
is looked up, never swept.

One step (:meth:`TiledFields.advance`) computes exactly what
:func:`stigmergy.kernels.deposit_and_diffuse` computes on the dense stack — the same
float32 operations in the same order, the same flush — over the active tiles:

1. **Deposits** open the robot's tile under it if it was closed.
2. **Spread**: a tile whose edge or corner cells carry pheromone opens the closed
   neighbour beyond them, which diffusion reaches this step.
3. **Physics**: every open tile is computed from a halo of its own cells and the
   facing cells of its 8 neighbours (0 for a closed one), into a second pool, in the
   order of (robot, tile row, tile column).
4. **Close**: tiles left all 0 by the flush are not kept in the second pool.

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
from typing import Protocol

import numpy as np
from numba import njit


class StorageParams(Protocol):
    """The fields of a :class:`stigmergy.config.ForagingConfig` the choice of storage
    reads (a protocol: the config module imports this one to validate its storage)."""

    height: int
    width: int
    n_robots: int
    n_deposit_levels: int
    deposit_unit: float
    evaporation_rate: float
    pheromone_floor: float
    max_cycles: int


#: The storages a config may ask for; ``"auto"`` picks one by :func:`choose_storage`.
STORAGES = ("auto", "dense", "tiled")
#: Side of a tile in cells (a compile-time constant of the kernels).
TILE = 8
#: ``"auto"`` stores fields in tiles when a robot's trail is expected to cover at most
#: this share of the arena's tiles (:func:`expected_cover`). A tile costs 4–5× a dense
#: row per cell (halos, slot look-ups, a stencil too short to vectorise); measured by
#: ``benchmarks/swarm_tiles.py --crossover``, tiles were 0.56× dense at a cover of 0.58
#: (200×200) and 1.4× at 0.27 (300×300).
CROSSOVER_COVER = 0.35
#: Below this many cells ``"auto"`` keeps the fields dense however short the trails (a
#: short episode's trails cover little of any arena): there the dense step is a few
#: microseconds, and the crossover measurements found tiles slower at every side up to
#: 200×200.
MIN_TILED_CELLS = 200 * 200
#: Slots a store starts with per robot; the pool grows by half when full.
_START_SLOTS = 4


def trail_lifetime(config: StorageParams) -> float:
    """Steps a deposit at the highest level stays above the floor (at most an episode)."""
    top = max(config.n_deposit_levels - 1, 1) * config.deposit_unit
    decay = 1.0 - config.evaporation_rate
    if config.pheromone_floor <= 0 or top <= config.pheromone_floor or not 0 < decay < 1:
        return float(config.max_cycles) if top > config.pheromone_floor else 1.0
    return min(math.log(config.pheromone_floor / top) / math.log(decay), config.max_cycles)


def expected_cover(config: StorageParams) -> float:
    """Share of the arena's tiles one robot's trail is expected to keep open.

    A trail is at most one cell per step of :func:`trail_lifetime`; diffusion widens
    it to about three tiles across. Random and sweeping paths cover less; this is the
    straight path's bound, which is what the choice of storage needs.
    """
    tiles = math.ceil((config.height + 2) / TILE) * math.ceil((config.width + 2) / TILE)
    along = trail_lifetime(config) / TILE + 2
    return min(3 * along / tiles, 1.0)


def choose_storage(config: StorageParams) -> str:
    """``"dense"`` or ``"tiled"``: the config's choice, or the faster one for ``"auto"``."""
    storage = getattr(config, "pheromone_storage", "auto")
    if storage != "auto":
        return storage
    if config.height * config.width < MIN_TILED_CELLS:
        return "dense"
    return "tiled" if expected_cover(config) <= CROSSOVER_COVER else "dense"


def tiled_bytes(config: StorageParams) -> int:
    """Expected bytes of a :class:`TiledFields` of ``config``: the tile map, and two pools
    of the expected open tiles with room to grow by half."""
    rows, cols = math.ceil((config.height + 2) / TILE), math.ceil((config.width + 2) / TILE)
    open_tiles = math.ceil(expected_cover(config) * rows * cols) * config.n_robots
    tile_map = 4 * config.n_robots * (rows + 2) * (cols + 2)
    return tile_map + 3 * (2 * 4 * TILE * TILE + 16) * open_tiles // 2


class TiledFields:
    """One pheromone field per robot, stored in the tiles that hold pheromone.

    Args:
        n_robots: Fields in the store.
        shape: (H, W) of the grid, walls included.
        keep, share: (H, W) float32 weights of
            :class:`~stigmergy.pheromone.PheromonePhysics` (evaporation folded in, 0 on
            solid cells).
        flush_below: Values below it become 0 (``pheromone_floor``).

    Attributes:
        tile_map: (n, rows + 2, cols + 2) int32 — slot of robot ``i``'s tile
            ``(tr, tc)`` at ``[i, tr + 1, tc + 1]``, 0 when closed. The ring around
            the grid stays closed: neighbour look-ups need no bounds test.
        values: (capacity, TILE, TILE) float32 — the cells of the tiles. Slot 0 is
            all zeros, the tile every closed one reads as; ``1 … count − 1`` are open.
        slots: (capacity, 4) int32 — per slot its robot, tile row, tile column and
            the mask of the neighbours its facing cells reach (bit ``3·(dr+1) + dc+1``).
            Slots are in the order of (robot, tile row, tile column): a robot's tiles
            lie together, its neighbouring tiles near each other, which the physics
            reads from the cache.
        count: Slots in use, the zero slot included.
    """

    def __init__(
        self,
        n_robots: int,
        shape: tuple[int, int],
        keep: np.ndarray,
        share: np.ndarray,
        flush_below: float,
    ) -> None:
        height, width = shape
        self.shape = (n_robots, height, width)
        rows, cols = -(-height // TILE), -(-width // TILE)
        # Weights on the whole tile grid: 0 on the walls and the padding beyond them,
        # which keeps those cells at 0 exactly as the dense stack never writes them. Kept
        # per tile, (rows, cols, TILE, TILE), so that a tile reads its weights in a block.
        weights = np.zeros((2, rows * TILE, cols * TILE), dtype=np.float32)
        weights[0, :height, :width] = keep
        weights[1, :height, :width] = share
        blocks = weights.reshape(2, rows, TILE, cols, TILE).transpose(0, 1, 3, 2, 4)
        self.keep, self.share = np.ascontiguousarray(blocks[0]), np.ascontiguousarray(blocks[1])
        self.flush_below = np.float32(flush_below)
        # Without diffusion nothing crosses a tile's edge: no tile needs opening for it.
        self.spreads = bool(self.share.any())
        self.tile_map = np.zeros((n_robots, rows + 2, cols + 2), dtype=np.int32)
        self.count = 1
        self._allocate(max(_START_SLOTS * n_robots, 16))

    def _allocate(self, capacity: int) -> None:
        """Pools of ``capacity`` slots, keeping the slots in use."""
        used = self.count
        values = np.zeros((capacity, TILE, TILE), dtype=np.float32)
        slots = np.zeros((capacity, 4), dtype=np.int32)
        if used > 1:
            values[:used], slots[:used] = self.values[:used], self.slots[:used]
        self.values, self.slots = values, slots
        self._match_spare()

    def _match_spare(self) -> None:
        """A spare pool and table as large as the pool, the old ones let go first."""
        self.spare = self.spare_slots = None
        # The physics writes every open slot of the spare pool and table: only the zero
        # slot needs setting.
        self.spare = np.empty_like(self.values)
        self.spare[0] = 0.0
        self.spare_slots = np.zeros_like(self.slots)

    @property
    def open_tiles(self) -> int:
        """Tiles open over all robots."""
        return self.count - 1

    def advance(
        self,
        robot_pos: np.ndarray,
        deposit_level: np.ndarray,
        deposit_unit: np.float32,
        total: np.ndarray,
    ) -> None:
        """Deposit ``level[i] · unit`` into field ``i`` at robot ``i``'s cell, then one
        physics step of every field (see the module).

        Args:
            robot_pos: (n, 2) int64 robot cells.
            deposit_level: (n,) int64 levels; ``deposit_unit`` float32 per level.
            total: (H, W) float64 receiving the sum of all fields after the step (added
                in robot order, as the dense kernel adds them), or a (1, 1) array.
        """
        if self.values.shape[0] - self.count < self._margin():
            # Grown here rather than in the kernel, the spare let go first: at no moment
            # are more than the old pool and the new pools held.
            self.spare = self.spare_slots = None
            self._allocate(self.values.shape[0] * 3 // 2 + 2 * self.shape[0])
        ordered = self.count
        self.values, self.slots, self.count = open_tiles(
            self.values, self.slots, self.count, self.tile_map, robot_pos, deposit_level,
            deposit_unit, self.spreads,
        )  # fmt: skip
        if self.spare.shape[0] != self.values.shape[0]:
            # The pool grew and its old arrays are gone: only now the spare follows, so
            # that the old and new spares are never held at once.
            self._match_spare()
        kept = diffuse(
            self.values, self.spare, self.slots, self.spare_slots, ordered, self.count,
            self.tile_map, self.keep, self.share, self.flush_below, total,
        )  # fmt: skip
        self.values, self.spare = self.spare, self.values
        self.slots, self.spare_slots, self.count = self.spare_slots, self.slots, kept
        if self.values.shape[0] > 4 * (self.count + self._margin()):
            # Trails shrank: give back the slots, keeping room to grow again.
            self._allocate(2 * (self.count + self._margin()))

    def _margin(self) -> int:
        """Free slots kept ahead of a step: what deposits and spreading may open."""
        return 2 * self.shape[0] + self.count // 8

    @property
    def nbytes(self) -> int:
        """Bytes the store holds: pools, slot table and tile map."""
        arrays = (self.values, self.spare, self.slots, self.spare_slots, self.tile_map)
        return sum(a.nbytes for a in arrays)

    def _blocks(self, robots: np.ndarray) -> np.ndarray:
        """(len(robots), H, W) float32 dense fields of ``robots``."""
        rows, cols = self.tile_map.shape[1] - 2, self.tile_map.shape[2] - 2
        index = np.full(self.shape[0], -1, dtype=np.int64)
        index[robots] = np.arange(len(robots))
        table = self.slots[1 : self.count]
        chosen = np.flatnonzero(index[table[:, 0]] >= 0)
        blocks = np.zeros((len(robots), rows, cols, TILE, TILE), dtype=np.float32)
        where = index[table[chosen, 0]], table[chosen, 1], table[chosen, 2]
        blocks[where] = self.values[1 + chosen]
        grid = blocks.transpose(0, 1, 3, 2, 4).reshape(len(robots), rows * TILE, -1)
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

_ROBOT, _ROW, _COL, _EDGES = 0, 1, 2, 3
_LAST = TILE - 1


@njit(cache=True, nogil=True)
def open_tiles(
    values, slots, count, tile_map, robot_pos, deposit_level, deposit_unit, spreads
):  # fmt: skip
    """Deposits, and the tiles diffusion reaches this step, opened (steps 1 and 2).

    Args:
        values: (capacity, TILE, TILE) float32 pool of the fields.
        slots: (capacity, 4) int32 slot table of :class:`TiledFields`.
        count: Slots in use.
        tile_map: (n, rows + 2, cols + 2) int32, updated in place.
        robot_pos: (n, 2) int64 robot cells.
        deposit_level: (n,) int64 levels; ``deposit_unit`` float32 per level.
        spreads: Whether diffusion may carry pheromone across a tile's edge.

    Returns:
        ``(values, slots, count)``: new arrays 1.5× as large if they had to grow; the
        tiles opened are the slots from the old ``count`` on.
    """
    for i in range(robot_pos.shape[0]):
        if deposit_level[i]:
            # The dense kernel's expression, for the same float32 amount.
            amount = np.float32(deposit_level[i] * deposit_unit)
            r, c = robot_pos[i, 0], robot_pos[i, 1]
            tr, tc, y, x = r // TILE, c // TILE, r % TILE, c % TILE
            slot = tile_map[i, tr + 1, tc + 1]
            if slot == 0:
                if count == values.shape[0]:
                    values, slots = _grown(values, slots)
                slot = _open(values, slots, tile_map, count, i, tr, tc)
                count += 1
            values[slot, y, x] += amount
            slots[slot, _EDGES] |= _edge_bits(y, x)
    if spreads:
        # Tiles opened here hold zeros: they spread nothing this step.
        for s in range(1, count):
            edges = slots[s, _EDGES]
            if edges == 0:
                continue
            robot, tr, tc = slots[s, _ROBOT], slots[s, _ROW], slots[s, _COL]
            for bit in range(9):
                nr, nc = tr + bit // 3 - 1, tc + bit % 3 - 1
                if not (edges >> bit) & 1 or tile_map[robot, nr + 1, nc + 1] != 0:
                    continue
                if count == values.shape[0]:
                    values, slots = _grown(values, slots)
                _open(values, slots, tile_map, count, robot, nr, nc)
                count += 1
    return values, slots, count


@njit(cache=True, nogil=True)
def diffuse(
    values, spare, slots, spare_slots, ordered, count, tile_map, keep, share, flush_below,
    total,
):  # fmt: skip
    """One physics step of every open tile, written in order into ``spare`` and
    ``spare_slots``, tiles left all 0 closed (steps 3 and 4).

    Args:
        values, spare: (capacity, TILE, TILE) float32 pools: the fields now, and scratch.
        slots, spare_slots: (capacity, 4) int32 slot tables: the one of ``values``, and
            scratch.
        ordered: Slots ``1 … ordered − 1`` are in (robot, row, column) order; those
            after them were opened this step.
        count: Slots in use.
        tile_map: (n, rows + 2, cols + 2) int32, updated in place to the new slots.
        keep, share: (rows, cols, TILE, TILE) float32 weights per tile, 0 on walls and
            padding.
        flush_below: float32 floor.
        total: (H, W) float64 receiving the sum of all fields after the step, or a
            (1, 1) array.

    Returns:
        Slots in use in ``spare``, the zero slot included.
    """
    order = _in_order(slots, ordered, count, tile_map.shape[1], tile_map.shape[2])
    halo = np.zeros((TILE + 2, TILE + 2), dtype=values.dtype)
    kept = 1
    for s in order:
        robot, tr, tc = slots[s, _ROBOT], slots[s, _ROW], slots[s, _COL]
        _fill_halo(halo, values, tile_map[robot], tr + 1, tc + 1, s)
        _diffuse_tile(halo, keep[tr, tc], share[tr, tc], flush_below, spare, kept)
        edges = _edges_of(spare, kept)
        if edges != 0 or _carries(spare, kept):
            spare_slots[kept, _ROBOT], spare_slots[kept, _ROW] = robot, tr
            spare_slots[kept, _COL], spare_slots[kept, _EDGES] = tc, edges
            kept += 1
    for s in range(1, count):
        tile_map[slots[s, _ROBOT], slots[s, _ROW] + 1, slots[s, _COL] + 1] = 0
    for s in range(1, kept):
        tile_map[spare_slots[s, _ROBOT], spare_slots[s, _ROW] + 1, spare_slots[s, _COL] + 1] = s
    if total.shape[0] > 1:
        _sum_fields(spare, spare_slots, kept, total)
    return kept


@njit(cache=True, nogil=True)
def _in_order(slots, ordered, count, rows, cols):
    """Slots ``1 … count − 1`` in (robot, row, column) order; ``1 … ordered − 1`` already
    are, the tiles opened this step after them are sorted and merged in."""
    opened = np.empty(count - ordered, dtype=np.int64)
    for k in range(count - ordered):
        opened[k] = _key(slots, ordered + k, rows, cols)
    rank = np.argsort(opened)
    order = np.empty(count - 1, dtype=np.int64)
    old, new = 1, 0
    for k in range(count - 1):
        take_new = new < rank.shape[0] and (
            old >= ordered or _key(slots, old, rows, cols) > opened[rank[new]]
        )
        if take_new:
            order[k] = ordered + rank[new]
            new += 1
        else:
            order[k] = old
            old += 1
    return order


@njit(cache=True, nogil=True, inline="always")
def _key(slots, s, rows, cols):
    """Sort key of slot ``s``: its robot, then its tile's row and column."""
    return (np.int64(slots[s, _ROBOT]) * rows + slots[s, _ROW]) * cols + slots[s, _COL]


@njit(cache=True, nogil=True)
def _grown(values, slots):
    """The pool and slot table half as large again, the slots in use copied."""
    capacity = values.shape[0]
    larger = capacity + capacity // 2 + 1
    grown = np.zeros((larger, TILE, TILE), dtype=values.dtype)
    grown[:capacity] = values
    table = np.zeros((larger, slots.shape[1]), dtype=slots.dtype)
    table[:capacity] = slots
    return grown, table


@njit(cache=True, nogil=True, inline="always")
def _open(values, slots, tile_map, slot, robot, tr, tc):
    """Open robot ``robot``'s tile (tr, tc) in ``slot``, all zeros."""
    values[slot] = 0.0
    slots[slot, _ROBOT], slots[slot, _ROW], slots[slot, _COL] = robot, tr, tc
    slots[slot, _EDGES] = 0
    tile_map[robot, tr + 1, tc + 1] = slot
    return slot


@njit(cache=True, nogil=True, inline="always")
def _edge_bits(y, x):
    """Mask of the neighbours a value at cell (y, x) of a tile reaches by diffusion."""
    bits = 0
    for dr in range(-1, 2):
        if (dr < 0 and y != 0) or (dr > 0 and y != _LAST):
            continue
        for dc in range(-1, 2):
            if (dc < 0 and x != 0) or (dc > 0 and x != _LAST) or (dr == 0 and dc == 0):
                continue
            bits |= 1 << (3 * (dr + 1) + dc + 1)
    return bits


@njit(cache=True, nogil=True, inline="always")
def _edges_of(values, s):
    """Mask of the neighbours of tile ``s`` that its facing cells reach by diffusion."""
    top = bottom = left = right = False
    for k in range(TILE):
        top |= values[s, 0, k] != 0
        bottom |= values[s, _LAST, k] != 0
        left |= values[s, k, 0] != 0
        right |= values[s, k, _LAST] != 0
    bits = (top << 1) | (bottom << 7) | (left << 3) | (right << 5)
    bits |= (values[s, 0, 0] != 0) << 0 | (values[s, 0, _LAST] != 0) << 2
    bits |= (values[s, _LAST, 0] != 0) << 6 | (values[s, _LAST, _LAST] != 0) << 8
    return bits


@njit(cache=True, nogil=True, inline="always")
def _carries(values, s):
    """Whether any cell of tile ``s`` holds pheromone."""
    nonzero = 0
    for y in range(TILE):
        for x in range(TILE):
            nonzero += values[s, y, x] != 0
    return nonzero > 0


@njit(cache=True, nogil=True, inline="always")
def _fill_halo(halo, values, robot_tiles, mr, mc, s):
    """(TILE+2, TILE+2) cells around tile ``s`` (map cell (mr, mc)): its own and its
    neighbours' facing cells; a closed neighbour is slot 0, all zeros."""
    end = TILE + 1
    for y in range(TILE):
        for x in range(TILE):
            halo[y + 1, x + 1] = values[s, y, x]
    up, down = robot_tiles[mr - 1, mc], robot_tiles[mr + 1, mc]
    left, right = robot_tiles[mr, mc - 1], robot_tiles[mr, mc + 1]
    for k in range(TILE):
        halo[0, k + 1] = values[up, _LAST, k]
        halo[end, k + 1] = values[down, 0, k]
        halo[k + 1, 0] = values[left, k, _LAST]
        halo[k + 1, end] = values[right, k, 0]
    halo[0, 0] = values[robot_tiles[mr - 1, mc - 1], _LAST, _LAST]
    halo[0, end] = values[robot_tiles[mr - 1, mc + 1], _LAST, 0]
    halo[end, 0] = values[robot_tiles[mr + 1, mc - 1], 0, _LAST]
    halo[end, end] = values[robot_tiles[mr + 1, mc + 1], 0, 0]


@njit(cache=True, nogil=True, inline="always")
def _diffuse_tile(halo, keep, share, flush_below, out, s):
    """One physics step of a tile from its halo and its (TILE, TILE) weights, into
    ``out[s]``.

    The same float32 expression as :func:`stigmergy.kernels._diffuse_row`, neighbours
    added in the same order, so both storages give the same bits.
    """
    zero = out.dtype.type(0.0)
    for y in range(TILE):
        for x in range(TILE):
            around = (
                halo[y, x] + halo[y, x + 1] + halo[y, x + 2]
                + halo[y + 1, x] + halo[y + 1, x + 2]
                + halo[y + 2, x] + halo[y + 2, x + 1] + halo[y + 2, x + 2]
            )  # fmt: skip
            value = keep[y, x] * halo[y + 1, x + 1] + share[y, x] * around
            out[s, y, x] = value if value >= flush_below else zero


@njit(cache=True, nogil=True)
def _sum_fields(values, slots, count, total):
    """``total`` = the sum of all fields in float64; the slots are in robot order, so
    each cell adds the fields in robot order, as the dense kernel does."""
    total[:] = 0.0
    height, width = total.shape
    for s in range(1, count):
        r0, c0 = slots[s, _ROW] * TILE, slots[s, _COL] * TILE
        for y in range(min(TILE, height - r0)):
            for x in range(min(TILE, width - c0)):
                total[r0 + y, c0 + x] += values[s, y, x]


@njit(cache=True, nogil=True)
def read_windows(
    values, slots, count, tile_map, total, robot_pos, robot_heading, window, grid_shape,
    own_out, others_out,
):  # fmt: skip
    """The pheromone sensor of every robot, read from the tiles; the values of
    :func:`stigmergy.kernels.read_sensors`.

    Args:
        values, slots, count, tile_map: A :class:`TiledFields`' pool and tables.
        total: (H, W) float64 sum of all fields (from :func:`diffuse`), or a (1, 1)
            array: sum the others' fields per window cell.
        robot_pos: (n, 2) int64; robot_heading: (n,) int64.
        window: (8, k², 2) int64 offsets of the window per heading.
        grid_shape: (H, W) of the grid.
        own_out, others_out: (n, k²) float32 outputs, written in place.
    """
    height, width = grid_shape
    use_total = total.shape[0] == height and total.shape[1] == width
    n, cols = tile_map.shape[0], tile_map.shape[2] - 2
    if not use_total:
        # Per grid tile, the slots of the robots that have it open, in robot order: the
        # others' sum adds the same non-zero values in the same order as the dense one.
        starts = np.zeros((tile_map.shape[1] - 2) * cols + 1, dtype=np.int64)
        for s in range(1, count):
            starts[1 + slots[s, _ROW] * cols + slots[s, _COL]] += 1
        for t in range(starts.shape[0] - 1):
            starts[t + 1] += starts[t]
        members = np.empty(count, dtype=np.int64)
        filled = starts[:-1].copy()
        for s in range(1, count):  # in robot order
            t = slots[s, _ROW] * cols + slots[s, _COL]
            members[filled[t]] = s
            filled[t] += 1
    for i in range(n):
        r0, c0, offsets = robot_pos[i, 0], robot_pos[i, 1], window[robot_heading[i]]
        for cell in range(offsets.shape[0]):
            r = min(max(r0 + offsets[cell, 0], 0), height - 1)
            c = min(max(c0 + offsets[cell, 1], 0), width - 1)
            tr, tc, y, x = r // TILE, c // TILE, r % TILE, c % TILE
            own = values[tile_map[i, tr + 1, tc + 1], y, x]
            if use_total:
                others = max(total[r, c] - own, 0.0)
            else:
                others = 0.0
                t = tr * cols + tc
                for k in range(starts[t], starts[t + 1]):
                    s = members[k]
                    if slots[s, _ROBOT] != i:
                        others += values[s, y, x]
            own_out[i, cell] = own
            others_out[i, cell] = others
