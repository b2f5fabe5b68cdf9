"""The pheromone robot's rules: the hooks :data:`HOOKS` that make the reactive robot
stigmergic (see :mod:`agents.stigmergic` for the rules in prose).

Each is a hook of :mod:`agents.rules.reactive` (the same arguments); the pheromone
windows ``sensed.pheromone_own`` and ``sensed.pheromone_others`` are (k, k) float32,
row 0 ahead, read as float64; a robot that does not sense pheromone reads zeros.
"""

from __future__ import annotations

import numpy as np

from agents.rules import memory as mem
from agents.rules.compiler import Hooks, rule
from agents.rules.navigation import cell_ahead, set_queue
from agents.rules.reactive import forget_on_delivery, forget_on_grab, wander
from agents.rules.state import (
    FORAGE,
    FORWARD,
    GRAB,
    L_FOLLOW_TRAIL,
    L_LOOK,
    L_RECRUITED,
    NO_TRAIL,
    NONE,
    OTHERS_TRAIL,
    OWN_TRAIL,
    STAY,
    STEP,
    TURN_LEFT,
    TURN_RIGHT,
)
from agents.rules.thermal import sensed_heat, total

#: (4, 3) int64 — the cells a trail-follower weighs, in order: window offset (row, col)
#: from the centre — ahead, left, right, behind — and the 45° turns that face it.
CANDIDATES = np.array([(-1, 0, 0), (0, -1, -2), (0, 1, 2), (1, 0, 4)], dtype=np.int64)
#: Steps a trail-follower waits for a robot in its way (one coming down the trail)
#: before it gives the trail up.
TRAIL_WAIT = 3
#: Trail steps after which the end of a recruitment run is worth a look round.
RECRUIT_LOOK_AFTER = 3
#: Turns of the look round at a trail's end: three quarter turns, the thermal rule
#: watching.
LOOK_ROUND = 6
#: Steps after the start of a recruitment run within which a grab counts as the run's
#: outcome (``recruit_grabs``); a run without one led nowhere (``recruit_nowhere``).
RECRUIT_HORIZON = 60


@rule
def deposit_level(h, robot, params, m, sensed, rng, motion: int) -> int:
    """One deposit per cell entered (marks laid while turning on the spot would make hot
    spots that a trail-follower takes for the trail's strong end): the trail level from
    a grab to the delivery, the travel level while searching, nothing while following a
    trail or before foraging (marks along the walls say nothing of the lanes, and many
    robots' laps add up to what reads as a return trail)."""
    if motion == GRAB:  # the trail's end, unless the find's richness is still to be read
        return params.trail_level if params.trail_heat <= 0.0 else 0
    if robot.carrying and robot.trail_pending:
        judge_find(robot, params, m, sensed)
    if motion != FORWARD:
        return 0
    if robot.carrying:
        return params.travel_level if robot.trail_poor else params.trail_level
    if robot.following != NO_TRAIL or robot.phase != FORAGE:
        return 0
    return params.travel_level


@rule(inline=True)
def judge_find(robot, params, m, sensed) -> None:
    """The step after a grab, with the resource gone from the window: whether heat is
    left near the find (the thermal rule's reading, :func:`~agents.rules.thermal.
    sensed_heat`, summed: at least ``trail_heat``). A poor find lays travel marks home
    instead of its strong trail, and its trail is not followed back: there is nothing
    left to lead anyone to."""
    robot.trail_pending = False
    rich = True
    if params.trail_heat > 0.0:
        heat = robot.heat  # scratch: the thermal rule refills it before it reads it
        b_target = params.collect_type_b and robot.stage == 1
        rich = sensed_heat(robot, params, m, sensed.thermal, b_target, heat) and (
            total(heat) >= params.trail_heat
        )
    robot.trail_poor = not rich
    if rich:
        robot.trails_laid += 1


@rule
def on_grab(h, robot, params, m, sensed, rng) -> None:
    forget_on_grab(h, robot, params, m, sensed, rng)
    robot.following = NO_TRAIL
    robot.look_turns = 0
    robot.trail_pending, robot.trail_poor = True, False
    if robot.recruit_pending:
        robot.recruit_pending = False
        if robot.steps - robot.recruit_started <= RECRUIT_HORIZON:
            robot.recruit_grabs += 1
        else:
            robot.recruit_nowhere += 1


@rule
def on_delivery(h, robot, params, m, sensed, rng) -> None:
    """After a delivery, follow its own trail back to where it grabbed (unless the find
    was poor, :func:`judge_find`)."""
    forget_on_delivery(h, robot, params, m, sensed, rng)
    robot.look_turns = 0
    if params.follow_trail and not robot.trail_poor:
        start_trail(robot, OWN_TRAIL)
    else:
        robot.following = NO_TRAIL


@rule
def shared_lanes(h, robot, params, m, sensed, rng) -> bool:
    return params.shared_lanes


@rule
def column_rule_allowed(h, robot, params, m, sensed, rng) -> bool:
    """Not while on a trail: faint heat would pull the robot off it, and it leads to
    surer heat."""
    return robot.following == NO_TRAIL


@rule
def explore(h, robot, params, m, sensed, rng):
    """Follow a trail, look round at its end, be recruited by another's trail, or wander."""
    settle_recruitment(robot, params)
    if robot.following != NO_TRAIL:
        motion, label = follow(robot, params, m, sensed)
        if motion != NONE:
            return motion, label
    if robot.look_turns:
        robot.look_turns -= 1
        return TURN_LEFT, L_LOOK
    if (
        params.recruit
        and robot.steps >= robot.recruit_after
        and trail_nearby(robot, params, m, sensed)
    ):
        start_trail(robot, OTHERS_TRAIL)
        robot.recruit_after = robot.steps + params.recruit_cooldown
        motion, label = follow(robot, params, m, sensed)
        if motion != NONE:
            if robot.recruit_pending:  # superseded before any grab
                robot.recruit_nowhere += 1
            robot.recruitments += 1
            robot.recruit_pending, robot.recruit_started = True, robot.steps
            return motion, label
    return wander(h, robot, params, m, sensed, rng)


@rule(inline=True)
def settle_recruitment(robot, params) -> None:
    """A recruitment run ``RECRUIT_HORIZON`` steps old without a grab led nowhere: count
    it, and hold off the next recruitment ``dud_cooldown`` steps more (the negative
    feedback of a trail to an emptied cluster)."""
    if robot.recruit_pending and robot.steps - robot.recruit_started > RECRUIT_HORIZON:
        robot.recruit_pending = False
        robot.recruit_nowhere += 1
        robot.recruit_after = max(robot.recruit_after, robot.steps + params.dud_cooldown)


# -- trails ------------------------------------------------------------------------------


@rule
def start_trail(robot, key: int) -> None:
    robot.following = key
    robot.trail_run += 1  # a new run: no cell passed on it yet
    robot.trail_visited = 0
    robot.trail_waited = 0
    robot.trail_home_row, robot.trail_home_col = robot.row, robot.col


@rule
def visited(robot, m, row: int, col: int) -> bool:
    """Whether the current trail run passed the cell."""
    return (mem.read(m, 0, row, col, 0) >> mem.TRAIL_SHIFT) == robot.trail_run


@rule(inline=True)
def visit(robot, m, row: int, col: int) -> None:
    """Mark the cell passed on the current run, counting the cells the run has passed."""
    if visited(robot, m, row, col):
        return
    flags = mem.read(m, 0, row, col, 0) & ((1 << mem.TRAIL_SHIFT) - 1)
    mem.write(m, 0, row, col, flags | (robot.trail_run << mem.TRAIL_SHIFT))
    robot.trail_visited += 1


@rule(inline=True)
def trail_nearby(robot, params, m, sensed) -> bool:
    """Whether a cell next to the robot holds a return trail of another robot, at least
    ``recruit_distance`` from the nearest goal cell (nearer, every robot's trail runs
    into the goal and the field does not tell one from another)."""
    if not params.sense_pheromone:
        return False
    found, goal_row, goal_col = mem.nearest(m, mem.GOAL_A_CELLS, robot.row, robot.col, robot.steps)
    if not found:
        return False
    if abs(goal_row - robot.row) + abs(goal_col - robot.col) < params.recruit_distance:
        return False
    others = sensed.pheromone_others
    c = others.shape[0] // 2
    for d_row in range(c - 1, c + 2):
        for d_col in range(c - 1, c + 2):
            if float(others[d_row, d_col]) >= params.recruit_threshold:
                return True
    return False


@rule
def homeward(robot, key: int, row: int, col: int) -> int:
    """How far the cell lies from where the followed trail leads in: cells (row + column)
    to the delivery cell for the own trail; for another robot's, which ends at a goal
    cell of its choosing, cells from the goal's wall, the one distance that every trail
    into the goal reduces at each step."""
    if key == OWN_TRAIL:
        return abs(row - robot.trail_home_row) + abs(col - robot.trail_home_col)
    origin_row = robot.origin_row
    if origin_row == robot.bound_row_min or origin_row == robot.bound_row_max:
        return abs(row - origin_row)
    return abs(col - robot.origin_col)


@rule
def follow(robot, params, m, sensed):
    """One step outward along the trail followed; NONE at its end (after a look round
    where the trail led somewhere).

    Of the cells ahead, left, right and behind, the one with the most of the trail's
    pheromone, at least ``follow_threshold`` and ``follow_ratio`` times the current
    cell's; cells passed on this run (the trail's newer, stronger end) and cells nearer
    where the trail leads in (:func:`homeward`: pheromone diffused from the trail, not
    the trail) are left out. It lays nothing while it follows.
    """
    key, sense = robot.following, params.sense_pheromone
    field = sensed.pheromone_own if key == OWN_TRAIL else sensed.pheromone_others
    centre = field.shape[0] // 2
    here = float(field[centre, centre]) if sense else 0.0
    distance = homeward(robot, key, robot.row, robot.col)
    found, best, best_turn = False, -1.0, 0
    for k in range(CANDIDATES.shape[0]):
        d_i, d_j, turn = CANDIDATES[k, 0], CANDIDATES[k, 1], CANDIDATES[k, 2]
        cell_row, cell_col = cell_ahead(robot, -d_i, d_j)
        if visited(robot, m, cell_row, cell_col):
            continue
        if homeward(robot, key, cell_row, cell_col) < distance:
            continue
        value = float(field[centre + d_i, centre + d_j]) if sense else 0.0
        if value > best:
            found, best, best_turn = True, value, turn
    if not found or best < params.follow_threshold or best < params.follow_ratio * here:
        end_trail(robot, params, key)
        return NONE, 0
    label = L_FOLLOW_TRAIL if key == OWN_TRAIL else L_RECRUITED
    if best_turn == 0:
        if robot.laser == 0:  # a robot in the way, most likely coming down the trail
            robot.trail_waited += 1
            if robot.trail_waited > TRAIL_WAIT:
                robot.following = NO_TRAIL
                return NONE, 0
            return STAY, label
        robot.trail_waited = 0
        visit(robot, m, robot.row, robot.col)
        return FORWARD, label
    turn = TURN_RIGHT if best_turn > 0 else TURN_LEFT
    set_queue(robot, 0, turn, abs(best_turn) - 1, label)
    return turn, label


@rule(inline=True)
def end_trail(robot, params, key: int) -> None:
    """At a trail's end: look round where it led somewhere (the cluster)."""
    robot.following = NO_TRAIL
    if key == OWN_TRAIL or robot.trail_visited >= RECRUIT_LOOK_AFTER:
        robot.look_turns = LOOK_ROUND


# -- sweeping: marked ground is covered ground ---------------------------------------------


@rule
def covered_ahead(h, robot, params, m, sensed, rng) -> bool:
    """``covered_run`` marked cells in a row ahead along a lane end the lane: the ground
    ahead was swept already, by the robot before its last delivery or by another."""
    row, col, facing = robot.row, robot.col, robot.heading
    in_a_row = (
        robot.has_covered_at
        and robot.covered_at_row + STEP[facing, 0] == row
        and robot.covered_at_col + STEP[facing, 1] == col
    )
    robot.has_covered_at, robot.covered_at_row, robot.covered_at_col = True, row, col
    if not marked_ahead(params, sensed):
        robot.covered_cells = 0
        return False
    robot.covered_cells = robot.covered_cells + 1 if in_a_row else 1
    if robot.covered_cells >= params.covered_run:
        robot.covered_cells, robot.has_covered_at = 0, False
        return True
    return False


@rule(inline=True)
def marked_ahead(params, sensed) -> bool:
    """Whether the cell ahead carries enough of the marks the robot reads."""
    if not params.sense_pheromone:
        return False
    threshold = params.avoid_threshold
    own, others = sensed.pheromone_own, sensed.pheromone_others
    c = own.shape[0] // 2
    if params.avoid_others and float(others[c - 1, c]) >= threshold:
        return True
    return params.avoid_own and float(own[c - 1, c]) >= threshold


#: The stigmergic robot's hooks.
HOOKS = Hooks(
    explore=explore,
    covered_ahead=covered_ahead,
    column_rule_allowed=column_rule_allowed,
    deposit_level=deposit_level,
    shared_lanes=shared_lanes,
    on_grab=on_grab,
    on_delivery=on_delivery,
)
