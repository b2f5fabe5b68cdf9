"""Dead reckoning and manoeuvres: headings, moves toward a cell, obstacle avoidance, the
queue of committed motions.

Positions are ``(row, col)`` offsets from the robot's start cell in the world's
orientation (the robot has a compass), as its ``odometry`` reading gives them: exact
by default, drifting from the truth with ``odometry_drift``. A decision is ``(motion, label)``;
``motion = NONE`` where a rule has nothing to say.
"""

from __future__ import annotations

import numpy as np

from agents.rules.compiler import rule
from agents.rules.state import (
    FLOOR,
    FORWARD,
    GOAL_A,
    GOAL_B,
    L_AVOID,
    NONE,
    STEP,
    TURN_LEFT,
    TURN_RIGHT,
    TYPE_A,
    TYPE_B,
)
from stigmergy import draws
from stigmergy.constants import COLOUR_FULL_SCALE

_HALF, _THIRD = COLOUR_FULL_SCALE / 2, COLOUR_FULL_SCALE / 3
#: (3, 3) int64 — the heading of a step of signs ``(sign d_row, sign d_col)``, indexed
#: ``[sign_row + 1, sign_col + 1]`` (the centre, no step, reads 0).
_HEADING_OF_SIGNS = np.zeros((3, 3), dtype=np.int64)
for _heading, (_d_row, _d_col) in enumerate(STEP.tolist()):
    _HEADING_OF_SIGNS[_d_row + 1, _d_col + 1] = _heading


@rule(inline=True)
def surface(green: float, blue: float) -> int:
    """What the two colour readings see: :func:`stigmergy.sensors.classify_colour` for one
    reading (the same thresholds; a test holds the two equal)."""
    if green > _THIRD and blue > _THIRD:
        return GOAL_A if green >= blue else GOAL_B
    if green > _HALF:
        return TYPE_A
    if blue > _HALF:
        return TYPE_B
    return FLOOR


@rule
def heading_of(d_row: int, d_col: int) -> int:
    """The cardinal heading of a unit step along one axis."""
    if d_row < 0:
        return 0
    if d_col > 0:
        return 2
    if d_row > 0:
        return 4
    return 6


@rule(inline=True)
def turn_towards(heading: int, wanted: int) -> int:
    """The 45° turn that brings ``heading`` closest to ``wanted`` (right on a tie)."""
    delta = (wanted - heading) % 8
    return TURN_RIGHT if 0 < delta <= 4 else TURN_LEFT


@rule
def turns_needed(heading: int, wanted: int) -> int:
    """45° turns from ``heading`` to ``wanted``."""
    delta = (wanted - heading) % 8
    return min(delta, 8 - delta)


@rule(inline=True)
def direction(row: int, col: int, heading: int, target_row: int, target_col: int):
    """The paper's move_to_goal on cardinal headings: ``(wanted_heading, distance)``, the
    heading that reduces the row or the column offset to the target and the free run
    needed along it (0: arrived). It keeps going when its heading already does, and
    otherwise turns to the axis that costs the fewest turns (the longer axis on a tie,
    the row first among equals)."""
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
    row_key, col_key = turns_needed(heading, by_row), turns_needed(heading, by_col)
    if col_key < row_key or (col_key == row_key and abs(d_col) > abs(d_row)):
        return by_col, abs(d_col)
    return by_row, abs(d_row)


@rule
def diagonal_direction(row: int, col: int, target_row: int, target_col: int):
    """The paper's move_to_goal on 8 headings: ``(wanted_heading, distance)``, the step
    that brings the robot one cell closer "horizontally and vertically, if possible" and
    the cells along it before one offset is used up (0: arrived, heading 0)."""
    d_row, d_col = target_row - row, target_col - col
    sign_row = int(d_row > 0) - int(d_row < 0)
    sign_col = int(d_col > 0) - int(d_col < 0)
    if sign_row == 0 and sign_col == 0:
        return 0, 0
    wanted = _HEADING_OF_SIGNS[sign_row + 1, sign_col + 1]
    if sign_row != 0 and sign_col != 0:
        return wanted, min(abs(d_row), abs(d_col))
    return wanted, abs(d_row) + abs(d_col)


@rule(inline=True)
def ahead_distance(heading: int, d_row: int, d_col: int, diagonal: bool) -> int:
    """Cells still to go along ``heading`` toward an offset, 0 if that does not help;
    with ``diagonal``, while it is :func:`diagonal_direction`'s step."""
    if diagonal:
        wanted, distance = diagonal_direction(0, 0, d_row, d_col)
        return distance if wanted == heading else 0
    if heading == 0:
        return -d_row if d_row < 0 else 0
    if heading == 2:
        return d_col if d_col > 0 else 0
    if heading == 4:
        return d_row if d_row > 0 else 0
    if heading == 6:
        return -d_col if d_col < 0 else 0
    return 0


@rule
def cell_ahead(robot, ahead: int, across: int):
    """The cell ``ahead`` cells in front of the robot and ``across`` to its right."""
    facing = robot.heading
    right = (facing + 2) % 8
    return (
        robot.row + ahead * STEP[facing, 0] + across * STEP[right, 0],
        robot.col + ahead * STEP[facing, 1] + across * STEP[right, 1],
    )


# -- the queue of committed motions ------------------------------------------------------


@rule
def set_queue(robot, forwards: int, turn: int, turns: int, label: int) -> None:
    """Commit to ``turns`` turns ``turn`` then ``forwards`` forward moves, under ``label``."""
    queue = robot.queue
    # a stack, the next motion last: the turns come first
    for k in range(forwards):
        queue[k] = FORWARD
    for k in range(forwards, forwards + turns):
        queue[k] = turn
    robot.queue_len = forwards + turns
    robot.queue_label = label


@rule
def push_motion(robot, motion: int) -> None:
    """Add ``motion`` after the motions queued (for a rule's own manoeuvre: push them in
    order after emptying the queue with ``robot.queue_len = 0``)."""
    queue, length = robot.queue, robot.queue_len
    if length == queue.shape[0]:
        raise IndexError("the robot's queue of motions is full")
    for k in range(length, 0, -1):
        queue[k] = queue[k - 1]
    queue[0] = motion
    robot.queue_len = length + 1


@rule
def coin_side(rng) -> int:
    """A left or a right turn, even odds."""
    return TURN_LEFT if draws.uniform(rng) < 0.5 else TURN_RIGHT


@rule
def queued(robot, rng, perturb_label: int):
    """The next queued motion and its label (``perturb_label`` while perturbing); NONE
    with the queue empty, or when its next forward move is blocked, which cancels it (a
    perturbation turns instead)."""
    length = robot.queue_len
    if length == 0:
        robot.perturbing = False
        return NONE, 0
    label = perturb_label if robot.perturbing else robot.queue_label
    if robot.queue[length - 1] == FORWARD and robot.laser == 0:
        if robot.perturbing:
            return coin_side(rng), label
        robot.queue_len = 0
        # The side chosen is blocked too: next time, try the other one.
        robot.avoid_side = TURN_RIGHT if robot.avoid_side == TURN_LEFT else TURN_LEFT
        robot.side_forced_until = robot.steps + 30
        return NONE, 0
    robot.queue_len = length - 1
    return robot.queue[length - 1], label


# -- moves ---------------------------------------------------------------------------


@rule
def avoid(robot, rng, target_row: int, target_col: int):
    """detect_obstacle: turn 90° toward the target's side and move two cells, one more for
    each avoidance in quick succession (the paper's "increasing the amount of
    perturbation"); keep the side of the last one within 25 steps, so that consecutive
    avoidances do not undo each other."""
    steps = robot.steps
    recent = steps <= robot.avoid_until
    if steps <= robot.side_forced_until or recent:
        side = robot.avoid_side
    else:
        right = (robot.heading + 2) % 8
        across = (target_row - robot.row) * STEP[right, 0] + (
            target_col - robot.col
        ) * STEP[right, 1]
        if across > 0:
            side = TURN_RIGHT
        elif across < 0:
            side = TURN_LEFT
        else:
            side = coin_side(rng)
    robot.avoid_streak = robot.avoid_streak + 1 if recent else 0
    robot.avoid_side = side
    robot.avoid_until = steps + 25
    set_queue(robot, 2 + min(robot.avoid_streak, 4), side, 1, L_AVOID)
    return side, L_AVOID


@rule
def go_to(robot, params, rng, target_row: int, target_col: int, label: int):
    """One step toward the target with obstacle avoidance; NONE once there. An obstacle
    1–3 cells ahead (a laser reading of 0–2) counts only when it lies before the target."""
    row, col, facing = robot.row, robot.col, robot.heading
    diagonal = params.diagonal
    distance = ahead_distance(facing, target_row - row, target_col - col, diagonal)
    if not distance:
        if diagonal:
            wanted, distance = diagonal_direction(row, col, target_row, target_col)
        else:
            wanted, distance = direction(row, col, facing, target_row, target_col)
        if distance == 0:
            return NONE, 0
        return turn_towards(facing, wanted), label
    laser = robot.laser
    if laser < distance and laser <= 2:
        return avoid(robot, rng, target_row, target_col)
    return FORWARD, label


@rule
def wall_follow(robot, label: int):
    """Forward until blocked, then a left turn."""
    if robot.laser == 0:
        set_queue(robot, 0, TURN_LEFT, 1, label)
        return TURN_LEFT, label
    return FORWARD, label
