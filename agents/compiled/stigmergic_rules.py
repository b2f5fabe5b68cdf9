"""The rules :class:`agents.stigmergic.StigmergicPolicy` adds to the reactive robot, compiled.

Twins of the policy's methods of the same name less the underscore (``_follow`` is
:func:`follow`, its ``deposit_level`` is :func:`deposit_level` …), for robot ``i`` of the
state tuple ``s`` (:mod:`agents.compiled.layout`); the reactive rules call them where
``ReactivePolicy`` calls the hooks the stigmergic policy overrides. With the reactive
robot's parameters (every switch off, deposit levels 0) each is a no-op or returns what
the reactive hook returns, so one compiled step serves both robots.

The pheromone windows ``own`` and ``others`` are robot ``i``'s (k, k) float32 rows of the
observation, read as float64 like the Python lists (``window.tolist()``); a robot that
does not sense pheromone reads zeros.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from agents.compiled import memory as mem
from agents.compiled.layout import (
    BOX_ROW_MAX,
    BOX_ROW_MIN,
    CARRYING,
    COL,
    COVERED_AT_C,
    COVERED_AT_R,
    COVERED_CELLS,
    FOLLOWING,
    FORAGE,
    H_COVERED_AT,
    H_SWEEP,
    HEADING,
    L_FOLLOW_TRAIL,
    L_RECRUITED,
    LASER,
    LOOK_TURNS,
    NO_TRAIL,
    NONE,
    ORIGIN_C,
    ORIGIN_R,
    OWN_TRAIL,
    P_AVOID_OTHERS,
    P_AVOID_OWN,
    P_COVERED_RUN,
    P_FOLLOW_TRAIL,
    P_RECRUIT_DISTANCE,
    P_SENSE,
    P_TRAIL_LEVEL,
    P_TRAVEL_LEVEL,
    PHASE,
    QUEUE_LABEL,
    ROW,
    S_GRID,
    S_INTS,
    S_ORIGIN,
    S_PARAMS,
    S_THRESHOLDS,
    STEP,
    SW_INDEX,
    SW_ROWS,
    T_AVOID,
    T_FOLLOW,
    T_FOLLOW_RATIO,
    T_RECRUIT,
    TRAIL_HOME_C,
    TRAIL_HOME_R,
    TRAIL_RUN,
    TRAIL_SHIFT,
    TRAIL_VISITED,
    TRAIL_WAITED,
)
from agents.compiled.movement import nearest, set_queue
from agents.odometry import FORWARD, GRAB, STAY, TURN_LEFT, TURN_RIGHT
from agents.stigmergic import CANDIDATES, LOOK_ROUND, RECRUIT_LOOK_AFTER, TRAIL_WAIT

#: (4, 3) int64 — ``StigmergicPolicy``'s trail candidates, in its order: window offset
#: (row, col) from the centre and the 45° turns that face it.
_CANDIDATES = np.array([(d_i, d_j, turn) for (d_i, d_j), turn in CANDIDATES], dtype=np.int64)


@njit(nogil=True, inline="always", _nrt=False)
def window(key: int, own, others):
    """The (k, k) pheromone window that trail ``key`` is read from."""
    return own if key == OWN_TRAIL else others


@njit(nogil=True, _nrt=False)
def deposit_level(s, i: int, motion: int) -> int:
    """``deposit_level``: one deposit per cell entered, strong while carrying."""
    params, ints = s[S_PARAMS], s[S_INTS]
    if motion == GRAB:
        return params[P_TRAIL_LEVEL]
    if motion != FORWARD:
        return 0
    if ints[i, CARRYING]:
        return params[P_TRAIL_LEVEL]
    if ints[i, FOLLOWING] or ints[i, PHASE] != FORAGE:
        return 0
    return params[P_TRAVEL_LEVEL]


@njit(nogil=True, inline="always", _nrt=False)
def on_grab(s, i: int) -> None:
    ints = s[S_INTS]
    ints[i, FOLLOWING] = NO_TRAIL
    ints[i, LOOK_TURNS] = 0


@njit(nogil=True, _nrt=False)
def on_delivery(s, i: int) -> None:
    ints = s[S_INTS]
    ints[i, LOOK_TURNS] = 0
    if s[S_PARAMS][P_FOLLOW_TRAIL]:
        start_trail(s, i, OWN_TRAIL)
    else:
        ints[i, FOLLOWING] = NO_TRAIL


@njit(nogil=True, _nrt=False)
def start_trail(s, i: int, key: int) -> None:
    ints = s[S_INTS]
    ints[i, FOLLOWING] = key
    ints[i, TRAIL_RUN] += 1  # a new run: no cell passed on it yet
    ints[i, TRAIL_VISITED] = 0
    ints[i, TRAIL_WAITED] = 0
    ints[i, TRAIL_HOME_R], ints[i, TRAIL_HOME_C] = ints[i, ROW], ints[i, COL]


@njit(nogil=True, inline="always", _nrt=False)
def visited(s, i: int, row: int, col: int) -> bool:
    """``cell in self._trail_visited``."""
    flags = mem.read(s[S_GRID], s[S_ORIGIN], i, 0, row, col, 0)
    return (flags >> TRAIL_SHIFT) == s[S_INTS][i, TRAIL_RUN]


@njit(nogil=True, _nrt=False)
def visit(s, i: int, row: int, col: int) -> None:
    """``self._trail_visited.add(cell)``, counting the cells the run has passed."""
    if visited(s, i, row, col):
        return
    grid, origin, ints = s[S_GRID], s[S_ORIGIN], s[S_INTS]
    flags = mem.read(grid, origin, i, 0, row, col, 0) & ((1 << TRAIL_SHIFT) - 1)
    mem.write(grid, origin, i, 0, row, col, flags | (ints[i, TRAIL_RUN] << TRAIL_SHIFT))
    ints[i, TRAIL_VISITED] += 1


@njit(nogil=True, _nrt=False)
def trail_nearby(s, i: int, others) -> bool:
    """``_trail_nearby``: whether a cell next to the robot holds another's return trail."""
    params, ints = s[S_PARAMS], s[S_INTS]
    if not params[P_SENSE]:
        return False
    found, goal_row, goal_col = nearest(s, i, mem.GOAL_A_CELLS)
    if not found:
        return False
    if abs(goal_row - ints[i, ROW]) + abs(goal_col - ints[i, COL]) < params[P_RECRUIT_DISTANCE]:
        return False
    threshold = s[S_THRESHOLDS][T_RECRUIT]
    c = others.shape[0] // 2
    for d_row in range(c - 1, c + 2):
        for d_col in range(c - 1, c + 2):
            if float(others[d_row, d_col]) >= threshold:
                return True
    return False


@njit(nogil=True, _nrt=False)
def homeward(s, i: int, key: int, row: int, col: int) -> int:
    """``_homeward``: how far the cell lies from where the followed trail leads in."""
    ints = s[S_INTS]
    if key == OWN_TRAIL:
        return abs(row - ints[i, TRAIL_HOME_R]) + abs(col - ints[i, TRAIL_HOME_C])
    origin_row = ints[i, ORIGIN_R]
    if origin_row == ints[i, BOX_ROW_MIN] or origin_row == ints[i, BOX_ROW_MAX]:
        return abs(row - origin_row)
    return abs(col - ints[i, ORIGIN_C])


@njit(nogil=True, _nrt=False)
def follow(s, i: int, own, others):
    """``_follow``: one step outward along the trail followed; NONE at its end."""
    params, thresholds, ints = s[S_PARAMS], s[S_THRESHOLDS], s[S_INTS]
    key, sense = ints[i, FOLLOWING], params[P_SENSE]
    field = window(key, own, others)
    centre = field.shape[0] // 2
    here = float(field[centre, centre]) if sense else 0.0
    row, col, facing = ints[i, ROW], ints[i, COL], ints[i, HEADING]
    right = (facing + 2) % 8
    distance = homeward(s, i, key, row, col)
    found, best, best_turn = False, -1.0, 0
    for k in range(_CANDIDATES.shape[0]):
        d_i, d_j, turn = _CANDIDATES[k, 0], _CANDIDATES[k, 1], _CANDIDATES[k, 2]
        ahead, across = -d_i, d_j
        cell_row = row + ahead * STEP[facing, 0] + across * STEP[right, 0]
        cell_col = col + ahead * STEP[facing, 1] + across * STEP[right, 1]
        if visited(s, i, cell_row, cell_col):
            continue
        if homeward(s, i, key, cell_row, cell_col) < distance:
            continue
        value = float(field[centre + d_i, centre + d_j]) if sense else 0.0
        if value > best:
            found, best, best_turn = True, value, turn
    if not found or best < thresholds[T_FOLLOW] or best < thresholds[T_FOLLOW_RATIO] * here:
        end_trail(s, i, key)
        return NONE, 0
    label = L_FOLLOW_TRAIL if key == OWN_TRAIL else L_RECRUITED
    if best_turn == 0:
        if ints[i, LASER] == 0:  # a robot in the way, most likely coming down the trail
            ints[i, TRAIL_WAITED] += 1
            if ints[i, TRAIL_WAITED] > TRAIL_WAIT:
                ints[i, FOLLOWING] = NO_TRAIL
                return NONE, 0
            return STAY, label
        ints[i, TRAIL_WAITED] = 0
        visit(s, i, row, col)
        return FORWARD, label
    turn = TURN_RIGHT if best_turn > 0 else TURN_LEFT
    set_queue(s, i, 0, turn, abs(best_turn) - 1)
    ints[i, QUEUE_LABEL] = label
    return turn, label


@njit(nogil=True, _nrt=False)
def end_trail(s, i: int, key: int) -> None:
    """``_end_trail``: look round where the trail led somewhere (the cluster)."""
    ints = s[S_INTS]
    ints[i, FOLLOWING] = NO_TRAIL
    if key == OWN_TRAIL or ints[i, TRAIL_VISITED] >= RECRUIT_LOOK_AFTER:
        ints[i, LOOK_TURNS] = LOOK_ROUND


@njit(nogil=True, _nrt=False)
def along_lane(ints, i: int) -> bool:
    """``_along_lane``: heading along the lane, past the lane's first waypoint."""
    if not ints[i, H_SWEEP] or ints[i, SW_INDEX] == 0:
        return False
    facing = ints[i, HEADING]
    return (facing == 2 or facing == 6) == (ints[i, SW_ROWS] != 0)


@njit(nogil=True, _nrt=False)
def covered_ahead(s, i: int, own, others) -> bool:
    """``covered_ahead``: ``covered_run`` marked cells in a row ahead end the lane."""
    ints = s[S_INTS]
    row, col, facing = ints[i, ROW], ints[i, COL], ints[i, HEADING]
    in_a_row = (
        ints[i, H_COVERED_AT] != 0
        and ints[i, COVERED_AT_R] + STEP[facing, 0] == row
        and ints[i, COVERED_AT_C] + STEP[facing, 1] == col
    )
    ints[i, H_COVERED_AT], ints[i, COVERED_AT_R], ints[i, COVERED_AT_C] = 1, row, col
    if not marked_ahead(s, own, others):
        ints[i, COVERED_CELLS] = 0
        return False
    ints[i, COVERED_CELLS] = ints[i, COVERED_CELLS] + 1 if in_a_row else 1
    if ints[i, COVERED_CELLS] >= s[S_PARAMS][P_COVERED_RUN]:
        ints[i, COVERED_CELLS], ints[i, H_COVERED_AT] = 0, 0  # _reset_run
        return True
    return False


@njit(nogil=True, _nrt=False)
def marked_ahead(s, own, others) -> bool:
    """``_marked_ahead``: whether the cell ahead carries enough of the marks it reads."""
    params = s[S_PARAMS]
    if not params[P_SENSE]:
        return False
    threshold = s[S_THRESHOLDS][T_AVOID]
    c = own.shape[0] // 2
    if params[P_AVOID_OTHERS] and float(others[c - 1, c]) >= threshold:
        return True
    return params[P_AVOID_OWN] != 0 and float(own[c - 1, c]) >= threshold
