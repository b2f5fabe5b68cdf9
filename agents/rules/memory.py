"""What a robot remembers of cells, in arrays: a map, cell lists and loop counts.

Cells are ``(row, col)`` offsets in the robot's odometry frame. A team keeps its robots'
memories in one store (:func:`new_store`); a rule sees its own robot's as a
:class:`Memory` of four views (:func:`memory_of`):

* ``grid`` — (2, h, w) int64: layer 0 the flags of the cells the robot knows of
  (:data:`SOLID`, :data:`GOAL_A`, :data:`GOAL_B`, :data:`KNOWN_B`, and above
  :data:`TRAIL_SHIFT` the number of the trail run that passed the cell), layer 1 the step
  until which a cell is ignored (-1: never). Cell ``(row, col)`` is at ``grid[:, row -
  origin_row, col - origin_col]``: each robot has its own window of ``h × w`` cells,
  which :func:`make_room` moves (and, when one robot needs it, widens for all) so that
  it holds every cell the robot has written and every cell its next step may write
  (within :data:`REACH` of its position). So ``h × w`` follows the ground a robot
  covers, not the arena; reading a cell outside the window gives the default, as it
  was never written.
* ``cells`` — (4, capacity, 2) int64: the first ``meta[COUNT + kind]`` rows of
  ``cells[kind]`` are the cells of one flag that rules iterate over (kind 0 goal A, 1
  goal B, 2 known type B), in no particular order (the rules that iterate break ties by
  cell); ``cells[SCRATCH]`` is room for a rule's own list of at most as many cells.
* ``meta`` — (N_META,) int64: the window's origin and largest useful size, the lists'
  lengths and the watchdog's counters (the columns named below).
* ``visits`` — (3, S) int64, the loop watchdog: an open-addressing table of visit counts
  per ``(row, col, heading)`` (row 0 the keys, row 1 the counts) with ``S ≥ 2 · window``
  slots, which a window of visits never fills, and in row 2 the slots in use, to clear.

The functions of a robot's step allocate nothing; what allocates (:func:`make_room`)
runs between robots' steps, when :func:`has_room` says so.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from agents.rules.compiler import rule

SOLID, GOAL_A, GOAL_B, KNOWN_B = 1, 2, 4, 8
#: Bits of a cell's flags below the trail run's number.
TRAIL_SHIFT = 8
#: Cell-list kinds, and the flag each lists; ``SCRATCH`` is a rule's own room.
GOAL_A_CELLS, GOAL_B_CELLS, KNOWN_B_CELLS, SCRATCH = 0, 1, 2, 3
LISTED_FLAG = (GOAL_A, GOAL_B, KNOWN_B)
#: Columns of ``meta``: the window's origin, the lists' lengths (``COUNT + kind``), the
#: watchdog's slots in use, age and detections, its hash shift (64 − log2 of S), the
#: box of cells written from outside the rules (:class:`MemoryView`), which the window
#: keeps in view (``PINNED`` 1 once there is one), and the window's largest useful size.
ORIGIN_ROW, ORIGIN_COL, COUNT = 0, 1, 2
WD_IN_USE, WD_AGE, WD_DETECTIONS, WD_SHIFT = 5, 6, 7, 8
PINNED, PIN_ROW_MIN, PIN_ROW_MAX, PIN_COL_MIN, PIN_COL_MAX = 9, 10, 11, 12, 13
#: The window's largest useful size, rows and columns (:func:`new_store`).
MOST_ROWS, MOST_COLS = 14, 15
N_META = 16
#: Cells a grid is made larger than needed by, on each side, when it grows.
MARGIN = 16
#: Cells around the robot that a step may write (4), and one more for its move.
REACH = 5
_FIRST_SIZE = 2 * (MARGIN + REACH) + 1
_FIRST_CAPACITY = 16
_HASH = -7046029254386353131  # 0x9E3779B97F4A7C15 as int64: Fibonacci hashing


class Memory(NamedTuple):
    """One robot's memory: views into its team's store (module docstring)."""

    grid: np.ndarray  # (2, h, w) int64
    cells: np.ndarray  # (4, capacity, 2) int64
    meta: np.ndarray  # (N_META,) int64
    visits: np.ndarray  # (3, S) int64


def new_store(n: int, window: int, arena: tuple[int, int] | None = None) -> tuple:
    """The memories of ``n`` robots that know nothing yet, whose watchdogs forget after
    ``window`` steps: ``(grids, cells, meta, visits)``, one row per robot. The first two
    grow (:func:`ensure_room` returns the store with them replaced); ``arena``, its
    ``(rows, cols)`` if known, bounds the window's growth at the cells a robot can reach
    in it (and write around)."""
    rows, cols = arena if arena is not None else (1 << 40, 1 << 40)
    most_rows, most_cols = rows + 2 * REACH, cols + 2 * REACH
    height, width = min(_FIRST_SIZE, most_rows), min(_FIRST_SIZE, most_cols)
    grids = np.zeros((n, 2, height, width), dtype=np.int64)
    grids[:, 1] = -1
    cells = np.zeros((n, 4, _FIRST_CAPACITY, 2), dtype=np.int64)
    meta = np.zeros((n, N_META), dtype=np.int64)
    # the robot's first cell, (0, 0), in the middle
    meta[:, ORIGIN_ROW], meta[:, ORIGIN_COL] = -(height // 2), -(width // 2)
    meta[:, MOST_ROWS], meta[:, MOST_COLS] = most_rows, most_cols
    bits = int(2 * window + 2).bit_length()
    meta[:, WD_SHIFT] = 64 - bits
    visits = np.zeros((n, 3, 1 << bits), dtype=np.int64)
    visits[:, 0] = -1
    return grids, cells, meta, visits


@rule(inline=True)
def memory_of(store, i: int) -> Memory:
    """Robot ``i``'s :class:`Memory`: views into the team's store (inline: views that the
    caller counts, if it counts references)."""
    grids, cells, meta, visits = store
    return Memory(grids[i], cells[i], meta[i], visits[i])


# -- room for a step ---------------------------------------------------------------------


@njit(nogil=True)
def ensure_room(store, robot, i: int) -> tuple:
    """The store with room in robot ``i``'s memory for its next step (:func:`has_room`):
    the same arrays, or grown ones."""
    grids, cells, meta, visits = store
    if has_room(grids, cells, meta, i, robot.row, robot.col):
        return store
    grids, cells = make_room(grids, cells, meta, i, robot.box_row_min, robot.box_row_max,
                             robot.box_col_min, robot.box_col_max)  # fmt: skip
    return grids, cells, meta, visits


@njit(nogil=True, _nrt=False)
def has_room(grids, cells, meta, i: int, row: int, col: int) -> bool:
    """Whether robot ``i``, at ``(row, col)``, can take a step: its grid holds every cell
    within :data:`REACH` of it, and each of its lists has room for one more cell (a step
    adds at most one)."""
    r, c = row - meta[i, ORIGIN_ROW], col - meta[i, ORIGIN_COL]
    if r < REACH or c < REACH or r + REACH >= grids.shape[2] or c + REACH >= grids.shape[3]:
        return False
    capacity = cells.shape[2]
    return max(meta[i, COUNT], meta[i, COUNT + 1], meta[i, COUNT + 2]) < capacity


@njit(nogil=True)
def make_room(grids, cells, meta, i, row_min, row_max, col_min, col_max) -> tuple:
    """``(grids, cells)`` in which :func:`has_room` holds for robot ``i``, whose writes all
    lie within :data:`REACH` of its bounding box ``row_min … col_max`` (its position in
    it) or in its pinned box: its window moved over its frame, after every robot's was
    widened if that was too small; every list's capacity doubled if one was full.

    Written with plain loops: numpy's slicing would compile its broadcasting and error
    formatting, seconds of compilation for a few calls an episode."""
    if meta[i, PINNED]:
        row_min, row_max = min(row_min, meta[i, PIN_ROW_MIN]), max(row_max, meta[i, PIN_ROW_MAX])
        col_min, col_max = min(col_min, meta[i, PIN_COL_MIN]), max(col_max, meta[i, PIN_COL_MAX])
    low_row, high_row = row_min - REACH, row_max + REACH
    low_col, high_col = col_min - REACH, col_max + REACH
    height, width = grids.shape[2], grids.shape[3]
    span_rows, span_cols = high_row - low_row + 1, high_col - low_col + 1
    # the window is widened once the box leaves less than MARGIN on a side, by half again
    # at least (a robot crossing a large arena widens it a few times, not every few
    # cells), but not beyond the ground the robot can cover, unless the box needs it
    most_rows, most_cols = max(meta[i, MOST_ROWS], span_rows), max(meta[i, MOST_COLS], span_cols)
    rows, cols = height, width
    if span_rows + 2 * MARGIN > height and height < most_rows:
        rows = min(max(span_rows + 2 * MARGIN, height + height // 2), most_rows)
    if span_cols + 2 * MARGIN > width and width < most_cols:
        cols = min(max(span_cols + 2 * MARGIN, width + width // 2), most_cols)
    if rows != height or cols != width:
        # for every robot, each keeping its origin
        grids = _widened(grids, rows, cols)
        height, width = rows, cols
    new_row = low_row - (height - span_rows) // 2
    new_col = low_col - (width - span_cols) // 2
    shift_row, shift_col = new_row - meta[i, ORIGIN_ROW], new_col - meta[i, ORIGIN_COL]
    if shift_row != 0 or shift_col != 0:
        _shift(grids[i], meta[i, ORIGIN_ROW], meta[i, ORIGIN_COL], new_row, new_col,
               low_row, high_row, low_col, high_col)  # fmt: skip
        meta[i, ORIGIN_ROW], meta[i, ORIGIN_COL] = new_row, new_col
    capacity = cells.shape[2]
    if max(meta[i, COUNT], meta[i, COUNT + 1], meta[i, COUNT + 2]) >= capacity:
        bigger = np.zeros((cells.shape[0], 4, 2 * capacity, 2), dtype=np.int64)
        for k in range(cells.shape[0]):
            for kind in range(4):
                for j in range(capacity):
                    bigger[k, kind, j, 0] = cells[k, kind, j, 0]
                    bigger[k, kind, j, 1] = cells[k, kind, j, 1]
        cells = bigger
    return grids, cells


@njit(nogil=True)
def _widened(grids, height: int, width: int):
    """``grids`` in windows of ``height × width``, each with its origin: one pass over the
    new cells, each the old one or as never written."""
    n, old_height, old_width = grids.shape[0], grids.shape[2], grids.shape[3]
    wider = np.empty((n, 2, height, width), dtype=np.int64)
    for k in range(n):
        for layer in range(2):
            default = 0 if layer == 0 else -1
            for r in range(height):
                for c in range(width):
                    inside = r < old_height and c < old_width
                    wider[k, layer, r, c] = grids[k, layer, r, c] if inside else default
    return wider


@njit(nogil=True, _nrt=False)
def _shift(grid, old_row, old_col, new_row, new_col, low_row, high_row, low_col, high_col):
    """Move the window's origin from ``(old_row, old_col)`` to ``(new_row, new_col)`` in
    place, keeping the cells of the frame's box ``low_row … high_col``, outside which
    none was written: each copied to its new place (rows and columns walked in the
    direction that reads a cell before overwriting it), then the places they left that
    no copy filled cleared. The cost is that of the box, not of the window."""
    height, width = grid.shape[1], grid.shape[2]
    # the box's cells in the old window and the new one: frame rows top … bottom - 1
    top = max(low_row, old_row, new_row)
    bottom = min(high_row + 1, old_row + height, new_row + height)
    left = max(low_col, old_col, new_col)
    right = min(high_col + 1, old_col + width, new_col + width)
    down, across = new_row - old_row, new_col - old_col
    for layer in range(2):
        for step_r in range(bottom - top):
            row = top + step_r if down > 0 else bottom - 1 - step_r
            for step_c in range(right - left):
                col = left + step_c if across > 0 else right - 1 - step_c
                value = grid[layer, row - old_row, col - old_col]
                grid[layer, row - new_row, col - new_col] = value
    # the box's places in the old window not filled by the copy
    for row in range(max(low_row, old_row), min(high_row + 1, old_row + height)):
        for col in range(max(low_col, old_col), min(high_col + 1, old_col + width)):
            r, c = row - old_row, col - old_col
            filled_row = top - new_row <= r < bottom - new_row
            if not (filled_row and left - new_col <= c < right - new_col):
                grid[0, r, c] = 0
                grid[1, r, c] = -1


# -- cells -----------------------------------------------------------------------------


@rule
def read(m: Memory, layer: int, row: int, col: int, default: int) -> int:
    """Layer ``layer`` of cell ``(row, col)``; ``default`` outside the window."""
    r, c = row - m.meta[ORIGIN_ROW], col - m.meta[ORIGIN_COL]
    grid = m.grid
    if r < 0 or c < 0 or r >= grid.shape[1] or c >= grid.shape[2]:
        return default
    return grid[layer, r, c]


@rule
def write(m: Memory, layer: int, row: int, col: int, value: int) -> None:
    """Set layer ``layer`` of cell ``(row, col)``, which :func:`make_room` brought in."""
    r, c = row - m.meta[ORIGIN_ROW], col - m.meta[ORIGIN_COL]
    grid = m.grid
    if r < 0 or c < 0 or r >= grid.shape[1] or c >= grid.shape[2]:
        raise IndexError("a cell outside the robot's memory grid was written")
    grid[layer, r, c] = value


@rule
def has_flag(m: Memory, row: int, col: int, flag: int) -> bool:
    return (read(m, 0, row, col, 0) & flag) != 0


@rule
def set_flag(m: Memory, row: int, col: int, flag: int) -> None:
    write(m, 0, row, col, read(m, 0, row, col, 0) | flag)


@rule
def set_ignored(m: Memory, row: int, col: int, until: int) -> None:
    """Ignore the cell until step ``until``."""
    write(m, 1, row, col, until)


@rule
def is_ignored(m: Memory, row: int, col: int, now: int) -> bool:
    """Whether the cell is ignored at step ``now``."""
    return read(m, 1, row, col, -1) > now


@rule
def add_cell(m: Memory, kind: int, row: int, col: int) -> None:
    """Add ``(row, col)`` to the cells of ``kind`` (a set: once only)."""
    flag = LISTED_FLAG[kind]
    if has_flag(m, row, col, flag):
        return
    set_flag(m, row, col, flag)
    count = m.meta[COUNT + kind]
    listed = m.cells[kind]
    if count == listed.shape[0]:
        raise IndexError("a cell list of the robot is full")
    listed[count, 0], listed[count, 1] = row, col
    m.meta[COUNT + kind] = count + 1


@rule
def discard_cell(m: Memory, kind: int, row: int, col: int) -> None:
    """Remove ``(row, col)`` from the cells of ``kind``, if there."""
    flag = LISTED_FLAG[kind]
    if not has_flag(m, row, col, flag):
        return
    write(m, 0, row, col, read(m, 0, row, col, 0) & ~flag)
    listed = m.cells[kind]
    last = m.meta[COUNT + kind] - 1
    for k in range(last + 1):
        if listed[k, 0] == row and listed[k, 1] == col:
            listed[k, 0], listed[k, 1] = listed[last, 0], listed[last, 1]
            break
    m.meta[COUNT + kind] = last


@rule
def nearest(m: Memory, kind: int, row: int, col: int, now: int):
    """The nearest listed cell of ``kind`` not ignored at ``now`` (Manhattan; among
    equals the least ``(row, col)``): ``(found, row, col)``."""
    listed = m.cells[kind]
    found, best_row, best_col, best_distance = False, 0, 0, 1 << 30
    for k in range(m.meta[COUNT + kind]):
        cell_row, cell_col = listed[k, 0], listed[k, 1]
        if is_ignored(m, cell_row, cell_col, now):
            continue
        distance = abs(cell_row - row) + abs(cell_col - col)
        if distance < best_distance or (
            distance == best_distance
            and (cell_row < best_row or (cell_row == best_row and cell_col < best_col))
        ):
            found, best_row, best_col, best_distance = True, cell_row, cell_col, distance
    return found, best_row, best_col


# -- the loop watchdog -------------------------------------------------------------------


@rule
def listed(m: Memory, kind: int) -> int:
    """How many cells of ``kind`` the robot lists."""
    return m.meta[COUNT + kind]


@rule
def watchdog_progress(m: Memory) -> None:
    """Something useful happened (a grab, a drop): forget the visits."""
    meta, visits = m.meta, m.visits
    for k in range(meta[WD_IN_USE]):
        slot = visits[2, k]
        visits[0, slot] = -1
        visits[1, slot] = 0
    meta[WD_IN_USE] = 0
    meta[WD_AGE] = 0


@rule(inline=True)
def watchdog_visit(m: Memory, row: int, col: int, heading: int, repeats: int, window: int) -> bool:
    """Record one moving step; True when it closes a loop: a state ``(row, col,
    heading)`` visited ``repeats`` times since the last progress, within ``window``
    steps (the counts then restart)."""
    meta, visits = m.meta, m.visits
    meta[WD_AGE] += 1
    if meta[WD_AGE] > window:
        watchdog_progress(m)
        meta[WD_AGE] = 1
    key = (((row + (1 << 28)) << 32) | ((col + (1 << 28)) << 3)) | heading
    mask = visits.shape[1] - 1
    # the top bits of the product: every bit of the key reaches them
    slot = ((key * _HASH) >> meta[WD_SHIFT]) & mask
    while visits[0, slot] != -1 and visits[0, slot] != key:
        slot = (slot + 1) & mask
    count = visits[1, slot] + 1
    if count >= repeats:
        meta[WD_DETECTIONS] += 1
        watchdog_progress(m)
        return True
    if visits[0, slot] == -1:
        visits[0, slot] = key
        visits[2, meta[WD_IN_USE]] = slot
        meta[WD_IN_USE] += 1
    visits[1, slot] = count
    return False


class MemoryView:
    """One robot's memory read and written from Python (tests, the play window's panel).

    Args:
        store: The team's store (:func:`new_store`).
        i: The robot.
        box: ``(row_min, row_max, col_min, col_max)``, the robot's bounding box now.
        replace: Called with the new store when a write makes it grow.
    """

    def __init__(self, store: tuple, i: int, box: tuple[int, int, int, int], replace) -> None:
        self.store, self.i, self.box, self._replace = store, i, box, replace

    def _at(self, row: int, col: int) -> tuple[int, int]:
        meta = self.store[2][self.i]
        return row - int(meta[ORIGIN_ROW]), col - int(meta[ORIGIN_COL])

    def flags(self, row: int, col: int) -> int:
        """Layer 0 of the cell: its :data:`SOLID`, :data:`GOAL_A` … flags."""
        grid = self.store[0][self.i]
        r, c = self._at(row, col)
        inside = 0 <= r < grid.shape[1] and 0 <= c < grid.shape[2]
        return int(grid[0, r, c]) if inside else 0

    def ignored_until(self, row: int, col: int) -> int:
        """The step until which the cell is ignored (-1: never)."""
        grid = self.store[0][self.i]
        r, c = self._at(row, col)
        inside = 0 <= r < grid.shape[1] and 0 <= c < grid.shape[2]
        return int(grid[1, r, c]) if inside else -1

    def cells(self, kind: int) -> set[tuple[int, int]]:
        """The cells listed under ``kind`` (``GOAL_A_CELLS`` …)."""
        count = int(self.store[2][self.i, COUNT + kind])
        rows = self.store[1][self.i, kind, :count]
        return {(int(r), int(c)) for r, c in rows}

    def _bring_in(self, row: int, col: int) -> None:
        grids, cells, meta, visits = self.store
        i = self.i
        if meta[i, PINNED]:
            row_min, row_max = min(row, meta[i, PIN_ROW_MIN]), max(row, meta[i, PIN_ROW_MAX])
            col_min, col_max = min(col, meta[i, PIN_COL_MIN]), max(col, meta[i, PIN_COL_MAX])
        else:
            row_min = row_max = row
            col_min = col_max = col
        meta[i, PINNED] = 1
        meta[i, PIN_ROW_MIN], meta[i, PIN_ROW_MAX] = row_min, row_max
        meta[i, PIN_COL_MIN], meta[i, PIN_COL_MAX] = col_min, col_max
        grids, cells = make_room(grids, cells, meta, i, *self.box)
        if grids is not self.store[0] or cells is not self.store[1]:
            self.store = (grids, cells, meta, visits)
            self._replace(self.store)

    def set_flag(self, row: int, col: int, flag: int) -> None:
        """Add ``flag`` to the cell (a cell the robot has found solid: :data:`SOLID`)."""
        self._bring_in(row, col)
        r, c = self._at(row, col)
        self.store[0][self.i, 0, r, c] |= flag

    def add(self, kind: int, row: int, col: int) -> None:
        """List the cell under ``kind``, as the rules do when the robot sees it."""
        flag = LISTED_FLAG[kind]
        if self.flags(row, col) & flag:
            return
        self.set_flag(row, col, flag)
        meta = self.store[2]
        count = int(meta[self.i, COUNT + kind])
        self.store[1][self.i, kind, count] = (row, col)
        meta[self.i, COUNT + kind] = count + 1

    def ignore(self, row: int, col: int, until: int) -> None:
        """Ignore the cell until step ``until``."""
        self._bring_in(row, col)
        r, c = self._at(row, col)
        self.store[0][self.i, 1, r, c] = until
