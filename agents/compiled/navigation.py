"""Compiled dead-reckoning helpers and the sweep's plan (twins of :mod:`agents.odometry`
and :class:`agents.sweep.Sweep`).

A robot's sweep lives in its row of ``ints`` (the ``SW_`` columns): its lanes and each
lane's waypoints are arithmetic progressions, so they are computed where needed
instead of stored — lane ``k`` lies ``min(first + k · spacing, extent − half_width)``
cells from the starting wall (``first`` for lane 0), waypoint ``j`` of a lane is
``start ± j · step`` and the last is the lane's end, as ``lane_offsets`` and
``list(range(start, end, ±step)) + [end]`` give them. Shared lanes started from the
high wall (``SW_REVERSED``) are those of a sweep from the low wall in reverse order.
"""

from __future__ import annotations

from numba import njit

from agents.compiled.layout import (
    BOX_COL_MAX,
    BOX_COL_MIN,
    BOX_ROW_MAX,
    BOX_ROW_MIN,
    H_SWEEP,
    P_HALF_WIDTH,
    P_SPACING,
    P_WAYPOINT_STEP,
    SW_ALONG_HIGH,
    SW_ALONG_LOW,
    SW_CURRENT_C,
    SW_CURRENT_R,
    SW_DONE,
    SW_INDEX,
    SW_LANE,
    SW_LANE_FIRST,
    SW_LANE_LAST,
    SW_LANE_SIGN,
    SW_LANE_START,
    SW_N_LANES,
    SW_N_WAYPOINTS,
    SW_NEXT_START,
    SW_REVERSED,
    SW_ROWS,
    SW_WP_END,
    SW_WP_SIGN,
    SW_WP_START,
)
from agents.odometry import (
    FLOOR,
    GOAL_A,
    GOAL_B,
    TURN_LEFT,
    TURN_RIGHT,
    TYPE_A,
    TYPE_B,
)
from stigmergy.constants import COLOUR_FULL_SCALE

_HALF, _THIRD = COLOUR_FULL_SCALE / 2, COLOUR_FULL_SCALE / 3


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def surface(green: float, blue: float) -> int:
    if green > _THIRD and blue > _THIRD:
        return GOAL_A if green >= blue else GOAL_B
    if green > _HALF:
        return TYPE_A
    if blue > _HALF:
        return TYPE_B
    return FLOOR


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def heading_of(d_row: int, d_col: int) -> int:
    if d_row < 0:
        return 0
    if d_col > 0:
        return 2
    if d_row > 0:
        return 4
    return 6


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def turn_towards(heading: int, wanted: int) -> int:
    delta = (wanted - heading) % 8
    return TURN_RIGHT if 0 < delta <= 4 else TURN_LEFT


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def turns_needed(heading: int, wanted: int) -> int:
    delta = (wanted - heading) % 8
    return min(delta, 8 - delta)


@njit(cache=True, nogil=True, _nrt=False)
def direction(row: int, col: int, heading: int, target_row: int, target_col: int):
    """``Navigator.direction``: ``(wanted_heading, distance)``."""
    d_row, d_col = target_row - row, target_col - col
    if d_row == 0 and d_col == 0:
        return heading, 0
    if d_row == 0:
        return heading_of(0, d_col), abs(d_col)
    by_row = heading_of(d_row, 0)
    if d_col == 0 or by_row == heading:
        return by_row, abs(d_row)
    by_col = heading_of(0, d_col)
    if by_col == heading:
        return by_col, abs(d_col)
    # min over (turns, -distance), the row option first among equals
    row_key, col_key = turns_needed(heading, by_row), turns_needed(heading, by_col)
    if col_key < row_key or (col_key == row_key and abs(d_col) > abs(d_row)):
        return by_col, abs(d_col)
    return by_row, abs(d_row)


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def ahead_distance(heading: int, d_row: int, d_col: int) -> int:
    if heading == 0:
        return -d_row if d_row < 0 else 0
    if heading == 2:
        return d_col if d_col > 0 else 0
    if heading == 4:
        return d_row if d_row > 0 else 0
    if heading == 6:
        return -d_col if d_col < 0 else 0
    return 0


@njit(cache=True, nogil=True, _nrt=False)
def sweep_locate(params, ints, i: int) -> None:
    index, lane = ints[i, SW_INDEX], ints[i, SW_LANE]
    if index == ints[i, SW_N_WAYPOINTS] - 1:
        along = ints[i, SW_WP_END]
    else:
        along = ints[i, SW_WP_START] + ints[i, SW_WP_SIGN] * params[P_WAYPOINT_STEP] * index
    if ints[i, SW_REVERSED]:
        lane = ints[i, SW_N_LANES] - 1 - lane
    offset = ints[i, SW_LANE_FIRST]
    if lane > 0:  # lane_offsets: each lane ``spacing`` past the last, the last one short
        offset = min(offset + lane * params[P_SPACING], ints[i, SW_LANE_LAST])
    lateral = ints[i, SW_LANE_START] + ints[i, SW_LANE_SIGN] * offset
    if ints[i, SW_ROWS]:
        ints[i, SW_CURRENT_R], ints[i, SW_CURRENT_C] = lateral, along
    else:
        ints[i, SW_CURRENT_R], ints[i, SW_CURRENT_C] = along, lateral


@njit(cache=True, nogil=True, _nrt=False)
def sweep_next_lane(params, ints, i: int) -> None:
    ints[i, SW_LANE] += 1
    if ints[i, SW_LANE] >= ints[i, SW_N_LANES]:
        ints[i, SW_DONE] = 1
        ints[i, SW_LANE] = ints[i, SW_N_LANES] - 1
        ints[i, SW_INDEX] = ints[i, SW_N_WAYPOINTS] - 1
        sweep_locate(params, ints, i)
        return
    low, high = ints[i, SW_ALONG_LOW], ints[i, SW_ALONG_HIGH]
    start = ints[i, SW_NEXT_START]
    end = high if high - start >= start - low else low
    step = params[P_WAYPOINT_STEP]
    # list(range(start, end, ±step)) + [end]
    ints[i, SW_WP_START], ints[i, SW_WP_END] = start, end
    ints[i, SW_WP_SIGN] = 1 if end >= start else -1
    ints[i, SW_N_WAYPOINTS] = (abs(end - start) + step - 1) // step + 1
    ints[i, SW_INDEX] = 0
    sweep_locate(params, ints, i)


@njit(cache=True, nogil=True, _nrt=False)
def sweep_start(
    params, ints, i: int, corner_row: int, corner_col: int, rows: int, shared: int
) -> None:
    """``Sweep(bounds, corner, rows=rows, shared=shared, ...)`` over the robot's bounding
    box."""
    ints[i, H_SWEEP], ints[i, SW_ROWS], ints[i, SW_DONE] = 1, rows, 0
    if rows:
        low, high, start = ints[i, BOX_ROW_MIN], ints[i, BOX_ROW_MAX], corner_row
        ints[i, SW_ALONG_LOW], ints[i, SW_ALONG_HIGH] = ints[i, BOX_COL_MIN], ints[i, BOX_COL_MAX]
        along_start = corner_col
    else:
        low, high, start = ints[i, BOX_COL_MIN], ints[i, BOX_COL_MAX], corner_col
        ints[i, SW_ALONG_LOW], ints[i, SW_ALONG_HIGH] = ints[i, BOX_ROW_MIN], ints[i, BOX_ROW_MAX]
        along_start = corner_row
    extent, half_width, spacing = high - low, params[P_HALF_WIDTH], params[P_SPACING]
    first = min(half_width, extent)
    n_lanes, offset = 1, first
    while offset + half_width < extent:
        offset = min(offset + spacing, extent - half_width)
        n_lanes += 1
    sign = 1 if start == low else -1
    reversed_lanes = shared and sign < 0  # ``[low + o for o in reversed(offsets)]``
    ints[i, SW_REVERSED] = 1 if reversed_lanes else 0
    if reversed_lanes:
        start, sign = low, 1
    ints[i, SW_LANE_START], ints[i, SW_LANE_SIGN] = start, sign
    ints[i, SW_LANE_FIRST], ints[i, SW_LANE_LAST] = first, extent - half_width
    ints[i, SW_N_LANES], ints[i, SW_LANE] = n_lanes, -1
    ints[i, SW_N_WAYPOINTS], ints[i, SW_NEXT_START] = 0, along_start
    sweep_next_lane(params, ints, i)


@njit(cache=True, nogil=True, _nrt=False)
def sweep_advance(params, ints, i: int) -> None:
    ints[i, SW_INDEX] += 1
    if ints[i, SW_INDEX] >= ints[i, SW_N_WAYPOINTS]:
        ints[i, SW_NEXT_START] = ints[i, SW_WP_END]
        sweep_next_lane(params, ints, i)
    else:
        sweep_locate(params, ints, i)
