"""What compiled robots remember, in arrays: cell maps, cell lists and loop counts.

A per-robot policy keeps Python sets and dicts of ``(row, col)`` cells in its
odometry frame; the compiled robots keep them in two arrays, the items of ``store``
(a typed list, so that a grown array can replace the old one between steps):

* ``grids = store[0]`` — (n, 2, h, w) int64: for robot ``i``, layer 0 the flags of the
  cells it knows of (:data:`SOLID`, :data:`GOAL_A`, :data:`GOAL_B`, :data:`KNOWN_B`),
  layer 1 the step until which a cell is ignored (-1: not ignored). Cell ``(row, col)``
  is at ``grids[i, :, row - origin[i, 0], col - origin[i, 1]]``: each robot has its own
  window of ``h × w`` cells of its own odometry frame, which :func:`make_room` moves
  (and, when one robot needs it, widens for all) to hold every cell the robot may have
  written — within 5 cells of its bounding box — and those its next step may write. So
  ``h × w`` follows the ground a robot covers, not the arena.
* ``cells = store[1]`` — (n, 3, capacity, 2) int64: the first ``counts[i, kind]`` rows
  of ``cells[i, kind]`` are the cells of one flag that the rules iterate over (kind 0
  goal A, 1 goal B, 2 known type B), in no particular order (the rules that iterate
  break ties by cell).
* a loop watchdog (:class:`agents.watchdog.LoopWatchdog`) per robot: an open-addressing
  table of visit counts per ``(row, col, heading)`` with ``2 · window`` slots or more,
  which a window of visits can never fill, and the list of the slots in use, to clear.

The functions of a robot's step get its own grid and lists (``grids[i]``, ``cells[i,
k]``) and are compiled without reference counting (``_nrt=False``): they allocate
nothing, and counting the references of the arrays they pass one another would cost
more than the rules. What allocates (:func:`make_room`) runs between robots' steps,
when :func:`has_room` says so.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.typed import List

SOLID, GOAL_A, GOAL_B, KNOWN_B = 1, 2, 4, 8
#: Cell-list kinds, and the flag each lists.
GOAL_A_CELLS, GOAL_B_CELLS, KNOWN_B_CELLS = 0, 1, 2
LISTED_FLAG = (GOAL_A, GOAL_B, KNOWN_B)
#: Cells a grid is made larger than needed by, on each side, when it grows.
MARGIN = 16
#: Cells around the robot that a step may write (4), and one more for its move.
REACH = 5
_FIRST_SIZE = 2 * (MARGIN + REACH) + 1
_FIRST_CAPACITY = 16

#: Columns of the watchdog's ``meta`` array (``WD_SHIFT``: 64 − log2 of the table size).
WD_IN_USE, WD_AGE, WD_DETECTIONS, WD_SHIFT = 0, 1, 2, 3
_HASH = -7046029254386353131  # 0x9E3779B97F4A7C15 as int64: Fibonacci hashing


@njit(cache=True)
def new_memory(n: int) -> tuple:
    """``(store, origin, counts)`` of ``n`` robots that know nothing yet."""
    grids = np.zeros((n, 2, _FIRST_SIZE, _FIRST_SIZE), dtype=np.int64)
    grids[:, 1] = -1
    store = List()
    store.append(grids)
    store.append(np.zeros((n, 3, _FIRST_CAPACITY, 2), dtype=np.int64))
    origin = np.full((n, 2), -(MARGIN + REACH), dtype=np.int64)
    counts = np.zeros((n, 3), dtype=np.int64)
    return store, origin, counts


def new_watchdog(n: int, window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(keys, visits, slots, meta)`` of ``n`` empty watchdogs forgetting after ``window``."""
    bits = int(2 * window + 2).bit_length()
    keys = np.full((n, 1 << bits), -1, dtype=np.int64)
    visits = np.zeros((n, 1 << bits), dtype=np.int64)
    slots = np.zeros((n, window + 1), dtype=np.int64)
    meta = np.zeros((n, 4), dtype=np.int64)
    meta[:, WD_SHIFT] = 64 - bits
    return keys, visits, slots, meta


# -- room for a step ---------------------------------------------------------------------


@njit(cache=True, nogil=True, _nrt=False)
def has_room(grids, cells, origin, counts, i: int, row: int, col: int) -> bool:
    """Whether robot ``i``, at ``(row, col)``, can take a step: its grid holds every cell
    within :data:`REACH` of it, and each of its lists has room for one more cell (a step
    adds at most one)."""
    r, c = row - origin[i, 0], col - origin[i, 1]
    if r < REACH or c < REACH or r + REACH >= grids.shape[2] or c + REACH >= grids.shape[3]:
        return False
    capacity = cells.shape[2]
    return counts[i, 0] < capacity and counts[i, 1] < capacity and counts[i, 2] < capacity


@njit(cache=True, nogil=True)
def make_room(store, origin, counts, i: int, box) -> None:
    """Make :func:`has_room` true for robot ``i``, whose writes all lie within
    :data:`REACH` of ``box`` = ``(row_min, row_max, col_min, col_max)``, its bounding box
    with its position in it: move its window over its frame, after widening every
    robot's if that is too small; double every list's capacity if one is full."""
    grids = store[0]
    low_row, high_row = box[0] - REACH, box[1] + REACH
    low_col, high_col = box[2] - REACH, box[3] + REACH
    height, width = grids.shape[2], grids.shape[3]
    if high_row - low_row + 1 > height or high_col - low_col + 1 > width:
        height = max(height, high_row - low_row + 1 + 2 * MARGIN)
        width = max(width, high_col - low_col + 1 + 2 * MARGIN)
        wider = np.zeros((grids.shape[0], 2, height, width), dtype=np.int64)
        wider[:, 1] = -1
        wider[:, :, : grids.shape[2], : grids.shape[3]] = grids  # same origins
        store[0] = grids = wider
    old_row, old_col = origin[i, 0], origin[i, 1]
    new_row = low_row - (height - (high_row - low_row + 1)) // 2
    new_col = low_col - (width - (high_col - low_col + 1)) // 2
    if new_row != old_row or new_col != old_col:
        old = grids[i].copy()
        grids[i, 0] = 0
        grids[i, 1] = -1
        # the cells both windows hold, in frame coordinates
        top, bottom = max(old_row, new_row), min(old_row, new_row) + height
        left, right = max(old_col, new_col), min(old_col, new_col) + width
        if top < bottom and left < right:
            grids[i, :, top - new_row : bottom - new_row, left - new_col : right - new_col] = old[
                :, top - old_row : bottom - old_row, left - old_col : right - old_col
            ]
        origin[i, 0], origin[i, 1] = new_row, new_col
    cells = store[1]
    capacity = cells.shape[2]
    if counts[i, 0] >= capacity or counts[i, 1] >= capacity or counts[i, 2] >= capacity:
        bigger = np.zeros((cells.shape[0], 3, 2 * capacity, 2), dtype=np.int64)
        bigger[:, :, :capacity] = cells
        store[1] = bigger


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def read(grid, origin, i: int, layer: int, row: int, col: int, default: int) -> int:
    """Layer ``layer`` of cell ``(row, col)`` in robot ``i``'s ``grid``; ``default`` off it."""
    r, c = row - origin[i, 0], col - origin[i, 1]
    if r < 0 or c < 0 or r >= grid.shape[1] or c >= grid.shape[2]:
        return default
    return grid[layer, r, c]


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def write(grid, origin, i: int, layer: int, row: int, col: int, value: int) -> None:
    """Set layer ``layer`` of cell ``(row, col)`` in robot ``i``'s ``grid``, which
    :func:`ensure` has made large enough."""
    r, c = row - origin[i, 0], col - origin[i, 1]
    if r < 0 or c < 0 or r >= grid.shape[1] or c >= grid.shape[2]:
        raise IndexError("a cell outside the robot's memory grid was written")
    grid[layer, r, c] = value


@njit(cache=True, nogil=True, _nrt=False)
def has_flag(grid, origin, i: int, row: int, col: int, flag: int) -> bool:
    return (read(grid, origin, i, 0, row, col, 0) & flag) != 0


@njit(cache=True, nogil=True, _nrt=False)
def set_flag(grid, origin, i: int, row: int, col: int, flag: int) -> None:
    write(grid, origin, i, 0, row, col, read(grid, origin, i, 0, row, col, 0) | flag)


@njit(cache=True, nogil=True, _nrt=False)
def ignored_until(grid, origin, i: int, row: int, col: int) -> int:
    """The step until which robot ``i`` ignores the cell (-1 if it never did)."""
    return read(grid, origin, i, 1, row, col, -1)


# -- listed cells -----------------------------------------------------------------------


@njit(cache=True, nogil=True, _nrt=False)
def add_cell(grid, origin, listed, counts, i: int, kind: int, row: int, col: int) -> None:
    """Add ``(row, col)`` to robot ``i``'s cells of ``kind``, ``listed`` (a set: once only),
    which :func:`ensure` has left room in."""
    flag = LISTED_FLAG[kind]
    if has_flag(grid, origin, i, row, col, flag):
        return
    set_flag(grid, origin, i, row, col, flag)
    count = counts[i, kind]
    if count == listed.shape[0]:
        raise IndexError("a cell list of the robot is full")
    listed[count, 0], listed[count, 1] = row, col
    counts[i, kind] = count + 1


@njit(cache=True, nogil=True, _nrt=False)
def discard_cell(grid, origin, listed, counts, i: int, kind: int, row: int, col: int) -> None:
    """Remove ``(row, col)`` from robot ``i``'s cells of ``kind``, ``listed``, if there."""
    flag = LISTED_FLAG[kind]
    if not has_flag(grid, origin, i, row, col, flag):
        return
    write(grid, origin, i, 0, row, col, read(grid, origin, i, 0, row, col, 0) & ~flag)
    last = counts[i, kind] - 1
    for k in range(last + 1):
        if listed[k, 0] == row and listed[k, 1] == col:
            listed[k, 0], listed[k, 1] = listed[last, 0], listed[last, 1]
            break
    counts[i, kind] = last


# -- the loop watchdog -------------------------------------------------------------------


@njit(cache=True, nogil=True, _nrt=False)
def watchdog_progress(keys, visits, slots, meta, i: int) -> None:
    """:meth:`LoopWatchdog.progress`: forget the visits."""
    for k in range(meta[i, WD_IN_USE]):
        slot = slots[i, k]
        keys[i, slot] = -1
        visits[i, slot] = 0
    meta[i, WD_IN_USE] = 0
    meta[i, WD_AGE] = 0


@njit(cache=True, nogil=True, _nrt=False)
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
    # the top bits of the product: every bit of the key reaches them
    slot = ((key * _HASH) >> meta[i, WD_SHIFT]) & mask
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
