"""detect_object, the thermal rule: the robot's way to a resource by its heat.

The 3×3 reading is taken flat, ``heat[k]`` for window cell ``k`` in row-major order
(row 0 three cells ahead), in float64, and summed left to right.

* A window cell reading at least ``resource_heat`` (a resource's own cell reads 1 ±
  noise, a neighbour at most 0.8 + noise) is taken to be a resource and becomes the
  heat target, reached by the navigator (with ``hot_cell_target``; this stops the
  circling that the column rule alone produces on a grid).
* Otherwise the paper's column rule steers: toward the column with the largest sum
  (middle: forward), sharply (90° now) when that column's near row is hotter than its
  far row, else forward and then a turn; for at most ``heat_patience`` consecutive
  decisions, after which faint heat is ignored for a while.
* The heat known type-B cells would emit (``1 − d/(heat_radius + 1)``, over-estimated
  by the noise) is subtracted first, so that what is left of a known type B does not
  steer.
"""

from __future__ import annotations

import math

from agents.rules import memory as mem
from agents.rules.compiler import rule
from agents.rules.navigation import avoid, cell_ahead, go_to, set_queue
from agents.rules.state import (
    FORWARD,
    L_APPROACH,
    L_COLLECT_B,
    L_FORWARD_TURN,
    L_SHARP,
    L_TURN,
    NONE,
    TURN_LEFT,
    TURN_RIGHT,
)


@rule
def total(heat) -> float:
    """The sum of the (9,) reading, left to right."""
    value = 0.0
    for k in range(9):
        value += heat[k]
    return value


@rule
def window_cell(robot, k: int):
    """The cell of thermal window cell ``k`` (row-major; row 0 three cells ahead)."""
    return cell_ahead(robot, 3 - k // 3, k % 3 - 1)


@rule(inline=True)
def b_heat(d_row: int, d_col: int, radius: int) -> float:
    """The heat a known type B gives a cell at offset ``(d_row, d_col)``, over-estimated by
    the thermal noise (× 1.15) so that what is left of it does not steer."""
    squared = d_row * d_row + d_col * d_col
    if squared > radius * radius:
        return 0.0
    return max(0.0, 1.0 - math.sqrt(squared) / (radius + 1)) * 1.15


@rule(inline=True)
def discount_known_b(robot, params, m, heat) -> None:
    """The (9,) reading ``heat``, in place, less the heat the known type-B cells near the
    robot would emit; subtracted in ``(row, col)`` order of the cells."""
    near = m.cells[mem.SCRATCH]  # room for as many cells as the known type B
    listed = m.cells[mem.KNOWN_B_CELLS]
    radius = params.heat_radius
    reach = radius + 4
    row, col = robot.row, robot.col
    n_near = 0
    for k in range(mem.listed(m, mem.KNOWN_B_CELLS)):
        b_row, b_col = listed[k, 0], listed[k, 1]
        if abs(b_row - row) <= reach and abs(b_col - col) <= reach:
            j = n_near  # insertion sort into (row, col) order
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
        cell_row, cell_col = window_cell(robot, k)
        value = heat[k]
        for j in range(n_near):
            d_row, d_col = cell_row - near[j, 0], cell_col - near[j, 1]
            if -radius <= d_row <= radius and -radius <= d_col <= radius:
                value -= b_heat(d_row, d_col, radius)
        heat[k] = value if value > 0.0 else 0.0


@rule(inline=True)
def sensed_heat(robot, params, m, thermal, b_target: bool, heat) -> bool:
    """The reading into the flat (9,) ``heat``, less the heat of known type B that are not
    targets; False when what is left is below ``min_heat``."""
    for k in range(9):
        heat[k] = float(thermal[k // 3, k % 3])
    if total(heat) < params.min_heat:
        return False
    if mem.listed(m, mem.KNOWN_B_CELLS) and not b_target:
        discount_known_b(robot, params, m, heat)
        if total(heat) < params.min_heat:
            return False
    return True


@rule(inline=True)
def hottest_new_cell(robot, params, m, heat):
    """The hottest window cell reading at least ``resource_heat`` that is neither ignored
    nor a known type B (the last of equals, row-major): ``(found, row, col)``."""
    found, best_row, best_col, best_heat = False, 0, 0, params.resource_heat
    for k in range(9):
        if heat[k] >= best_heat:
            cell_row, cell_col = window_cell(robot, k)
            if not mem.is_ignored(m, cell_row, cell_col, robot.steps) and not mem.has_flag(
                m, cell_row, cell_col, mem.KNOWN_B
            ):
                found, best_row, best_col, best_heat = True, cell_row, cell_col, heat[k]
    return found, best_row, best_col


@rule
def set_heat_target(robot, params, rng, row: int, col: int, label: int):
    """Aim at the cell ``(row, col)`` (due within 4 moves a cell and 16 more) and take a
    step toward it."""
    robot.has_heat_target, robot.heat_target_row, robot.heat_target_col = True, row, col
    robot.heat_steps = 0
    distance = abs(row - robot.row) + abs(col - robot.col)
    robot.heat_deadline = robot.steps + 4 * distance + 16
    motion, label = go_to(robot, params, rng, row, col, label)
    if motion == NONE:
        robot.has_heat_target = False
    return motion, label


@rule(inline=True)
def approach_heat_target(robot, params, m, rng, label: int):
    """A step toward the heat target; NONE (and the target dropped, and ignored for 2000
    steps) once reached, overdue or unreachable."""
    row, col = robot.heat_target_row, robot.heat_target_col
    here = robot.row == row and robot.col == col
    if here or robot.steps > robot.heat_deadline:
        mem.set_ignored(m, row, col, robot.steps + 2000)
        robot.has_heat_target = False
        return NONE, 0
    motion, label = go_to(robot, params, rng, row, col, label)
    if motion == NONE:
        robot.has_heat_target = False
    return motion, label


@rule(inline=True)
def column_rule(robot, params, rng, heat, label: int):
    """The paper's column rule on the flat (9,) reading: toward the hottest column,
    sharply when its near row is the hotter."""
    left = heat[0] + heat[3] + heat[6]
    middle = heat[1] + heat[4] + heat[7]
    right = heat[2] + heat[5] + heat[8]
    laser = robot.laser
    if middle >= left and middle >= right:
        if laser == 0:
            return avoid(robot, rng, robot.row, robot.col)
        return FORWARD, label
    column, side = (0, TURN_LEFT) if left > right else (2, TURN_RIGHT)
    if heat[6 + column] > heat[column]:
        set_queue(robot, 0, side, 1, L_SHARP)
        return side, L_SHARP
    turn = params.heat_turn  # 45° turns of an ordinary turn: 2 on cardinal headings
    if laser == 0:
        set_queue(robot, 0, side, turn - 1, L_TURN)
        return side, L_TURN
    set_queue(robot, 0, side, turn, L_FORWARD_TURN)
    return FORWARD, L_FORWARD_TURN


@rule(inline=True)
def detect_object(h, robot, params, m, sensed, rng, b_target: bool):
    """detect_object: a step toward heat, or NONE when there is none to follow."""
    label = L_APPROACH
    if robot.has_heat_target:
        motion, got = approach_heat_target(robot, params, m, rng, label)
        if motion != NONE:
            return motion, got
    if b_target and mem.listed(m, mem.KNOWN_B_CELLS):
        found, row, col = mem.nearest(m, mem.KNOWN_B_CELLS, robot.row, robot.col, robot.steps)
        if found:
            return set_heat_target(robot, params, rng, row, col, L_COLLECT_B)
    if robot.steps < robot.heat_ignore_until or (robot.heading & 1 and not params.diagonal):
        return NONE, 0
    heat = robot.heat
    if not sensed_heat(robot, params, m, sensed.thermal, b_target, heat):
        robot.heat_steps = 0
        return NONE, 0
    hottest = heat[0]
    for k in range(1, 9):
        hottest = max(hottest, heat[k])
    if params.hot_cell_target and hottest >= params.resource_heat:
        found, row, col = hottest_new_cell(robot, params, m, heat)
        if found:
            return set_heat_target(robot, params, rng, row, col, label)
    if not h.column_rule_allowed(h, robot, params, m, sensed, rng):
        return NONE, 0
    robot.heat_steps += 1
    if robot.heat_steps > params.heat_patience:
        robot.heat_steps = 0
        robot.heat_ignore_until = robot.steps + 2 * params.heat_patience
        return NONE, 0
    return column_rule(robot, params, rng, heat, label)
