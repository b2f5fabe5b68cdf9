"""The reactive robot's rules: one robot's decision, from its readings and its state.

:func:`decide` is a decision: :func:`read_observation` takes in the step's readings
once, before any rule runs, then the behaviours run in priority order (see
:mod:`agents.reactive` for the paper's rules in prose). Every rule takes the robot's
record ``robot`` (:data:`agents.rules.state.ROBOT`), the team's parameter record
``params``, the robot's :class:`~agents.rules.memory.Memory` ``m``, its readings
``sensed`` and its generator's state ``rng``; rules that reach a hook take the hooks
``h`` first (:class:`Hooks`).

## Hooks
Seven points of the decision call a hook instead of a fixed rule; :data:`HOOKS` holds
the reactive robot's, and :mod:`agents.rules.stigmergic` the pheromone robot's. Each
takes ``(h, robot, params, m, sensed, rng)`` (``deposit_level`` one more argument, the
motion):

* ``explore`` — nothing carried, nothing to grab, no heat to follow: ``(motion,
  label)``; by default :func:`wander`.
* ``covered_ahead`` — sweeping along a lane, before each forward move: True ends the
  lane here; by default False.
* ``column_rule_allowed`` — faint heat sensed and no cell hot enough to hold a resource:
  whether the column rule may steer; by default True.
* ``deposit_level`` — the deposit level sent with the motion; by default 0.
* ``shared_lanes`` — whether a new sweep lays its lanes from the low wall; by default
  False.
* ``on_grab``, ``on_delivery`` — the robot grabs a target, delivers its load, now; by
  default :func:`forget_on_grab` and :func:`forget_on_delivery` (a replacement calls
  them first).
"""

from __future__ import annotations

from agents.rules import memory as mem
from agents.rules import sweep
from agents.rules.compiler import Hooks, rule
from agents.rules.navigation import (
    coin_side,
    go_to,
    queued,
    set_queue,
    surface,
    wall_follow,
)
from agents.rules.state import (
    CORNER,
    DROP,
    FIND_GOAL,
    FLOOR,
    FORAGE,
    FORWARD,
    GOAL_A,
    GOAL_B,
    GRAB,
    L_ALIGN,
    L_DROP,
    L_FIND_GOAL,
    L_GRAB,
    L_LEAVE_B,
    L_LOOK,
    L_PERTURB,
    L_RANDOM_WALK,
    L_TO_GOAL,
    L_TO_SITE,
    L_WANDER,
    LAP,
    NONE,
    PHASE_LABELS,
    STAY,
    STEP,
    TURN_LEFT,
    TURN_RIGHT,
    TYPE_A,
    TYPE_B,
)
from agents.rules.thermal import detect_object
from stigmergy import draws
from stigmergy.constants import N_MOTIONS

# -- the decision --------------------------------------------------------------------


@rule
def decide(h, robot, params, m, sensed, rng):
    """One decision: ``(action id, behaviour label)``."""
    read_observation(robot, params, m, sensed, rng)
    motion, label = NONE, 0
    if robot.phase != FORAGE:
        motion, label = find_goal(h, robot, params, m, sensed, rng)
    if motion == NONE:  # foraging, or the search for the goal and the arena just ended
        motion, label = forage(h, robot, params, m, sensed, rng)
    robot.last_motion = motion
    return motion + N_MOTIONS * h.deposit_level(h, robot, params, m, sensed, rng, motion), label


@rule
def override(h, robot, params, m, sensed, rng, action: int) -> None:
    """A motion chosen by hand (the play window): read the step as a decision would and
    remember the motion, so that dead reckoning stays exact; the manoeuvre under way is
    dropped."""
    read_observation(robot, params, m, sensed, rng)
    robot.last_motion = action % N_MOTIONS
    robot.queue_len = 0


@rule(inline=True)
def read_observation(robot, params, m, sensed, rng) -> None:
    """Take in this step's readings: dead reckoning, what the cell shows, walls ahead,
    and the watchdog's count of the state reached."""
    robot.steps += 1
    last_motion = robot.last_motion
    # Dead reckoning is the odometry's: exact, or drifting with odometry_drift.
    row, col = sensed.odometry[0], sensed.odometry[1]
    if row != robot.row or col != robot.col:
        robot.row, robot.col = row, col
        grow_bbox(robot, params)
    facing = robot.heading = sensed.heading
    reach = robot.laser = sensed.laser
    kind = robot.surface = surface(float(sensed.colour[0]), float(sensed.colour[1]))
    robot.carrying = sensed.carrying
    robot.stage = sensed.stage
    row, col = robot.row, robot.col
    if kind != FLOOR:
        if kind == GOAL_A:
            mem.add_cell(m, mem.GOAL_A_CELLS, row, col)
        elif kind == GOAL_B:
            mem.add_cell(m, mem.GOAL_B_CELLS, row, col)
        elif kind == TYPE_B:
            mem.add_cell(m, mem.KNOWN_B_CELLS, row, col)
    elif mem.listed(m, mem.KNOWN_B_CELLS):
        mem.discard_cell(m, mem.KNOWN_B_CELLS, row, col)  # taken away by someone
    if reach <= 2 and (not facing & 1 or params.diagonal):
        mem.set_flag(
            m, row + (reach + 1) * STEP[facing, 0], col + (reach + 1) * STEP[facing, 1],
            mem.SOLID,
        )  # fmt: skip
    moving = last_motion == FORWARD or last_motion == TURN_LEFT or last_motion == TURN_RIGHT
    if (
        params.watchdog
        and moving
        and mem.watchdog_visit(
            m, row, col, facing, params.watchdog_repeats, params.watchdog_window
        )
    ):
        perturb(robot, params, m, rng)


@rule(inline=True)
def grow_bbox(robot, params) -> None:
    """Take the robot's new cell into its bounding box (and, foraging after a lap, into
    the known arena)."""
    row, col = robot.row, robot.col
    grew = False
    if row < robot.box_row_min:
        robot.box_row_min, grew = row, True
    elif row > robot.box_row_max:
        robot.box_row_max, grew = row, True
    if col < robot.box_col_min:
        robot.box_col_min, grew = col, True
    elif col > robot.box_col_max:
        robot.box_col_max, grew = col, True
    if grew:
        robot.box_grew = robot.steps
        if robot.phase == FORAGE and params.lap:
            bounds_from_box(robot)


@rule
def bounds_from_box(robot) -> None:
    robot.bound_row_min, robot.bound_row_max = robot.box_row_min, robot.box_row_max
    robot.bound_col_min, robot.bound_col_max = robot.box_col_min, robot.box_col_max


@rule
def forage(h, robot, params, m, sensed, rng):
    """The behaviours in priority order, once the robot knows the goal and the arena."""
    kind, carrying = robot.surface, robot.carrying
    b_target = params.collect_type_b and robot.stage == 1
    goal_surface = GOAL_A if carrying == 1 else GOAL_B
    if carrying and kind == goal_surface and (carrying == 1 or b_target):
        h.on_delivery(h, robot, params, m, sensed, rng)
        return DROP, L_DROP
    if not carrying and (kind == TYPE_A or (kind == TYPE_B and b_target)):
        h.on_grab(h, robot, params, m, sensed, rng)
        return GRAB, L_GRAB
    motion, label = queued(robot, rng, L_PERTURB)
    if motion != NONE:
        return motion, label
    if carrying:
        return return_to_goal(robot, params, m, rng)
    motion, label = detect_object(h, robot, params, m, sensed, rng, b_target)
    if motion != NONE:
        return motion, label
    if params.site_fidelity:
        motion, label = return_to_site(robot, params, rng)
        if motion != NONE:
            return motion, label
    motion, label = h.explore(h, robot, params, m, sensed, rng)
    if kind == TYPE_B:
        return motion, L_LEAVE_B  # detect_avoid: leave the type B where it lies
    return motion, label


@rule
def forget_on_grab(h, robot, params, m, sensed, rng) -> None:
    """The robot grabs a target: forget the heat target and goal cell it headed for."""
    robot.has_goal_target = False
    robot.has_heat_target = False
    robot.heat_steps = 0
    mem.discard_cell(m, mem.KNOWN_B_CELLS, robot.row, robot.col)
    mem.watchdog_progress(m)
    robot.escalation = 0
    if params.site_fidelity:
        robot.has_site, robot.site_row, robot.site_col = True, robot.row, robot.col
        robot.site_return, robot.site_look = False, 0


@rule
def forget_on_delivery(h, robot, params, m, sensed, rng) -> None:
    """The robot delivers its load: drop the goal cell and the manoeuvre under way, and
    (with ``restart_sweep``, as the paper's robot) the sweep; with ``site_fidelity``, head
    back to the cell of its last grab."""
    robot.has_goal_target = False
    mem.watchdog_progress(m)
    robot.escalation = 0
    robot.queue_len = 0
    if params.restart_sweep:
        robot.has_sweep = False
    if params.site_fidelity and robot.has_site:
        robot.site_return, robot.site_look = True, 0
        distance = abs(robot.site_row - robot.row) + abs(robot.site_col - robot.col)
        robot.site_deadline = robot.steps + 3 * distance + 20


@rule(inline=True)
def return_to_site(robot, params, rng):
    """Site fidelity: by dead reckoning back to the cell of its last grab, then a look
    round there (``site_look_turns`` 45° turns, the thermal rule watching); NONE when
    neither is under way. A site not reached by its deadline (an obstacle, a crowd) is
    given up without the look."""
    if robot.site_return:
        row, col = robot.site_row, robot.site_col
        arrived = robot.row == row and robot.col == col
        if not arrived and robot.steps <= robot.site_deadline:
            motion, label = go_to(robot, params, rng, row, col, L_TO_SITE)
            if motion != NONE:
                return motion, label
            arrived = True
        robot.site_return = False
        if arrived:
            robot.site_look = params.site_look_turns
    if robot.site_look:
        robot.site_look -= 1
        return TURN_LEFT, L_LOOK
    return NONE, 0


@rule(inline=True)
def return_to_goal(robot, params, m, rng):
    """move_to_goal: toward the goal cell of the load (the goal's (0, 0) with
    ``approach_origin``, else the nearest known one); following the walls while none
    is known."""
    steps = robot.steps
    row, col = robot.goal_target_row, robot.goal_target_col
    if not robot.has_goal_target or mem.is_ignored(m, row, col, steps):
        found, row, col = goal_cell(robot, params, m)
        robot.has_goal_target = found
        robot.goal_target_row, robot.goal_target_col = row, col
        if not found:
            return wall_follow(robot, L_FIND_GOAL)
    motion, label = go_to(robot, params, rng, row, col, L_TO_GOAL)
    if motion == NONE:  # on a remembered goal cell that does not read as one
        mem.set_ignored(m, row, col, steps + 500)
        return STAY, L_TO_GOAL
    return motion, label


@rule(inline=True)
def goal_cell(robot, params, m):
    """``(found, row, col)``: the goal's (0, 0) with ``approach_origin`` for a type A
    (while not ignored), else the nearest known cell of the load's goal."""
    if (
        params.approach_origin
        and robot.carrying == 1
        and robot.phase != FIND_GOAL
        and not mem.is_ignored(m, robot.origin_row, robot.origin_col, robot.steps)
    ):
        return True, robot.origin_row, robot.origin_col
    return mem.nearest(m, robot.carrying - 1, robot.row, robot.col, robot.steps)


# -- wander: the sweep -----------------------------------------------------------------


@rule
def wander(h, robot, params, m, sensed, rng):
    """The S-shaped sweep from the nearest corner (:mod:`agents.rules.sweep`), or with
    ``random_walk`` the correlated random walk."""
    if params.random_walk:
        return random_walk(robot, params, rng)
    for _ in range(64):
        if not robot.has_sweep or robot.sweep_done:
            new_sweep(h, robot, params, m, sensed, rng)
        wp_row, wp_col = robot.sweep_current_row, robot.sweep_current_col
        row, col, steps = robot.row, robot.col, robot.steps
        same = robot.waypoint_row == wp_row and robot.waypoint_col == wp_col
        if not (robot.has_waypoint and same):
            robot.has_waypoint, robot.waypoint_row, robot.waypoint_col = True, wp_row, wp_col
            distance = abs(wp_row - row) + abs(wp_col - col)
            robot.waypoint_deadline = steps + 3 * distance + 20
        if (
            (wp_row == row and wp_col == col)
            or mem.has_flag(m, wp_row, wp_col, mem.SOLID)
            or steps > robot.waypoint_deadline
        ):
            sweep.advance(robot, params)
            continue
        motion, label = go_to(robot, params, rng, wp_row, wp_col, L_WANDER)
        if motion != NONE:
            if (
                motion == FORWARD
                and along_lane(robot)
                and h.covered_ahead(h, robot, params, m, sensed, rng)
            ):
                sweep.end_lane_here(robot, params)
                continue
            return motion, label
        sweep.advance(robot, params)
    return wall_follow(robot, L_WANDER)


@rule(inline=True)
def random_walk(robot, params, rng):
    """A correlated random walk: on ahead with probability ``walk_persistence``, else (and
    whenever the way ahead is blocked) a 90° turn either way (45° with ``diagonal``)."""
    if robot.laser == 0 or draws.uniform(rng) >= params.walk_persistence:
        side = coin_side(rng)
        set_queue(robot, 0, side, params.heat_turn - 1, L_RANDOM_WALK)
        return side, L_RANDOM_WALK
    return FORWARD, L_RANDOM_WALK


@rule(inline=True)
def along_lane(robot) -> bool:
    """Whether the robot heads along its lane, past the lane's first waypoint."""
    if not sweep.past_first_waypoint(robot):
        return False
    facing = robot.heading
    return (facing == 2 or facing == 6) == robot.sweep_along_rows


@rule(inline=True)
def new_sweep(h, robot, params, m, sensed, rng) -> None:
    """A sweep from the nearest corner; after a complete one, the other orientation."""
    if robot.has_sweep and robot.sweep_done:
        robot.sweep_rows = not robot.sweep_rows
    corner_row, corner_col = sweep.nearest_corner(robot)
    shared = h.shared_lanes(h, robot, params, m, sensed, rng)
    sweep.start(robot, params, corner_row, corner_col, robot.sweep_rows, shared)
    robot.has_waypoint = False


# -- the watchdog's way out --------------------------------------------------------------


@rule(inline=True)
def perturb(robot, params, m, rng) -> None:
    """A loop: give up the current aim (ignoring it for a while) and make a random move
    out, longer at each successive detection."""
    steps = robot.steps
    robot.escalation += 1
    if robot.has_heat_target:
        mem.set_ignored(m, robot.heat_target_row, robot.heat_target_col, steps + 3000)
        robot.has_heat_target = False
    robot.heat_ignore_until = steps + 40
    robot.site_return = False
    if robot.carrying:
        found, row, col = mem.nearest(m, robot.carrying - 1, robot.row, robot.col, steps)
        if found:
            mem.set_ignored(m, row, col, steps + 300)
    if robot.has_sweep and not robot.sweep_done:
        sweep.advance(robot, params)
    side = coin_side(rng)
    quarters = draws.integers(rng, 1, 4)
    set_queue(robot, 3 + 2 * min(robot.escalation, 5), side, 2 * quarters, robot.queue_label)
    robot.perturbing = True


# -- find_goal, the lap of the walls, the corner search ------------------------------------


@rule
def find_goal(h, robot, params, m, sensed, rng):
    """find_goal: along the walls (turning left when blocked) until the colour sensors see
    goal A; then the lap of the walls back to it (or, without the lap, on to the corner
    ahead), grabbing type A met on the way and dropping it on the goal. NONE once the
    robot knows the goal and the arena: it forages from this step on."""
    kind, carrying = robot.surface, robot.carrying
    if robot.phase == FIND_GOAL and kind == GOAL_A:
        robot.origin_row, robot.origin_col = robot.row, robot.col
        robot.phase = LAP
        robot.lap_start = robot.steps
        if not params.lap:
            start_corner_search(robot)
    if carrying == 1 and kind == GOAL_A:
        mem.watchdog_progress(m)
        return DROP, L_DROP
    if not carrying and kind == TYPE_A:
        mem.watchdog_progress(m)
        return GRAB, L_GRAB
    if (robot.phase == LAP and lap_complete(robot)) or (
        robot.phase == CORNER and corner_located(robot, params)
    ):
        start_foraging(robot, params, m)
        return NONE, 0
    phase_label = PHASE_LABELS[robot.phase]
    motion, _ = queued(robot, rng, L_PERTURB)
    if motion != NONE:
        return motion, phase_label
    if robot.heading & 1:
        return TURN_LEFT, L_ALIGN  # a diagonal start: back to a cardinal heading
    if robot.laser == 0:
        if robot.waited < params.wall_wait:
            robot.waited += 1
            return STAY, phase_label
        robot.waited = 0
        if robot.phase == CORNER:
            wall_ahead(robot)
        set_queue(robot, 0, TURN_LEFT, 1, phase_label)
        return TURN_LEFT, phase_label
    robot.waited = 0
    return FORWARD, phase_label


@rule(inline=True)
def lap_complete(robot) -> bool:
    """Back at the goal's (0, 0) (or the lap has run a perimeter past the box's growth)."""
    steps = robot.steps
    if steps - robot.lap_start < 8:
        return False
    if robot.row == robot.origin_row and robot.col == robot.origin_col:
        return True
    perimeter = 2 * (
        robot.box_row_max - robot.box_row_min + robot.box_col_max - robot.box_col_min
    ) + 40
    return steps - max(robot.box_grew, robot.lap_start) > perimeter


@rule(inline=True)
def start_foraging(robot, params, m) -> None:
    """The arena is known: the box of the lap, or the a-priori size from the walls met;
    the first sweep runs parallel to the goal's wall."""
    robot.phase = FORAGE
    robot.queue_len = 0
    if params.lap:
        bounds_from_box(robot)
    else:
        arena_bounds(robot, params)
    origin_row = robot.origin_row
    robot.sweep_rows = origin_row == robot.bound_row_min or origin_row == robot.bound_row_max
    mem.watchdog_progress(m)


@rule(inline=True)
def start_corner_search(robot) -> None:
    """On the goal, without the lap: on along the goal's wall to the corner ahead.

    Goal cells lie on the arena's border row and obstacles keep a free cell to the
    walls, so a laser reading of 0 along that row can only be the corner's wall. A
    robot that finds the goal facing a wall knows the goal's wall already.
    """
    robot.phase = CORNER
    for k in range(4):
        robot.wall_known[k] = 0
    robot.side_check = -1
    if robot.laser == 0 and not robot.heading & 1:
        record_wall(robot, robot.heading)


@rule
def record_wall(robot, heading: int) -> None:
    """The arena's last cells toward cardinal ``heading`` lie on the robot's row or column."""
    robot.wall_known[heading // 2] = 1
    robot.wall_at[heading // 2] = robot.row if heading == 0 or heading == 4 else robot.col


@rule(inline=True)
def wall_ahead(robot) -> None:
    """A wall ahead while locating the corner: the first one seen from along the goal's
    wall leaves the goal's side open, which the left turn then shows."""
    if robot.heading & 1:
        return
    if not (robot.wall_known[0] or robot.wall_known[1] or robot.wall_known[2]
            or robot.wall_known[3]):  # fmt: skip
        robot.side_check = robot.heading
    record_wall(robot, robot.heading)


@rule(inline=True)
def corner_located(robot, params) -> bool:
    """Whether two perpendicular walls are known (or the search has run too long)."""
    check = robot.side_check
    if check >= 0 and robot.queue_len == 0 and robot.heading == (check - 2) % 8:
        # After the left turn at the corner: a wall straight ahead now was on the
        # left; an open view means the goal's wall was on the right.
        record_wall(robot, (check - 2) % 8 if robot.laser == 0 else (check + 2) % 8)
        robot.side_check = -1
    north_south = robot.wall_known[0] or robot.wall_known[2]
    east_west = robot.wall_known[1] or robot.wall_known[3]
    if north_south and east_west:
        return True
    return robot.steps - robot.lap_start > 2 * (params.arena_rows + params.arena_cols) + 40


@rule(inline=True)
def arena_bounds(robot, params) -> None:
    """The arena in the odometry frame from the walls met and its a-priori size; the
    visited cells' bounding box along an axis no wall has fixed."""
    rows, cols = params.arena_rows, params.arena_cols
    robot.bound_row_min, robot.bound_row_max = robot.box_row_min, robot.box_row_max
    robot.bound_col_min, robot.bound_col_max = robot.box_col_min, robot.box_col_max
    known, at = robot.wall_known, robot.wall_at
    if known[0]:
        robot.bound_row_min, robot.bound_row_max = at[0], at[0] + rows - 1
    elif known[2]:
        robot.bound_row_min, robot.bound_row_max = at[2] - rows + 1, at[2]
    if known[3]:
        robot.bound_col_min, robot.bound_col_max = at[3], at[3] + cols - 1
    elif known[1]:
        robot.bound_col_min, robot.bound_col_max = at[1] - cols + 1, at[1]


# -- the reactive robot's hooks -----------------------------------------------------------


@rule
def never(h, robot, params, m, sensed, rng) -> bool:
    return False


@rule
def always(h, robot, params, m, sensed, rng) -> bool:
    return True


@rule
def no_deposit(h, robot, params, m, sensed, rng, motion: int) -> int:
    return 0


#: The reactive robot's hooks.
HOOKS = Hooks(
    explore=wander,
    covered_ahead=never,
    column_rule_allowed=always,
    deposit_level=no_deposit,
    shared_lanes=never,
    on_grab=forget_on_grab,
    on_delivery=forget_on_delivery,
)

__all__ = ["HOOKS", "decide", "override"]
