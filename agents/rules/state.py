"""What a built-in robot keeps between steps: its named state, labels and constants.

Every robot of a team is one record of :data:`ROBOT` (a numpy structured dtype);
the rules read and write its fields by name (``robot.row``, ``robot.sweep_lane``). A
cell that may be absent (Python's None) is a flag and two coordinates
(``has_heat_target``, ``heat_target_row``, ``heat_target_col``). Cells are
``(row, col)`` offsets from the robot's start cell, by dead reckoning.

The reactive robot's fields come first; the stigmergic robot's (trails, recruitment,
the run of marked cells along a lane) follow, and are 0 for a reactive robot.
"""

from __future__ import annotations

import numpy as np

from stigmergy.constants import HEADINGS, Motion, Surface

STAY, FORWARD, TURN_LEFT = int(Motion.STAY), int(Motion.FORWARD), int(Motion.TURN_LEFT)
TURN_RIGHT, GRAB, DROP = int(Motion.TURN_RIGHT), int(Motion.GRAB), int(Motion.DROP)
FLOOR, TYPE_A, TYPE_B = int(Surface.FLOOR), int(Surface.TYPE_A), int(Surface.TYPE_B)
GOAL_A, GOAL_B = int(Surface.GOAL_A), int(Surface.GOAL_B)

#: (8, 2) int64 — (d_row, d_col) of each heading, 0 = north, clockwise.
STEP = HEADINGS.copy()

#: The motion of a rule that does not apply (where a rule has nothing to say).
NONE = -1

#: Phases of a robot's episode: looking for the goal, its lap of the walls after
#: finding it (or, without the lap, the walk to the corner ahead), then foraging.
FIND_GOAL, LAP, CORNER, FORAGE = 0, 1, 2, 3

#: The trail a robot follows (``robot.following``): none, its own, another robot's.
NO_TRAIL, OWN_TRAIL, OTHERS_TRAIL = 0, 1, 2

#: The longest manoeuvre: 3 + 2·5 moves and 2·3 turns of the watchdog's perturbation.
QUEUE_CAPACITY = 32

#: Behaviour labels; a rule's label is its index here.
LABELS = (
    "idle", "detect goal: drop", "detect reward: grab", "find goal", "follow walls", "align",
    "avoid obstacle", "watchdog: perturb", "move to goal", "detect object: approach heat",
    "collect type B", "detect object: sharp turn", "detect object: turn",
    "detect object: forward, then turn", "detect avoid: leave type B", "wander",
    "locate corner",
    # the stigmergic robot's own
    "follow trail", "recruited: follow trail", "look around",
    # the switchable search and site fidelity
    "return to grab site", "random walk",
)  # fmt: skip
(IDLE, L_DROP, L_GRAB, L_FIND_GOAL, L_FOLLOW_WALLS, L_ALIGN, L_AVOID, L_PERTURB,
 L_TO_GOAL, L_APPROACH, L_COLLECT_B, L_SHARP, L_TURN, L_FORWARD_TURN, L_LEAVE_B,
 L_WANDER, L_CORNER, L_FOLLOW_TRAIL, L_RECRUITED, L_LOOK, L_TO_SITE,
 L_RANDOM_WALK) = range(len(LABELS))  # fmt: skip
#: The reactive robot's label table: every label, one table for both robots (a reactive
#: robot never shows the trail labels; with ``site_fidelity`` it looks round too).
REACTIVE_LABELS = LABELS
#: The label of each phase before foraging.
PHASE_LABELS = (L_FIND_GOAL, L_FOLLOW_WALLS, L_CORNER)

_INT = np.int64
#: One robot's state: ``(name, dtype, what it is)``.
ROBOT_FIELDS: tuple[tuple[str, object, str], ...] = (
    # dead reckoning
    ("row", _INT, "row offset from the start cell"),
    ("col", _INT, "column offset from the start cell"),
    ("heading", _INT, "compass heading, 0 = north, clockwise"),
    ("last_motion", _INT, "the motion it chose last step"),
    ("steps", _INT, "decisions taken this episode"),
    ("box_row_min", _INT, "bounding box of the cells visited"),
    ("box_row_max", _INT, ""),
    ("box_col_min", _INT, ""),
    ("box_col_max", _INT, ""),
    ("box_grew", _INT, "step at which the bounding box last grew"),
    # this step's readings
    ("laser", _INT, "free cells ahead"),
    ("surface", _INT, "what the colour sensors see (stigmergy.constants.Surface)"),
    ("carrying", _INT, "0 nothing, 1 type A, 2 type B"),
    ("stage", _INT, "1 once type B has become a target"),
    # what it has learnt of the arena
    ("phase", _INT, "FIND_GOAL, LAP, CORNER or FORAGE"),
    ("origin_row", _INT, "the goal's (0, 0): where the goal was found"),
    ("origin_col", _INT, ""),
    ("lap_start", _INT, "step at which the lap (or the corner search) began"),
    ("bound_row_min", _INT, "the arena as the sweeps know it (inclusive)"),
    ("bound_row_max", _INT, ""),
    ("bound_col_min", _INT, ""),
    ("bound_col_max", _INT, ""),
    ("wall_known", _INT, (4,), "without the lap: walls met (1), by cardinal heading ÷ 2"),
    ("wall_at", _INT, (4,), "the row or column of the arena's last cells that way"),
    ("side_check", _INT, "heading of the first wall met at the corner (-1: none)"),
    # manoeuvres
    ("queue", _INT, (QUEUE_CAPACITY,), "motions committed to, a stack (next one last)"),
    ("queue_len", _INT, "motions in the queue"),
    ("queue_label", _INT, "label of the queued motions"),
    ("perturbing", np.bool_, "the queue is the watchdog's perturbation"),
    ("waited", _INT, "steps waited at a wall while following walls"),
    ("avoid_side", _INT, "turn of the last avoidance"),
    ("avoid_until", _INT, "avoidances until this step count as one streak"),
    ("avoid_streak", _INT, "avoidances in quick succession"),
    ("side_forced_until", _INT, "keep avoiding on avoid_side until this step"),
    ("escalation", _INT, "perturbations since the last progress"),
    # aims
    ("has_heat_target", np.bool_, "a cell believed to hold a resource"),
    ("heat_target_row", _INT, ""),
    ("heat_target_col", _INT, ""),
    ("heat_deadline", _INT, "step by which the heat target must be reached"),
    ("heat_steps", _INT, "consecutive column-rule decisions"),
    ("heat_ignore_until", _INT, "faint heat is ignored until this step"),
    ("heat", np.float64, (9,), "this step's thermal reading, flat, as the thermal rule takes it"),
    ("has_goal_target", np.bool_, "the goal cell it carries its load to"),
    ("goal_target_row", _INT, ""),
    ("goal_target_col", _INT, ""),
    # the sweep (agents.rules.sweep): lanes and waypoints are arithmetic progressions
    ("sweep_rows", np.bool_, "orientation of the next sweep: lanes along rows"),
    ("has_waypoint", np.bool_, "the waypoint it heads for"),
    ("waypoint_row", _INT, ""),
    ("waypoint_col", _INT, ""),
    ("waypoint_deadline", _INT, "step by which the waypoint must be reached"),
    ("has_sweep", np.bool_, "a sweep is under way"),
    ("sweep_along_rows", np.bool_, "its lanes run along rows"),
    ("sweep_done", np.bool_, "its last lane is finished"),
    ("sweep_reversed", np.bool_, "shared lanes swept from the high wall, in reverse"),
    ("sweep_lane_start", _INT, "the wall its lanes are counted from"),
    ("sweep_lane_sign", _INT, "+1 or -1: the direction lanes are counted in"),
    ("sweep_lane_first", _INT, "offset of the first lane"),
    ("sweep_lane_last", _INT, "largest offset of a lane"),
    ("sweep_lanes", _INT, "lanes of the sweep"),
    ("sweep_lane", _INT, "the current lane"),
    ("sweep_along_low", _INT, "the extent along the lanes"),
    ("sweep_along_high", _INT, ""),
    ("sweep_wp_start", _INT, "the current lane's first waypoint, along it"),
    ("sweep_wp_end", _INT, "its last waypoint"),
    ("sweep_wp_sign", _INT, "direction along the lane"),
    ("sweep_waypoints", _INT, "waypoints of the lane"),
    ("sweep_index", _INT, "the current waypoint"),
    ("sweep_next_start", _INT, "where the next lane starts, along it"),
    ("sweep_current_row", _INT, "the current waypoint's cell"),
    ("sweep_current_col", _INT, ""),
    # site fidelity (``site_fidelity``)
    ("has_site", np.bool_, "the cell of its last grab is known"),
    ("site_row", _INT, ""),
    ("site_col", _INT, ""),
    ("site_return", np.bool_, "heading back to that cell after a delivery"),
    ("site_deadline", _INT, "step by which it must be there"),
    ("site_look", _INT, "turns of the look round at the site still to make"),
    # the stigmergic robot's
    ("following", _INT, "NO_TRAIL, OWN_TRAIL or OTHERS_TRAIL"),
    ("trail_home_row", _INT, "own trail: the cell of the delivery"),
    ("trail_home_col", _INT, ""),
    ("trail_run", _INT, "number of the current trail run (memory marks its cells)"),
    ("trail_visited", _INT, "cells passed on this run"),
    ("trail_waited", _INT, "steps waited for a robot on the trail"),
    ("look_turns", _INT, "turns of the look round still to make"),
    ("recruit_after", _INT, "no recruitment before this step"),
    ("covered_cells", _INT, "marked cells ahead in a row along the lane"),
    ("has_covered_at", np.bool_, "the cell the last one was counted from"),
    ("covered_at_row", _INT, ""),
    ("covered_at_col", _INT, ""),
    ("trail_pending", np.bool_, "the find's richness is read at the next step (``trail_heat``)"),
    ("trail_poor", np.bool_, "too little heat near its last grab: no strong trail laid"),
    ("recruit_pending", np.bool_, "a recruitment run whose outcome is not known yet"),
    ("recruit_started", _INT, "step at which it began"),
    # counters (agents.stigmergic.COUNTERS)
    ("trails_laid", _INT, "strong return trails laid after a grab"),
    ("recruitments", _INT, "recruitment runs begun: another robot's trail followed"),
    ("recruit_grabs", _INT, "recruitment runs followed by a grab within RECRUIT_HORIZON steps"),
    ("recruit_nowhere", _INT, "recruitment runs followed by no grab within RECRUIT_HORIZON"),
)


#: The fields as numpy declares them: ``(name, dtype)`` or ``(name, dtype, shape)``.
ROBOT_SPEC = tuple(tuple(field[:-1]) for field in ROBOT_FIELDS)
#: The structured dtype of a robot's record.
ROBOT = np.dtype(list(ROBOT_SPEC), align=True)


def new_robots(n: int, dtype: np.dtype = ROBOT) -> np.ndarray:
    """(n,) records of robots that have not moved yet."""
    robots = np.zeros(n, dtype=dtype)
    robots["last_motion"] = STAY
    robots["phase"] = FIND_GOAL
    robots["queue_label"] = L_AVOID
    robots["avoid_side"] = TURN_LEFT
    robots["avoid_until"] = -1
    robots["side_forced_until"] = -1
    robots["side_check"] = -1
    robots["sweep_rows"] = True
    return robots
