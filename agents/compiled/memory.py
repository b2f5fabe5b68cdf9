"""What compiled robots remember, in arrays: cell maps, cell lists and loop counts.

A per-robot policy keeps Python sets and dicts of ``(row, col)`` cells in its
odometry frame; a compiled one keeps, for robot ``i``:

* ``grids[i]`` — (2, h, w) int64 over the cells it knows of: layer 0 the cell's
  flags (:data:`SOLID`, :data:`GOAL_A`, :data:`GOAL_B`, :data:`KNOWN_B`), layer 1
  the step until which the cell is ignored (-1: not ignored). Cell ``(row, col)``
  is at ``[row - origin[i, 0], col - origin[i, 1]]``; the grid grows (by
  :data:`MARGIN` cells past the cell written) whenever a cell outside it is written,
  so its size follows the ground the robot has covered, not the arena's.
* ``cells[3 * i + kind]`` — (capacity, 2) int64, the first ``counts[i, kind]`` rows
  the cells of a flag that the rules iterate over (kind 0 goal A, 1 goal B, 2 known
  type B), in no particular order: the rules that iterate break ties by cell.
* a loop watchdog (:class:`agents.watchdog.LoopWatchdog`): an open-addressing table
  of visit counts per ``(row, col, heading)`` with ``2 · window`` slots or more, which
  a window of visits can never fill, and the list of the slots in use, to clear.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.typed import List

SOLID, GOAL_A, GOAL_B, KNOWN_B = 1, 2, 4, 8
#: Cell-list kinds, and the flag each lists.
GOAL_A_CELLS, GOAL_B_CELLS, KNOWN_B_CELLS = 0, 1, 2
LISTED_FLAG = (GOAL_A, GOAL_B, KNOWN_B)
MARGIN = 16
_FIRST_SIZE = 2 * MARGIN + 1
_FIRST_CAPACITY = 16

#: Columns of the watchdog's ``meta`` array.
WD_IN_USE, WD_AGE, WD_DETECTIONS = 0, 1, 2
_HASH = -7046029254386353131  # 0x9E3779B97F4A7C15 as int64: Fibonacci hashing


@njit(cache=True)
def new_memory(n: int) -> tuple:
    """``(grids, origin, cells, counts)`` of ``n`` robots that know nothing yet."""
    grids = List()
    cells = List()
    for _ in range(n):
        grid = np.zeros((2, _FIRST_SIZE, _FIRST_SIZE), dtype=np.int64)
        grid[1] = -1
        grids.append(grid)
        for _ in range(3):
            cells.append(np.zeros((_FIRST_CAPACITY, 2), dtype=np.int64))
    origin = np.full((n, 2), -MARGIN, dtype=np.int64)
    counts = np.zeros((n, 3), dtype=np.int64)
    return grids, origin, cells, counts


def new_watchdog(n: int, window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(keys, visits, slots, meta)`` of ``n`` empty watchdogs forgetting after ``window``."""
    capacity = 1 << int(2 * window + 2).bit_length()
    keys = np.full((n, capacity), -1, dtype=np.int64)
    visits = np.zeros((n, capacity), dtype=np.int64)
    slots = np.zeros((n, window + 1), dtype=np.int64)
    meta = np.zeros((n, 3), dtype=np.int64)
    return keys, visits, slots, meta


# -- the cell grid ----------------------------------------------------------------------


@njit(cache=True, nogil=True)
def read(grids, origin, i: int, layer: int, row: int, col: int, default: int) -> int:
    """Layer ``layer`` of cell ``(row, col)`` of robot ``i``; ``default`` off the grid."""
    grid = grids[i]
    r, c = row - origin[i, 0], col - origin[i, 1]
    if r < 0 or c < 0 or r >= grid.shape[1] or c >= grid.shape[2]:
        return default
    return grid[layer, r, c]


@njit(cache=True, nogil=True)
def write(grids, origin, i: int, layer: int, row: int, col: int, value: int) -> None:
    """Set layer ``layer`` of cell ``(row, col)`` of robot ``i``, growing its grid."""
    grid = grids[i]
    r, c = row - origin[i, 0], col - origin[i, 1]
    if r < 0 or c < 0 or r >= grid.shape[1] or c >= grid.shape[2]:
        grid = _grow(grids, origin, i, row, col)
        r, c = row - origin[i, 0], col - origin[i, 1]
    grid[layer, r, c] = value


@njit(cache=True, nogil=True)
def _grow(grids, origin, i: int, row: int, col: int):
    old = grids[i]
    row0, col0 = origin[i, 0], origin[i, 1]
    row1, col1 = row0 + old.shape[1], col0 + old.shape[2]  # exclusive
    new_row0, new_col0 = min(row0, row - MARGIN), min(col0, col - MARGIN)
    new_row1, new_col1 = max(row1, row + MARGIN + 1), max(col1, col + MARGIN + 1)
    grid = np.zeros((2, new_row1 - new_row0, new_col1 - new_col0), dtype=np.int64)
    grid[1] = -1
    grid[:, row0 - new_row0 : row1 - new_row0, col0 - new_col0 : col1 - new_col0] = old
    grids[i] = grid
    origin[i, 0], origin[i, 1] = new_row0, new_col0
    return grid


@njit(cache=True, nogil=True)
def has_flag(grids, origin, i: int, row: int, col: int, flag: int) -> bool:
    return (read(grids, origin, i, 0, row, col, 0) & flag) != 0


@njit(cache=True, nogil=True)
def set_flag(grids, origin, i: int, row: int, col: int, flag: int) -> None:
    write(grids, origin, i, 0, row, col, read(grids, origin, i, 0, row, col, 0) | flag)


@njit(cache=True, nogil=True)
def ignored_until(grids, origin, i: int, row: int, col: int) -> int:
    """The step until which robot ``i`` ignores the cell (-1 if it never did)."""
    return read(grids, origin, i, 1, row, col, -1)


# -- listed cells -----------------------------------------------------------------------


@njit(cache=True, nogil=True)
def add_cell(grids, origin, cells, counts, i: int, kind: int, row: int, col: int) -> None:
    """Add ``(row, col)`` to robot ``i``'s cells of ``kind`` (a set: once only)."""
    flag = LISTED_FLAG[kind]
    if has_flag(grids, origin, i, row, col, flag):
        return
    set_flag(grids, origin, i, row, col, flag)
    slot = 3 * i + kind
    listed = cells[slot]
    count = counts[i, kind]
    if count == listed.shape[0]:
        bigger = np.zeros((2 * count, 2), dtype=np.int64)
        bigger[:count] = listed
        cells[slot] = listed = bigger
    listed[count, 0], listed[count, 1] = row, col
    counts[i, kind] = count + 1


@njit(cache=True, nogil=True)
def discard_cell(grids, origin, cells, counts, i: int, kind: int, row: int, col: int) -> None:
    """Remove ``(row, col)`` from robot ``i``'s cells of ``kind`` if it is there."""
    flag = LISTED_FLAG[kind]
    if not has_flag(grids, origin, i, row, col, flag):
        return
    write(grids, origin, i, 0, row, col, read(grids, origin, i, 0, row, col, 0) & ~flag)
    listed = cells[3 * i + kind]
    last = counts[i, kind] - 1
    for k in range(last + 1):
        if listed[k, 0] == row and listed[k, 1] == col:
            listed[k, 0], listed[k, 1] = listed[last, 0], listed[last, 1]
            break
    counts[i, kind] = last


# -- the loop watchdog -------------------------------------------------------------------


@njit(cache=True, nogil=True)
def watchdog_progress(keys, visits, slots, meta, i: int) -> None:
    """:meth:`LoopWatchdog.progress`: forget the visits."""
    for k in range(meta[i, WD_IN_USE]):
        slot = slots[i, k]
        keys[i, slot] = -1
        visits[i, slot] = 0
    meta[i, WD_IN_USE] = 0
    meta[i, WD_AGE] = 0


@njit(cache=True, nogil=True)
def watchdog_visit(
    keys, visits, slots, meta, i: int, row: int, col: int, heading: int, repeats: int, window: int
) -> bool:
    """:meth:`LoopWatchdog.visit`: record a moving step; True when it closes a loop."""
    meta[i, WD_AGE] += 1
    if meta[i, WD_AGE] > window:
        watchdog_progress(keys, visits, slots, meta, i)
        meta[i, WD_AGE] = 1
    key = (((row + (1 << 28)) << 32) | ((col + (1 << 28)) << 3)) | heading
    mask = keys.shape[1] - 1
    slot = ((key * _HASH) >> 24) & mask
    while keys[i, slot] != -1 and keys[i, slot] != key:
        slot = (slot + 1) & mask
    count = visits[i, slot] + 1
    if count >= repeats:
        meta[i, WD_DETECTIONS] += 1
        watchdog_progress(keys, visits, slots, meta, i)
        return True
    if keys[i, slot] == -1:
        keys[i, slot] = key
        slots[i, meta[i, WD_IN_USE]] = slot
        meta[i, WD_IN_USE] += 1
    visits[i, slot] = count
    return False
