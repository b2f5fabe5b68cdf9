"""Where a compiled robot keeps its state: labels, parameter and state columns.

The reactive robot and the stigmergic one share the layout: the reactive robot is the
stigmergic one with every pheromone switch off and deposit levels 0, so its ``P_`` and
``T_`` columns of the stigmergic rules hold 0 and its trail columns stay 0.

The kernel's state (``ReactiveBatch.kernel()``) is the tuple of :data:`STATE_NAMES`.
During robot ``i``'s step, the rules (:mod:`agents.compiled.reactive_rules` and the
modules it uses) take one tuple ``s`` indexed by the ``S_`` constants, in which robot
``i``'s own grid and cell lists stand for the ``store`` holding every robot's:

======================  ===================  ==============================================
index                   shape, dtype         what
======================  ===================  ==============================================
``S_PARAMS``            (N_PARAMS,) int64    integer parameters (``P_`` columns)
``S_THRESHOLDS``        (N_THRESHOLDS,) f64  ``resource_heat``, ``min_heat`` and the
                                             stigmergic thresholds (``T_``)
``S_B_HEAT``            (2r+1, 2r+1) f64     heat a known type B gives each offset (r:
                                             heat radius), as ``ReactivePolicy._b_heat``
``S_INTS``              (n, N_INTS) int64    each robot's scalar state (columns below)
``S_QUEUE``             (n, 32) int64        each robot's manoeuvre, a stack (next motion
                                             last; its length ``ints[i, QUEUE_LEN]``)
``S_GRID``              (2, h, w) int64      robot ``i``'s grid (:mod:`~agents.compiled.
                                             memory`)
``S_ORIGIN``            (n, 2) int64         each robot's grid origin
``S_GOAL_A_CELLS`` …    (capacity, 2) int64  robot ``i``'s lists of goal A, goal B and
``S_KNOWN_B_CELLS``                          known type-B cells
``S_COUNTS``            (n, 3) int64         lengths of every robot's cell lists
``S_WD_KEYS`` …         see memory           the loop watchdogs: ``keys``, ``visits``,
``S_WD_META``                                ``slots``, ``meta``
``S_RNG``               (n, 6) uint64        each robot's PCG64 state (``draws``)
``S_WORK``              (9,) float64         scratch: the thermal reading, flat
``S_NEAR``              (m, 2) int64         scratch: known type B near the robot
======================  ===================  ==============================================

The robot's pheromone windows, (k, k) float32 each (k = 2r + 1, row 0 ahead: the
observation's ``pheromone_own`` and ``pheromone_others``), are passed beside ``s`` to the
rules that read them, as the thermal reading is.

Which cells a trail-follower passed on its run (``StigmergicPolicy._trail_visited``) lie
in its grid too: a cell's flags shifted right by :data:`TRAIL_SHIFT` equal the run's
number (``ints[i, TRAIL_RUN]``), so a new run forgets the last one's cells at once.

A column holding a cell that may be absent (Python ``None``) comes as ``H_X`` (1 if
held), ``X_R``, ``X_C``.
"""

from __future__ import annotations

import numpy as np

from agents.odometry import STAY, TURN_LEFT
from stigmergy.constants import HEADINGS

#: Behaviour labels, as ``ReactivePolicy.behaviour`` spells them; codes index this.
LABELS = (
    "idle", "detect goal: drop", "detect reward: grab", "find goal", "follow walls", "align",
    "avoid obstacle", "watchdog: perturb", "move to goal", "detect object: approach heat",
    "collect type B", "detect object: sharp turn", "detect object: turn",
    "detect object: forward, then turn", "detect avoid: leave type B", "wander",
    # the stigmergic robot's own (StigmergicPolicy)
    "follow trail", "recruited: follow trail", "look around",
)  # fmt: skip
(IDLE, L_DROP, L_GRAB, L_FIND_GOAL, L_FOLLOW_WALLS, L_ALIGN, L_AVOID, L_PERTURB,
 L_TO_GOAL, L_APPROACH, L_COLLECT_B, L_SHARP, L_TURN, L_FORWARD_TURN, L_LEAVE_B,
 L_WANDER, L_FOLLOW_TRAIL, L_RECRUITED, L_LOOK) = range(len(LABELS))  # fmt: skip
#: The labels the reactive robot uses: all but the stigmergic robot's own.
REACTIVE_LABELS = LABELS[:L_FOLLOW_TRAIL]

#: (8, 2) int64 — (d_row, d_col) of each heading.
STEP = HEADINGS.copy()

#: The motion of a rule that does not apply (the Python rule returns None).
NONE = -1
FIND_GOAL, LAP, FORAGE = 0, 1, 2
#: The trail a robot follows (``ints[i, FOLLOWING]``): none, its own, another robot's.
NO_TRAIL, OWN_TRAIL, OTHERS_TRAIL = 0, 1, 2
#: Bits of a grid cell's flags below the trail run's number.
TRAIL_SHIFT = 8
QUEUE_CAPACITY = 32  # the longest manoeuvre: 3 + 2·5 moves and 2·3 turns

#: Names of the kernel's state arrays, in order (``store``: the typed list of memory).
STATE_NAMES = (
    "params", "thresholds", "b_heat", "ints", "queue", "store", "origin", "counts",
    "wd_keys", "wd_visits", "wd_slots", "wd_meta", "rng", "work", "near",
)  # fmt: skip
(S_PARAMS, S_THRESHOLDS, S_B_HEAT, S_INTS, S_QUEUE, S_GRID, S_ORIGIN, S_GOAL_A_CELLS,
 S_GOAL_B_CELLS, S_KNOWN_B_CELLS, S_COUNTS, S_WD_KEYS, S_WD_VISITS, S_WD_SLOTS, S_WD_META,
 S_RNG, S_WORK, S_NEAR) = range(18)  # fmt: skip

(P_WATCHDOG, P_REPEATS, P_WINDOW, P_SPACING, P_HALF_WIDTH, P_WAYPOINT_STEP,
 P_HEAT_PATIENCE, P_WALL_WAIT, P_RESTART_SWEEP, P_COLLECT_B, P_HEAT_RADIUS,
 # the stigmergic rules' (StigmergicPolicy's parameters; all 0 for the reactive robot)
 P_SENSE, P_AVOID_OWN, P_AVOID_OTHERS, P_SHARED_LANES, P_FOLLOW_TRAIL, P_RECRUIT,
 P_TRAVEL_LEVEL, P_TRAIL_LEVEL, P_COVERED_RUN, P_RECRUIT_COOLDOWN, P_RECRUIT_DISTANCE,
 N_PARAMS) = range(23)  # fmt: skip
(T_RESOURCE_HEAT, T_MIN_HEAT, T_AVOID, T_FOLLOW, T_FOLLOW_RATIO, T_RECRUIT,
 N_THRESHOLDS) = range(7)  # fmt: skip

(ROW, COL, HEADING, LAST_MOTION, STEPS, BOX_ROW_MIN, BOX_ROW_MAX, BOX_COL_MIN,
 BOX_COL_MAX, BOX_GREW, PHASE, ORIGIN_R, ORIGIN_C, LASER, SURFACE, CARRYING, STAGE,
 QUEUE_LEN, QUEUE_LABEL, PERTURBING, WAITED, LAP_START,
 H_HEAT_TARGET, HEAT_TARGET_R, HEAT_TARGET_C, H_GOAL_TARGET, GOAL_TARGET_R, GOAL_TARGET_C,
 HEAT_DEADLINE, HEAT_STEPS, HEAT_IGNORE_UNTIL, AVOID_SIDE, AVOID_UNTIL, AVOID_STREAK,
 SIDE_FORCED_UNTIL, SWEEP_ROWS, H_WAYPOINT, WAYPOINT_R, WAYPOINT_C, WAYPOINT_DEADLINE,
 ESCALATION,
 # the sweep (agents.sweep.Sweep): its lanes and waypoints are arithmetic progressions
 H_SWEEP, SW_ROWS, SW_DONE, SW_LANE_START, SW_LANE_SIGN, SW_LANE_FIRST, SW_LANE_LAST,
 SW_N_LANES, SW_LANE, SW_ALONG_LOW, SW_ALONG_HIGH, SW_WP_START, SW_WP_END, SW_WP_SIGN,
 SW_N_WAYPOINTS, SW_INDEX, SW_NEXT_START, SW_CURRENT_R, SW_CURRENT_C,
 SW_REVERSED,  # shared lanes from the high wall: lane k lies where lane (n − 1 − k) would
 # the stigmergic robot's (StigmergicPolicy): the trail it follows, the look round, the
 # next recruitment, the run of marked cells ahead along a lane
 FOLLOWING, TRAIL_HOME_R, TRAIL_HOME_C, TRAIL_RUN, TRAIL_VISITED, TRAIL_WAITED, LOOK_TURNS,
 RECRUIT_AFTER, COVERED_CELLS, H_COVERED_AT, COVERED_AT_R, COVERED_AT_C,
 N_INTS) = range(74)  # fmt: skip


def initial_ints(n: int) -> np.ndarray:
    """(n, N_INTS) int64 — the scalar state of a ``ReactivePolicy`` after ``reset``."""
    ints = np.zeros((n, N_INTS), dtype=np.int64)
    ints[:, LAST_MOTION] = STAY
    ints[:, PHASE] = FIND_GOAL
    ints[:, QUEUE_LABEL] = L_AVOID
    ints[:, AVOID_SIDE] = TURN_LEFT
    ints[:, AVOID_UNTIL] = -1
    ints[:, SIDE_FORCED_UNTIL] = -1
    ints[:, SWEEP_ROWS] = 1
    return ints
