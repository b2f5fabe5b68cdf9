"""The rules of :class:`agents.reactive.ReactivePolicy`, compiled: one robot's decision.

Where the Python policy calls a hook that :class:`agents.stigmergic.StigmergicPolicy`
overrides, these rules call its twin in :mod:`agents.compiled.stigmergic_rules`, which
the reactive robot's parameters make a no-op: one decision serves both robots.

Every function in this package is the compiled twin of the ``ReactivePolicy`` method
(or :mod:`agents.odometry`, :mod:`agents.sweep`, :mod:`agents.watchdog` function) of the
same name less its underscore, and computes exactly what it computes for robot ``i`` —
the same decisions, the same random draws (:mod:`stigmergy.draws`), the same
floating-point sums in the same order; a whole-episode test holds the two equal, step
by step. The Python policy stays the readable reference: change a rule there first,
then here.

:func:`read_observation` and :func:`decide` are one ``act``: ``_read`` then ``decide``.
The state is the tuple ``s`` of :mod:`agents.compiled.layout`; a decision is ``(motion,
label)`` with labels indexing :data:`~agents.compiled.layout.LABELS`.
"""

from __future__ import annotations

from numba import njit

from agents.compiled import memory as mem
from agents.compiled import stigmergic_rules as stig
from agents.compiled.layout import (
    BOX_COL_MAX,
    BOX_COL_MIN,
    BOX_GREW,
    BOX_ROW_MAX,
    BOX_ROW_MIN,
    CARRYING,
    COL,
    ESCALATION,
    FIND_GOAL,
    FOLLOWING,
    FORAGE,
    H_GOAL_TARGET,
    H_HEAT_TARGET,
    H_SWEEP,
    H_WAYPOINT,
    HEADING,
    HEAT_IGNORE_UNTIL,
    HEAT_STEPS,
    HEAT_TARGET_C,
    HEAT_TARGET_R,
    L_ALIGN,
    L_DROP,
    L_FIND_GOAL,
    L_FOLLOW_WALLS,
    L_GRAB,
    L_LEAVE_B,
    L_LOOK,
    L_WANDER,
    LAP,
    LAP_START,
    LASER,
    LAST_MOTION,
    LOOK_TURNS,
    NONE,
    ORIGIN_C,
    ORIGIN_R,
    OTHERS_TRAIL,
    P_COLLECT_B,
    P_RECRUIT,
    P_RECRUIT_COOLDOWN,
    P_REPEATS,
    P_RESTART_SWEEP,
    P_SENSE,
    P_SHARED_LANES,
    P_WALL_WAIT,
    P_WATCHDOG,
    P_WINDOW,
    PERTURBING,
    PHASE,
    QUEUE_LABEL,
    QUEUE_LEN,
    RECRUIT_AFTER,
    ROW,
    S_COUNTS,
    S_GOAL_A_CELLS,
    S_GOAL_B_CELLS,
    S_GRID,
    S_INTS,
    S_KNOWN_B_CELLS,
    S_ORIGIN,
    S_PARAMS,
    S_RNG,
    S_WD_KEYS,
    S_WD_META,
    S_WD_SLOTS,
    S_WD_VISITS,
    STAGE,
    STEP,
    STEPS,
    SURFACE,
    SW_CURRENT_C,
    SW_CURRENT_R,
    SW_DONE,
    SW_NEXT_START,
    SW_ROWS,
    SWEEP_ROWS,
    WAITED,
    WAYPOINT_C,
    WAYPOINT_DEADLINE,
    WAYPOINT_R,
)
from agents.compiled.movement import (
    coin_side,
    go_to,
    nearest,
    progress,
    queued,
    return_to_goal,
    set_ignored,
    set_queue,
    wall_follow,
)
from agents.compiled.navigation import (
    surface,
    sweep_advance,
    sweep_next_lane,
    sweep_start,
)
from agents.compiled.thermal import detect_object
from agents.odometry import (
    DROP,
    FLOOR,
    FORWARD,
    GOAL_A,
    GOAL_B,
    GRAB,
    STAY,
    TURN_LEFT,
    TURN_RIGHT,
    TYPE_A,
    TYPE_B,
)
from stigmergy import draws


@njit(nogil=True, _nrt=False)
def on_grab(s, i: int) -> None:
    ints = s[S_INTS]
    ints[i, H_GOAL_TARGET] = 0
    ints[i, H_HEAT_TARGET] = 0
    ints[i, HEAT_STEPS] = 0
    mem.discard_cell(
        s[S_GRID],
        s[S_ORIGIN],
        s[S_KNOWN_B_CELLS],
        s[S_COUNTS],
        i,
        mem.KNOWN_B_CELLS,
        ints[i, ROW],
        ints[i, COL],
    )
    progress(s, i)
    ints[i, ESCALATION] = 0
    stig.on_grab(s, i)


@njit(nogil=True, _nrt=False)
def on_delivery(s, i: int) -> None:
    params, ints = s[S_PARAMS], s[S_INTS]
    ints[i, H_GOAL_TARGET] = 0
    progress(s, i)
    ints[i, ESCALATION] = 0
    ints[i, QUEUE_LEN] = 0
    if params[P_RESTART_SWEEP]:
        ints[i, H_SWEEP] = 0
    stig.on_delivery(s, i)


@njit(nogil=True, _nrt=False)
def grow_bbox(s, i: int) -> None:
    ints = s[S_INTS]
    row, col = ints[i, ROW], ints[i, COL]
    grew = False
    if row < ints[i, BOX_ROW_MIN]:
        ints[i, BOX_ROW_MIN], grew = row, True
    elif row > ints[i, BOX_ROW_MAX]:
        ints[i, BOX_ROW_MAX], grew = row, True
    if col < ints[i, BOX_COL_MIN]:
        ints[i, BOX_COL_MIN], grew = col, True
    elif col > ints[i, BOX_COL_MAX]:
        ints[i, BOX_COL_MAX], grew = col, True
    if grew:
        ints[i, BOX_GREW] = ints[i, STEPS]


@njit(nogil=True, _nrt=False)
def read_observation(s, i: int, laser, colour, heading, carrying, blocked, stage) -> None:
    """``_read``: take in this step's readings, once, before any rule runs."""
    params, ints, grid, origin, counts = (
        s[S_PARAMS], s[S_INTS], s[S_GRID], s[S_ORIGIN], s[S_COUNTS]
    )  # fmt: skip
    ints[i, STEPS] += 1
    last_motion = ints[i, LAST_MOTION]
    if last_motion == FORWARD and not blocked[i, 0]:
        ints[i, ROW] += STEP[ints[i, HEADING], 0]
        ints[i, COL] += STEP[ints[i, HEADING], 1]
        grow_bbox(s, i)
    facing = ints[i, HEADING] = heading[i, 0]
    reach = ints[i, LASER] = laser[i, 0]
    kind = ints[i, SURFACE] = surface(float(colour[i, 0]), float(colour[i, 1]))
    ints[i, CARRYING] = carrying[i, 0]
    ints[i, STAGE] = stage[i, 0]
    row, col = ints[i, ROW], ints[i, COL]
    if kind != FLOOR:
        if kind == GOAL_A:
            mem.add_cell(grid, origin, s[S_GOAL_A_CELLS], counts, i, mem.GOAL_A_CELLS, row, col)
        elif kind == GOAL_B:
            mem.add_cell(grid, origin, s[S_GOAL_B_CELLS], counts, i, mem.GOAL_B_CELLS, row, col)
        elif kind == TYPE_B:
            mem.add_cell(grid, origin, s[S_KNOWN_B_CELLS], counts, i, mem.KNOWN_B_CELLS, row, col)
    elif counts[i, mem.KNOWN_B_CELLS]:
        mem.discard_cell(grid, origin, s[S_KNOWN_B_CELLS], counts, i, mem.KNOWN_B_CELLS, row, col)
    if reach <= 2 and not facing & 1:
        mem.set_flag(
            grid, origin, i, row + (reach + 1) * STEP[facing, 0],
            col + (reach + 1) * STEP[facing, 1], mem.SOLID,
        )  # fmt: skip
    if (
        params[P_WATCHDOG]
        and (last_motion == FORWARD or last_motion == TURN_LEFT or last_motion == TURN_RIGHT)
        and mem.watchdog_visit(
            s[S_WD_KEYS],
            s[S_WD_VISITS],
            s[S_WD_SLOTS],
            s[S_WD_META],
            i,
            row,
            col,
            facing,
            params[P_REPEATS],
            params[P_WINDOW],
        )
    ):
        perturb(s, i)


@njit(nogil=True, _nrt=False)
def new_sweep(s, i: int) -> None:
    params, ints = s[S_PARAMS], s[S_INTS]
    if ints[i, H_SWEEP] and ints[i, SW_DONE]:
        ints[i, SWEEP_ROWS] = 1 - ints[i, SWEEP_ROWS]  # a full sweep: change orientation
    row, col = ints[i, ROW], ints[i, COL]
    row_min, row_max = ints[i, BOX_ROW_MIN], ints[i, BOX_ROW_MAX]
    col_min, col_max = ints[i, BOX_COL_MIN], ints[i, BOX_COL_MAX]
    corner_row = row_min if row - row_min <= row_max - row else row_max
    corner_col = col_min if col - col_min <= col_max - col else col_max
    rows, shared = ints[i, SWEEP_ROWS], params[P_SHARED_LANES]
    sweep_start(params, ints, i, corner_row, corner_col, rows, shared)
    ints[i, H_WAYPOINT] = 0


@njit(nogil=True, _nrt=False)
def wander(s, i: int, own, others):
    """``wander``: the S-shaped sweep from the nearest corner; ``own``, ``others``: the
    robot's (k, k) pheromone windows."""
    params, ints = s[S_PARAMS], s[S_INTS]
    for _ in range(64):
        if not ints[i, H_SWEEP] or ints[i, SW_DONE]:
            new_sweep(s, i)
        wp_row, wp_col = ints[i, SW_CURRENT_R], ints[i, SW_CURRENT_C]
        row, col, steps = ints[i, ROW], ints[i, COL], ints[i, STEPS]
        if not (
            ints[i, H_WAYPOINT] and ints[i, WAYPOINT_R] == wp_row and ints[i, WAYPOINT_C] == wp_col
        ):
            ints[i, H_WAYPOINT], ints[i, WAYPOINT_R], ints[i, WAYPOINT_C] = 1, wp_row, wp_col
            distance = abs(wp_row - row) + abs(wp_col - col)
            ints[i, WAYPOINT_DEADLINE] = steps + 3 * distance + 20
        if (
            (wp_row == row and wp_col == col)
            or mem.has_flag(s[S_GRID], s[S_ORIGIN], i, wp_row, wp_col, mem.SOLID)
            or steps > ints[i, WAYPOINT_DEADLINE]
        ):
            sweep_advance(params, ints, i)
            continue
        motion, label = go_to(s, i, wp_row, wp_col, L_WANDER)
        if motion != NONE:
            # covered_ahead(), never true for a robot that senses no pheromone
            if motion == FORWARD and params[P_SENSE] and stig.along_lane(ints, i):
                if stig.covered_ahead(s, i, own, others):
                    ints[i, SW_NEXT_START] = col if ints[i, SW_ROWS] else row  # end_lane_here
                    sweep_next_lane(params, ints, i)
                    continue
            return motion, label
        sweep_advance(params, ints, i)
    return wall_follow(s, i, L_WANDER)


@njit(nogil=True, _nrt=False)
def explore(s, i: int, own, others):
    """``explore``: follow a trail, look round at its end, be recruited, or wander; the
    reactive robot, which follows no trail and is never recruited, only wanders."""
    params, ints = s[S_PARAMS], s[S_INTS]
    if ints[i, FOLLOWING]:
        motion, label = stig.follow(s, i, own, others)
        if motion != NONE:
            return motion, label
    if ints[i, LOOK_TURNS]:
        ints[i, LOOK_TURNS] -= 1
        return TURN_LEFT, L_LOOK
    recruitable = params[P_RECRUIT] and ints[i, STEPS] >= ints[i, RECRUIT_AFTER]
    if recruitable and stig.trail_nearby(s, i, others):
        stig.start_trail(s, i, OTHERS_TRAIL)
        ints[i, RECRUIT_AFTER] = ints[i, STEPS] + params[P_RECRUIT_COOLDOWN]
        motion, label = stig.follow(s, i, own, others)
        if motion != NONE:
            return motion, label
    return wander(s, i, own, others)


@njit(nogil=True, _nrt=False)
def perturb(s, i: int) -> None:
    """``_perturb``: give up the current aim and make a random move out of the loop."""
    params, ints = s[S_PARAMS], s[S_INTS]
    steps = ints[i, STEPS]
    ints[i, ESCALATION] += 1
    if ints[i, H_HEAT_TARGET]:
        set_ignored(s, i, ints[i, HEAT_TARGET_R], ints[i, HEAT_TARGET_C], steps + 3000)
        ints[i, H_HEAT_TARGET] = 0
    ints[i, HEAT_IGNORE_UNTIL] = steps + 40
    if ints[i, CARRYING]:
        found, row, col = nearest(s, i, ints[i, CARRYING] - 1)
        if found:
            set_ignored(s, i, row, col, steps + 300)
    if ints[i, H_SWEEP] and not ints[i, SW_DONE]:
        sweep_advance(params, ints, i)
    side = coin_side(s, i)
    quarters = draws.integers(s[S_RNG][i], 1, 4)
    set_queue(s, i, 3 + 2 * min(ints[i, ESCALATION], 5), side, 2 * quarters)
    ints[i, PERTURBING] = 1


@njit(nogil=True, _nrt=False)
def start_foraging(s, i: int) -> None:
    ints = s[S_INTS]
    ints[i, PHASE] = FORAGE
    ints[i, QUEUE_LEN] = 0
    origin_row = ints[i, ORIGIN_R]
    # The first sweep runs parallel to the goal's wall.
    ints[i, SWEEP_ROWS] = origin_row == ints[i, BOX_ROW_MIN] or origin_row == ints[i, BOX_ROW_MAX]
    progress(s, i)


@njit(nogil=True, _nrt=False)
def lap_complete(ints, i: int) -> bool:
    steps = ints[i, STEPS]
    if steps - ints[i, LAP_START] < 8:
        return False
    if ints[i, ROW] == ints[i, ORIGIN_R] and ints[i, COL] == ints[i, ORIGIN_C]:
        return True
    perimeter = (
        2
        * (
            ints[i, BOX_ROW_MAX]
            - ints[i, BOX_ROW_MIN]
            + ints[i, BOX_COL_MAX]
            - ints[i, BOX_COL_MIN]
        )
        + 40
    )
    return steps - max(ints[i, BOX_GREW], ints[i, LAP_START]) > perimeter


@njit(nogil=True, _nrt=False)
def find_goal(s, i: int, thermal, own, others):
    params, ints = s[S_PARAMS], s[S_INTS]
    kind, carrying = ints[i, SURFACE], ints[i, CARRYING]
    if ints[i, PHASE] == FIND_GOAL and kind == GOAL_A:
        ints[i, ORIGIN_R], ints[i, ORIGIN_C] = ints[i, ROW], ints[i, COL]
        ints[i, PHASE] = LAP
        ints[i, LAP_START] = ints[i, STEPS]
    if carrying == 1 and kind == GOAL_A:
        progress(s, i)
        return DROP, L_DROP
    if not carrying and kind == TYPE_A:
        progress(s, i)
        return GRAB, L_GRAB
    if ints[i, PHASE] == LAP and lap_complete(ints, i):
        start_foraging(s, i)
        return forage(s, i, thermal, own, others)
    phase_label = L_FIND_GOAL if ints[i, PHASE] == FIND_GOAL else L_FOLLOW_WALLS
    motion, _ = queued(s, i)
    if motion != NONE:
        return motion, phase_label
    if ints[i, HEADING] & 1:
        return TURN_LEFT, L_ALIGN  # a diagonal start: back to a cardinal heading
    if ints[i, LASER] == 0:
        if ints[i, WAITED] < params[P_WALL_WAIT]:
            ints[i, WAITED] += 1
            return STAY, phase_label
        ints[i, WAITED] = 0
        set_queue(s, i, 0, TURN_LEFT, 1)
        ints[i, QUEUE_LABEL] = phase_label
        return TURN_LEFT, phase_label
    ints[i, WAITED] = 0
    return FORWARD, phase_label


@njit(nogil=True, _nrt=False)
def forage(s, i: int, thermal, own, others):
    """``decide`` once foraging: the behaviours in priority order."""
    params, ints = s[S_PARAMS], s[S_INTS]
    kind, carrying = ints[i, SURFACE], ints[i, CARRYING]
    b_target = params[P_COLLECT_B] != 0 and ints[i, STAGE] == 1
    goal_surface = GOAL_A if carrying == 1 else GOAL_B
    if carrying and kind == goal_surface and (carrying == 1 or b_target):
        on_delivery(s, i)
        return DROP, L_DROP
    if not carrying and (kind == TYPE_A or (kind == TYPE_B and b_target)):
        on_grab(s, i)
        return GRAB, L_GRAB
    motion, label = queued(s, i)
    if motion != NONE:
        return motion, label
    if carrying:
        return return_to_goal(s, i)
    motion, label = detect_object(s, i, b_target, thermal)
    if motion != NONE:
        return motion, label
    motion, label = explore(s, i, own, others)
    if kind == TYPE_B:
        return motion, L_LEAVE_B
    return motion, label


@njit(nogil=True, _nrt=False)
def decide(s, i: int, thermal, own, others):
    if s[S_INTS][i, PHASE] != FORAGE:
        return find_goal(s, i, thermal, own, others)
    return forage(s, i, thermal, own, others)
