"""Compiled manoeuvres: the queue, obstacle avoidance and moves toward a cell (twins of
``ReactivePolicy._queued``, ``_avoid``, ``_go_to``, ``_nearest``, ``_return_to_goal``).

Each function takes the state tuple ``s`` (:mod:`agents.compiled.layout`) and a robot
index ``i``; a decision is ``(motion, label)``, ``motion = NONE`` where the Python
method returns None.
"""

from __future__ import annotations

from numba import njit

from agents.compiled import memory as mem
from agents.compiled.layout import (
    AVOID_SIDE,
    AVOID_STREAK,
    AVOID_UNTIL,
    CARRYING,
    COL,
    GOAL_TARGET_C,
    GOAL_TARGET_R,
    H_GOAL_TARGET,
    HEADING,
    L_AVOID,
    L_FIND_GOAL,
    L_PERTURB,
    L_TO_GOAL,
    LASER,
    NONE,
    PERTURBING,
    QUEUE_LABEL,
    QUEUE_LEN,
    ROW,
    S_COUNTS,
    S_GOAL_A_CELLS,
    S_GOAL_B_CELLS,
    S_GRID,
    S_INTS,
    S_KNOWN_B_CELLS,
    S_ORIGIN,
    S_QUEUE,
    S_RNG,
    S_WD_KEYS,
    S_WD_META,
    S_WD_SLOTS,
    S_WD_VISITS,
    SIDE_FORCED_UNTIL,
    STEP,
    STEPS,
)
from agents.compiled.navigation import (
    ahead_distance,
    direction,
    turn_towards,
)
from agents.odometry import (
    FORWARD,
    STAY,
    TURN_LEFT,
    TURN_RIGHT,
)
from stigmergy import draws


@njit(nogil=True, inline="always", _nrt=False)
def set_ignored(s, i: int, row: int, col: int, until: int) -> None:
    mem.write(s[S_GRID], s[S_ORIGIN], i, 1, row, col, until)


@njit(nogil=True, inline="always", _nrt=False)
def is_ignored(s, i: int, row: int, col: int, now: int) -> bool:
    """``self.ignored.get(cell, -1) > now``."""
    return mem.ignored_until(s[S_GRID], s[S_ORIGIN], i, row, col) > now


@njit(nogil=True, inline="always", _nrt=False)
def progress(s, i: int) -> None:
    mem.watchdog_progress(s[S_WD_KEYS], s[S_WD_VISITS], s[S_WD_SLOTS], s[S_WD_META], i)


@njit(nogil=True, inline="always", _nrt=False)
def coin_side(s, i: int) -> int:
    """``TURN_LEFT if self.rng.random() < 0.5 else TURN_RIGHT``."""
    return TURN_LEFT if draws.uniform(s[S_RNG][i]) < 0.5 else TURN_RIGHT


@njit(nogil=True, _nrt=False)
def set_queue(s, i: int, forwards: int, turn: int, turns: int) -> None:
    """``self._queue = [FORWARD] * forwards + [turn] * turns`` (popped from the end)."""
    ints, queue = s[S_INTS], s[S_QUEUE]
    for k in range(forwards):
        queue[i, k] = FORWARD
    for k in range(forwards, forwards + turns):
        queue[i, k] = turn
    ints[i, QUEUE_LEN] = forwards + turns


@njit(nogil=True, inline="always", _nrt=False)
def listed_cells(s, kind: int):
    """Robot ``i``'s (capacity, 2) list of cells of ``kind`` (memory's cell-list kinds)."""
    if kind == 0:
        return s[S_GOAL_A_CELLS]
    if kind == 1:
        return s[S_GOAL_B_CELLS]
    return s[S_KNOWN_B_CELLS]


@njit(nogil=True, _nrt=False)
def nearest(s, i: int, kind: int):
    """``_nearest(cells of kind)``: ``(found, row, col)``."""
    ints, counts = s[S_INTS], s[S_COUNTS]
    listed = listed_cells(s, kind)
    row, col, now = ints[i, ROW], ints[i, COL], ints[i, STEPS]
    found, best_row, best_col, best_distance = False, 0, 0, 1 << 30
    for k in range(counts[i, kind]):
        cell_row, cell_col = listed[k, 0], listed[k, 1]
        if is_ignored(s, i, cell_row, cell_col, now):
            continue
        distance = abs(cell_row - row) + abs(cell_col - col)
        if distance < best_distance or (
            distance == best_distance
            and (cell_row < best_row or (cell_row == best_row and cell_col < best_col))
        ):
            found, best_row, best_col, best_distance = True, cell_row, cell_col, distance
    return found, best_row, best_col


@njit(nogil=True, _nrt=False)
def queued(s, i: int):
    ints, queue = s[S_INTS], s[S_QUEUE]
    length = ints[i, QUEUE_LEN]
    if length == 0:
        ints[i, PERTURBING] = 0
        return NONE, 0
    label = L_PERTURB if ints[i, PERTURBING] else ints[i, QUEUE_LABEL]
    if queue[i, length - 1] == FORWARD and ints[i, LASER] == 0:
        if ints[i, PERTURBING]:
            return coin_side(s, i), label
        ints[i, QUEUE_LEN] = 0
        # The side we chose is blocked too: next time, try the other one.
        ints[i, AVOID_SIDE] = TURN_RIGHT if ints[i, AVOID_SIDE] == TURN_LEFT else TURN_LEFT
        ints[i, SIDE_FORCED_UNTIL] = ints[i, STEPS] + 30
        return NONE, 0
    ints[i, QUEUE_LEN] = length - 1
    return queue[i, length - 1], label


@njit(nogil=True, _nrt=False)
def avoid(s, i: int, target_row: int, target_col: int):
    """``_avoid``: turn 90° and move two cells (more if it keeps happening)."""
    ints = s[S_INTS]
    steps, facing = ints[i, STEPS], ints[i, HEADING]
    recent = steps <= ints[i, AVOID_UNTIL]
    if steps <= ints[i, SIDE_FORCED_UNTIL] or recent:
        side = ints[i, AVOID_SIDE]
    else:
        right = (facing + 2) % 8
        across = (target_row - ints[i, ROW]) * STEP[right, 0] + (target_col - ints[i, COL]) * STEP[
            right, 1
        ]
        if across > 0:
            side = TURN_RIGHT
        elif across < 0:
            side = TURN_LEFT
        else:
            side = coin_side(s, i)
    ints[i, AVOID_STREAK] = ints[i, AVOID_STREAK] + 1 if recent else 0
    ints[i, AVOID_SIDE] = side
    ints[i, AVOID_UNTIL] = steps + 25
    set_queue(s, i, 2 + min(ints[i, AVOID_STREAK], 4), side, 1)
    ints[i, QUEUE_LABEL] = L_AVOID
    return side, L_AVOID


@njit(nogil=True, _nrt=False)
def go_to(s, i: int, target_row: int, target_col: int, label: int):
    """``_go_to``: one step toward the target with obstacle avoidance; NONE once there."""
    ints = s[S_INTS]
    row, col, facing = ints[i, ROW], ints[i, COL], ints[i, HEADING]
    distance = ahead_distance(facing, target_row - row, target_col - col)
    if not distance:
        wanted, distance = direction(row, col, facing, target_row, target_col)
        if distance == 0:
            return NONE, 0
        return turn_towards(facing, wanted), label
    laser = ints[i, LASER]
    if laser < distance and laser <= 2:
        return avoid(s, i, target_row, target_col)
    return FORWARD, label


@njit(nogil=True, _nrt=False)
def wall_follow(s, i: int, label: int):
    ints = s[S_INTS]
    if ints[i, LASER] == 0:
        set_queue(s, i, 0, TURN_LEFT, 1)
        ints[i, QUEUE_LABEL] = label
        return TURN_LEFT, label
    return FORWARD, label


@njit(nogil=True, _nrt=False)
def return_to_goal(s, i: int):
    ints = s[S_INTS]
    steps = ints[i, STEPS]
    target_row, target_col = ints[i, GOAL_TARGET_R], ints[i, GOAL_TARGET_C]
    if not ints[i, H_GOAL_TARGET] or is_ignored(s, i, target_row, target_col, steps):
        found, target_row, target_col = nearest(s, i, ints[i, CARRYING] - 1)
        ints[i, H_GOAL_TARGET] = found
        ints[i, GOAL_TARGET_R], ints[i, GOAL_TARGET_C] = target_row, target_col
        if not found:
            return wall_follow(s, i, L_FIND_GOAL)
    motion, label = go_to(s, i, target_row, target_col, L_TO_GOAL)
    if motion == NONE:  # on a remembered goal cell that does not read as one
        set_ignored(s, i, target_row, target_col, steps + 500)
        return STAY, L_TO_GOAL
    return motion, label
