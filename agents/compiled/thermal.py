"""The compiled thermal rule, ``detect_object`` (twin of ``ReactivePolicy._detect_object``
and the methods it calls).

The reading is taken flat, ``heat[k]`` for window cell ``k`` in row-major order (row 0
three cells ahead), as float64 like the Python lists, and summed exactly as Python's
``sum`` sums a list of floats (compensated from Python 3.12 on).
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from agents.compiled import memory as mem
from agents.compiled.layout import (
    COL,
    FOLLOWING,
    H_HEAT_TARGET,
    HEADING,
    HEAT_DEADLINE,
    HEAT_IGNORE_UNTIL,
    HEAT_STEPS,
    HEAT_TARGET_C,
    HEAT_TARGET_R,
    L_APPROACH,
    L_COLLECT_B,
    L_FORWARD_TURN,
    L_SHARP,
    L_TURN,
    LASER,
    NONE,
    P_HEAT_PATIENCE,
    P_HEAT_RADIUS,
    QUEUE_LABEL,
    ROW,
    S_B_HEAT,
    S_COUNTS,
    S_GRID,
    S_INTS,
    S_KNOWN_B_CELLS,
    S_NEAR,
    S_ORIGIN,
    S_PARAMS,
    S_THRESHOLDS,
    S_WORK,
    STEP,
    STEPS,
    T_MIN_HEAT,
    T_RESOURCE_HEAT,
)
from agents.compiled.movement import (
    avoid,
    go_to,
    is_ignored,
    nearest,
    set_ignored,
    set_queue,
)
from agents.odometry import (
    FORWARD,
    TURN_LEFT,
    TURN_RIGHT,
)

#: Python's ``sum`` of floats is compensated (Neumaier) from 3.12 on.
_COMPENSATED_SUM = sys.version_info >= (3, 12)


@njit(nogil=True, _nrt=False)
def python_sum(values: np.ndarray) -> float:
    """``sum(values)`` as the running Python computes it for a list of floats."""
    total = values[S_PARAMS]
    compensation = 0.0
    for k in range(1, values.size):
        x = values[k]
        if _COMPENSATED_SUM:
            t = total + x
            if abs(total) >= abs(x):
                compensation += (total - t) + x
            else:
                compensation += (x - t) + total
            total = t
        else:
            total += x
    if _COMPENSATED_SUM and compensation != 0.0 and np.isfinite(compensation):
        total += compensation
    return total


@njit(nogil=True, inline="always", _nrt=False)
def window_cell(ints, i: int, k: int):
    """World cell of thermal window cell ``k`` (row-major; row 0 three cells ahead)."""
    facing = ints[i, HEADING]
    right = (facing + 2) % 8
    ahead, across = 3 - k // 3, k % 3 - 1
    return (
        ints[i, ROW] + ahead * STEP[facing, 0] + across * STEP[right, 0],
        ints[i, COL] + ahead * STEP[facing, 1] + across * STEP[right, 1],
    )


@njit(nogil=True, _nrt=False)
def discount_known_b(s, i: int, heat) -> None:
    """``_discount_known_b`` on the flat (9,) reading ``heat``, in place."""
    params, b_heat, ints, counts = s[S_PARAMS], s[S_B_HEAT], s[S_INTS], s[S_COUNTS]
    listed, near = s[S_KNOWN_B_CELLS], s[S_NEAR]  # near: room for every cell within reach
    radius = params[P_HEAT_RADIUS]
    reach = radius + 4
    row, col = ints[i, ROW], ints[i, COL]
    n_known = counts[i, mem.KNOWN_B_CELLS]
    n_near = 0
    for k in range(n_known):
        b_row, b_col = listed[k, 0], listed[k, 1]
        if abs(b_row - row) <= reach and abs(b_col - col) <= reach:
            # insertion into (row, col) order: the reference subtracts in sorted order
            j = n_near
            while j > 0 and (
                near[j - 1, 0] > b_row or (near[j - 1, 0] == b_row and near[j - 1, 1] > b_col)
            ):
                near[j, 0], near[j, 1] = near[j - 1, 0], near[j - 1, 1]
                j -= 1
            near[j, 0], near[j, 1] = b_row, b_col
            n_near += 1
    if n_near == 0:
        return
    for k in range(9):
        cell_row, cell_col = window_cell(ints, i, k)
        value = heat[k]
        for j in range(n_near):
            d_row, d_col = cell_row - near[j, 0], cell_col - near[j, 1]
            if -radius <= d_row <= radius and -radius <= d_col <= radius:
                value -= b_heat[d_row + radius, d_col + radius]
        heat[k] = value if value > 0.0 else 0.0


@njit(nogil=True, _nrt=False)
def sensed_heat(s, i: int, b_target: bool, thermal, heat) -> bool:
    """``_sensed_heat`` into the flat (9,) ``heat``; False for the Python None."""
    thresholds, counts = s[S_THRESHOLDS], s[S_COUNTS]
    for k in range(9):
        heat[k] = float(thermal[i, k // 3, k % 3])
    if python_sum(heat) < thresholds[T_MIN_HEAT]:
        return False
    if counts[i, mem.KNOWN_B_CELLS] and not b_target:
        discount_known_b(s, i, heat)
        if python_sum(heat) < thresholds[T_MIN_HEAT]:
            return False
    return True


@njit(nogil=True, _nrt=False)
def hottest_new_cell(s, i: int, heat):
    """``_hottest_new_cell``: ``(found, row, col)``."""
    thresholds, ints = s[S_THRESHOLDS], s[S_INTS]
    found, best_row, best_col, best_heat = False, 0, 0, thresholds[T_RESOURCE_HEAT]
    steps = ints[i, STEPS]
    for k in range(9):
        if heat[k] >= best_heat:
            cell_row, cell_col = window_cell(ints, i, k)
            if not is_ignored(s, i, cell_row, cell_col, steps) and not mem.has_flag(
                s[S_GRID], s[S_ORIGIN], i, cell_row, cell_col, mem.KNOWN_B
            ):
                found, best_row, best_col, best_heat = True, cell_row, cell_col, heat[k]
    return found, best_row, best_col


@njit(nogil=True, _nrt=False)
def set_heat_target(s, i: int, row: int, col: int, label: int):
    ints = s[S_INTS]
    ints[i, H_HEAT_TARGET], ints[i, HEAT_TARGET_R], ints[i, HEAT_TARGET_C] = 1, row, col
    ints[i, HEAT_STEPS] = 0
    distance = abs(row - ints[i, ROW]) + abs(col - ints[i, COL])
    ints[i, HEAT_DEADLINE] = ints[i, STEPS] + 4 * distance + 16
    motion, label = go_to(s, i, row, col, label)
    if motion == NONE:
        ints[i, H_HEAT_TARGET] = 0
    return motion, label


@njit(nogil=True, _nrt=False)
def approach_heat_target(s, i: int, label: int):
    ints = s[S_INTS]
    row, col = ints[i, HEAT_TARGET_R], ints[i, HEAT_TARGET_C]
    here = ints[i, ROW] == row and ints[i, COL] == col
    if here or ints[i, STEPS] > ints[i, HEAT_DEADLINE]:
        set_ignored(s, i, row, col, ints[i, STEPS] + 2000)
        ints[i, H_HEAT_TARGET] = 0
        return NONE, 0
    motion, label = go_to(s, i, row, col, label)
    if motion == NONE:
        ints[i, H_HEAT_TARGET] = 0
    return motion, label


@njit(nogil=True, _nrt=False)
def column_rule(s, i: int, heat, label: int):
    """The paper's column rule on the flat (9,) reading."""
    ints = s[S_INTS]
    left = heat[0] + heat[3] + heat[6]
    middle = heat[1] + heat[4] + heat[7]
    right = heat[2] + heat[5] + heat[8]
    laser = ints[i, LASER]
    if middle >= left and middle >= right:
        if laser == 0:
            return avoid(s, i, ints[i, ROW], ints[i, COL])
        return FORWARD, label
    column, side = (0, TURN_LEFT) if left > right else (2, TURN_RIGHT)
    if heat[6 + column] > heat[column]:
        set_queue(s, i, 0, side, 1)
        ints[i, QUEUE_LABEL] = L_SHARP
        return side, L_SHARP
    if laser == 0:
        set_queue(s, i, 0, side, 1)
        ints[i, QUEUE_LABEL] = L_TURN
        return side, L_TURN
    set_queue(s, i, 0, side, 2)
    ints[i, QUEUE_LABEL] = L_FORWARD_TURN
    return FORWARD, L_FORWARD_TURN


@njit(nogil=True, _nrt=False)
def detect_object(s, i: int, b_target: bool, thermal):
    """``_detect_object``: a step toward heat, or NONE when there is none to follow."""
    params, thresholds, ints, counts, heat = (
        s[S_PARAMS],
        s[S_THRESHOLDS],
        s[S_INTS],
        s[S_COUNTS],
        s[S_WORK],
    )
    label = L_APPROACH
    if ints[i, H_HEAT_TARGET]:
        motion, got = approach_heat_target(s, i, label)
        if motion != NONE:
            return motion, got
    if b_target and counts[i, mem.KNOWN_B_CELLS]:
        found, row, col = nearest(s, i, mem.KNOWN_B_CELLS)
        if found:
            return set_heat_target(s, i, row, col, L_COLLECT_B)
    if ints[i, STEPS] < ints[i, HEAT_IGNORE_UNTIL] or ints[i, HEADING] & 1:
        return NONE, 0
    if not sensed_heat(s, i, b_target, thermal, heat):
        ints[i, HEAT_STEPS] = 0
        return NONE, 0
    hottest = heat[0]
    for k in range(1, 9):
        hottest = max(hottest, heat[k])
    if hottest >= thresholds[T_RESOURCE_HEAT]:
        found, row, col = hottest_new_cell(s, i, heat)
        if found:
            return set_heat_target(s, i, row, col, label)
    if ints[i, FOLLOWING]:  # column_rule_allowed(): faint heat would pull it off its trail
        return NONE, 0
    ints[i, HEAT_STEPS] += 1
    if ints[i, HEAT_STEPS] > params[P_HEAT_PATIENCE]:
        ints[i, HEAT_STEPS] = 0
        ints[i, HEAT_IGNORE_UNTIL] = ints[i, STEPS] + 2 * params[P_HEAT_PATIENCE]
        return NONE, 0
    return column_rule(s, i, heat, label)
