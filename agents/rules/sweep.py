"""The wander behaviour's plan: an S-shaped sweep (boustrophedon) of the known arena.

A sweep starts at a corner of the arena as the robot knows it (``robot.bound_*``: the
bounding box of the cells it has visited, first of all on its lap along the walls, or
the arena's a-priori size from the walls it met). Lanes run parallel to one pair of
walls, ``spacing`` cells apart, the first and last ``half_width`` cells from the walls,
so that each lane's thermal sweep covers ``half_width`` cells to either side. Each lane
is a list of waypoints ``waypoint_step`` cells apart, traversed in alternating
directions; the robot navigates from waypoint to waypoint, skirting obstacles by
obstacle avoidance and skipping a waypoint known to be solid.

Lanes are laid from the starting wall, so sweeps from opposite corners use different
lanes unless the extent fits the spacing; ``shared`` lays them from the low wall
(north, west) whichever corner the sweep starts from, so that every sweep of one
orientation runs along the same lanes and a lane swept once can be recognised by the
marks along it.

The lanes and each lane's waypoints are arithmetic progressions, computed where
needed rather than stored: lane ``k`` lies ``min(first + k · spacing, extent −
half_width)`` cells from the starting wall, waypoint ``j`` of a lane is ``start ± j ·
step`` and the last is the lane's end.
"""

from __future__ import annotations

from agents.rules.compiler import rule


@rule
def locate(robot, params) -> None:
    """Set ``sweep_current_*`` to the current waypoint's cell."""
    index, lane = robot.sweep_index, robot.sweep_lane
    if index == robot.sweep_waypoints - 1:
        along = robot.sweep_wp_end
    else:
        along = robot.sweep_wp_start + robot.sweep_wp_sign * params.waypoint_step * index
    if robot.sweep_reversed:
        lane = robot.sweep_lanes - 1 - lane
    offset = robot.sweep_lane_first
    if lane > 0:  # each lane ``spacing`` past the last, the last one short
        offset = min(offset + lane * params.spacing, robot.sweep_lane_last)
    lateral = robot.sweep_lane_start + robot.sweep_lane_sign * offset
    if robot.sweep_along_rows:
        robot.sweep_current_row, robot.sweep_current_col = lateral, along
    else:
        robot.sweep_current_row, robot.sweep_current_col = along, lateral


@rule
def next_lane(robot, params) -> None:
    """On to the next lane, from ``sweep_next_start`` to its far end; done after the last."""
    robot.sweep_lane += 1
    if robot.sweep_lane >= robot.sweep_lanes:
        robot.sweep_done = True
        robot.sweep_lane = robot.sweep_lanes - 1
        robot.sweep_index = robot.sweep_waypoints - 1
        locate(robot, params)
        return
    low, high = robot.sweep_along_low, robot.sweep_along_high
    start = robot.sweep_next_start
    end = high if high - start >= start - low else low
    step = params.waypoint_step
    # range(start, end, ±step), then end
    robot.sweep_wp_start, robot.sweep_wp_end = start, end
    robot.sweep_wp_sign = 1 if end >= start else -1
    robot.sweep_waypoints = (abs(end - start) + step - 1) // step + 1
    robot.sweep_index = 0
    locate(robot, params)


@rule(inline=True)
def start(robot, params, corner_row: int, corner_col: int, rows: bool, shared: bool) -> None:
    """A new sweep of the known arena from the corner ``(corner_row, corner_col)``, lanes
    along rows if ``rows``, laid from the low wall if ``shared``."""
    robot.has_sweep, robot.sweep_along_rows, robot.sweep_done = True, rows, False
    if rows:
        low, high, first_wall = robot.bound_row_min, robot.bound_row_max, corner_row
        robot.sweep_along_low, robot.sweep_along_high = robot.bound_col_min, robot.bound_col_max
        along_start = corner_col
    else:
        low, high, first_wall = robot.bound_col_min, robot.bound_col_max, corner_col
        robot.sweep_along_low, robot.sweep_along_high = robot.bound_row_min, robot.bound_row_max
        along_start = corner_row
    extent, half_width, spacing = high - low, params.half_width, params.spacing
    first = min(half_width, extent)
    lanes, offset = 1, first
    while offset + half_width < extent:
        following = min(offset + spacing, extent - half_width)
        if following <= offset:
            break
        offset = following
        lanes += 1
    sign = 1 if first_wall == low else -1
    reversed_lanes = shared and sign < 0  # the lanes from the low wall, in reverse
    robot.sweep_reversed = reversed_lanes
    if reversed_lanes:
        first_wall, sign = low, 1
    robot.sweep_lane_start, robot.sweep_lane_sign = first_wall, sign
    robot.sweep_lane_first, robot.sweep_lane_last = first, extent - half_width
    robot.sweep_lanes, robot.sweep_lane = lanes, -1
    robot.sweep_waypoints, robot.sweep_next_start = 0, along_start
    next_lane(robot, params)


@rule
def advance(robot, params) -> None:
    """On to the next waypoint (the next lane after the last one)."""
    robot.sweep_index += 1
    if robot.sweep_index >= robot.sweep_waypoints:
        robot.sweep_next_start = robot.sweep_wp_end
        next_lane(robot, params)
    else:
        locate(robot, params)


@rule(inline=True)
def end_lane_here(robot, params) -> None:
    """Finish the current lane where the robot stands (the ground ahead is covered)."""
    robot.sweep_next_start = robot.col if robot.sweep_along_rows else robot.row
    next_lane(robot, params)


@rule(inline=True)
def past_first_waypoint(robot) -> bool:
    """Whether the robot has left the current lane's first waypoint behind."""
    return robot.has_sweep and robot.sweep_index > 0


@rule(inline=True)
def nearest_corner(robot):
    """The corner of the known arena nearest the robot (the low one on a tie)."""
    row, col = robot.row, robot.col
    if row - robot.bound_row_min <= robot.bound_row_max - row:
        corner_row = robot.bound_row_min
    else:
        corner_row = robot.bound_row_max
    if col - robot.bound_col_min <= robot.bound_col_max - col:
        corner_col = robot.bound_col_min
    else:
        corner_col = robot.bound_col_max
    return corner_row, corner_col
