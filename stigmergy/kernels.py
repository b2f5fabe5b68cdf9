"""Compiled kernels of the per-step hot path (numba, cached on disk).

Each kernel computes exactly what its numpy reference computes — the motions of
:mod:`stigmergy.dynamics`, the physics of :class:`stigmergy.pheromone.PheromonePhysics`
and the sensors of :mod:`stigmergy.sensors` — in one pass over robots and cells,
writing into arrays it is given. Tests run whole episodes on both engines and hold
them equal. Random draws stay outside the kernels, in the same order as the
reference, so both engines consume the episode's streams identically.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from stigmergy.constants import HEADINGS, N_HEADINGS, Motion
from stigmergy.counters import Counter

_FORWARD = HEADINGS
_STAY, _MOVE, _LEFT, _RIGHT, _GRAB, _DROP = (int(m) for m in Motion)
# Counter columns, as in stigmergy.types.COUNTERS.
_MOVES, _TURNS, _BLOCKED, _GRABS, _DROPS, _DELIVERIES_A = 0, 1, 2, 3, 4, 5
_ON_FLOOR, _CARRIED, _DELIVERED = 0, 1, 2
NEEDS_PRIORITY = -1


@njit(cache=True, nogil=True)
def step_robots(
    solid, goal, floor, occupancy, resource_type, resource_status,
    robot_pos, robot_heading, robot_load, counters, blocked,
    motion, priority, type_b_target, rewards, claim, floor_events,
):  # fmt: skip
    """Turn, move, grab and drop for every robot; see :mod:`stigmergy.dynamics`.

    Args:
        priority: (n,) int64 tie-break ranks, or an empty array when none was
            drawn; if two robots aim at one cell and ``priority`` is empty, the
            kernel changes nothing and returns NEEDS_PRIORITY.
        rewards: (n,) float32 output, +1 per delivery.
        claim: (H·W,) int64 scratch, all -1 on entry and on return.
        floor_events: (n,) int64 output: -1 where robot ``i`` took a resource off the
            floor at its cell, +1 where it left one there, 0 otherwise.

    Returns:
        NEEDS_PRIORITY, or ``2 · deliveries + floor_changed``: the number of targets
        delivered, and 1 if a resource left or reached the floor.
    """
    n = robot_pos.shape[0]
    width = solid.shape[1]
    target = np.empty(n, dtype=np.int64)  # flat cell a robot moves into, -1 if it does not
    heading = np.empty(n, dtype=np.int64)
    conflict = False
    for i in range(n):
        h = robot_heading[i]
        if motion[i] == _RIGHT:
            h = (h + 1) % N_HEADINGS
        elif motion[i] == _LEFT:
            h = (h - 1) % N_HEADINGS
        heading[i] = h
        target[i] = -1
        if motion[i] == _MOVE:
            r = robot_pos[i, 0] + _FORWARD[h, 0]
            c = robot_pos[i, 1] + _FORWARD[h, 1]
            if not solid[r, c] and occupancy[r, c] < 0:
                t = r * width + c
                target[i] = t
                conflict |= claim[t] >= 0
                claim[t] = i
    if conflict and priority.shape[0] == 0:
        for i in range(n):
            if target[i] >= 0:
                claim[target[i]] = -1
        return NEEDS_PRIORITY
    if conflict:
        # Robots aiming at one cell: the highest priority wins, the others are blocked.
        for i in range(n):
            if target[i] >= 0:
                claim[target[i]] = -1
        for i in range(n):
            t = target[i]
            if t < 0:
                continue
            other = claim[t]
            if other < 0:
                claim[t] = i
            elif priority[i] > priority[other]:
                target[other] = -1
                claim[t] = i
            else:
                target[i] = -1
    for i in range(n):
        if target[i] >= 0:
            claim[target[i]] = -1

    for i in range(n):
        if heading[i] != robot_heading[i]:
            counters[i, _TURNS] += 1
            robot_heading[i] = heading[i]
        moving = target[i] >= 0
        blocked[i] = motion[i] == _MOVE and not moving
        if blocked[i]:
            counters[i, _BLOCKED] += 1
        if moving:
            occupancy[robot_pos[i, 0], robot_pos[i, 1]] = -1
    for i in range(n):
        if target[i] >= 0:
            r, c = target[i] // width, target[i] % width
            robot_pos[i, 0] = r
            robot_pos[i, 1] = c
            occupancy[r, c] = i
            counters[i, _MOVES] += 1

    floor_changed = 0
    deliveries = 0
    for i in range(n):
        rewards[i] = 0.0
        floor_events[i] = 0
        r, c = robot_pos[i, 0], robot_pos[i, 1]
        if motion[i] == _GRAB and robot_load[i] < 0 and floor[r, c] >= 0:
            k = floor[r, c]
            robot_load[i] = k
            resource_status[k] = _CARRIED
            floor[r, c] = -1
            counters[i, _GRABS] += 1
            floor_events[i] = -1
            floor_changed = 1
        elif motion[i] == _DROP and robot_load[i] >= 0:
            k = robot_load[i]
            kind = resource_type[k]
            is_target = kind == 1 or (kind == 2 and type_b_target)
            if is_target and goal[r, c] == kind:
                resource_status[k] = _DELIVERED
                counters[i, _DELIVERIES_A + kind - 1] += 1
                rewards[i] = 1.0
                deliveries += 1
            elif floor[r, c] < 0:
                resource_status[k] = _ON_FLOOR
                floor[r, c] = k
                floor_events[i] = 1
                floor_changed = 1
            else:
                continue  # a resource already lies here: the drop does nothing
            robot_load[i] = -1
            counters[i, _DROPS] += 1
    return 2 * deliveries + floor_changed


@njit(cache=True, nogil=True, inline="always")
def _diffuse_row(above, here, below, w_keep, w_share, floor, row):
    """One interior row of the physics: ``row[1:-1]`` from the rows around it."""
    zero = row.dtype.type(0.0)
    # Same order of additions as the numpy path, so both give the same floats.
    for j in range(row.shape[0] - 2):
        around = (
            above[j] + above[j + 1] + above[j + 2]
            + here[j] + here[j + 2]
            + below[j] + below[j + 1] + below[j + 2]
        )  # fmt: skip
        value = w_keep[j] * here[j + 1] + w_share[j] * around
        row[j + 1] = value if value >= floor else zero


@njit(cache=True, nogil=True)
def deposit_and_diffuse(
    fields, out, robot_pos, deposit_level, deposit_unit, keep, share, floor, total
):  # fmt: skip
    """Deposit ``level[i] · unit`` into field ``i`` at robot ``i``'s cell, then write
    one physics step of every field into ``out``.

    ``out`` is either a second stack of the same shape (border already 0), which
    lets the stencil read and write whole rows straight away, or an empty
    ``(0, 0, 0)`` array, and then the step is done in place with copies of two rows
    at a time, for stacks too large to keep twice. ``keep`` and ``share`` are the
    interior weights of :class:`~stigmergy.pheromone.PheromonePhysics` (evaporation
    folded in). When ``total`` has the shape of a field it receives, in float64, the
    sum of all fields after the step (fields added in order), which the sensors of a
    large team read instead of every field.
    """
    for i in range(robot_pos.shape[0]):
        if deposit_level[i]:
            amount = np.float32(deposit_level[i] * deposit_unit)
            fields[i, robot_pos[i, 0], robot_pos[i, 1]] += amount
    n, height, width = fields.shape
    summing = total.shape[0] == height and total.shape[1] == width
    if summing:
        total[:] = 0.0
    if out.shape[0] == 0:
        _diffuse_in_place(fields, keep, share, floor)
    else:
        for k in range(n):
            old, new = fields[k], out[k]
            for i in range(1, height - 1):
                _diffuse_row(
                    old[i - 1], old[i], old[i + 1], keep[i - 1], share[i - 1], floor, new[i]
                )
        fields = out
    if summing:
        for k in range(n):
            field = fields[k]
            for i in range(1, height - 1):
                sums, row = total[i], field[i]
                for j in range(1, width - 1):
                    sums[j] += row[j]


@njit(cache=True, nogil=True)
def _diffuse_in_place(fields, keep, share, floor):
    """The physics step written over its own input, keeping two rows as they were."""
    width = fields.shape[2]
    above = np.empty(width, dtype=fields.dtype)
    here = np.empty(width, dtype=fields.dtype)
    for k in range(fields.shape[0]):
        field = fields[k]
        above[:] = field[0]
        for i in range(1, fields.shape[1] - 1):
            here[:] = field[i]
            _diffuse_row(above, here, field[i + 1], keep[i - 1], share[i - 1], floor, field[i])
            above[:] = here


@njit(cache=True, nogil=True)
def read_sensors(
    solid, occupancy, floor, goal, resource_type, heat, fields,
    robot_pos, robot_heading, robot_load, blocked,
    laser_offsets, thermal_offsets, thermal_sight, window_offsets,
    colour_signatures, colour_noise, thermal_noise, total,
    laser_out, colour_out, thermal_out, heading_out, carrying_out, blocked_out,
    own_out, others_out,
):  # fmt: skip
    """Every sensor of every robot; see :mod:`stigmergy.sensors`.

    Offsets are the egocentric tables of :func:`stigmergy.sensors.egocentric_offsets`
    (per heading). The noise is drawn by the caller, in the reference's order:
    ``colour_noise`` (n, 2) is added to the colour readings, ``thermal_noise``
    (n, 9) multiplies the heat (an empty array: no thermal noise). ``total`` is
    the float64 sum of all fields, or a (1, 1) array to sum per window. Outputs are
    written in place, one row per robot: laser, heading, carrying and blocked
    (n, 1); colour (n, 2); thermal (n, 9); own and others (n, k²).
    """
    n = robot_pos.shape[0]
    height, width = solid.shape
    n_fields = fields.shape[0]
    noisy_heat = thermal_noise.shape[0] > 0
    # A large team reads the sum of all fields (from the physics step) minus its own.
    use_total = total.shape[0] == height and total.shape[1] == width
    full_scale = colour_signatures.max()
    for i in range(n):
        r0, c0, h = robot_pos[i, 0], robot_pos[i, 1], robot_heading[i]
        heading_out[i, 0] = h
        load = robot_load[i]
        carrying_out[i, 0] = resource_type[load] if load >= 0 else 0
        blocked_out[i, 0] = 1 if blocked[i] else 0
        # Laser: free cells ahead before the first solid cell or robot.
        reach = laser_offsets.shape[1]
        distance = reach
        for d in range(reach):
            r = min(max(r0 + laser_offsets[h, d, 0], 0), height - 1)
            c = min(max(c0 + laser_offsets[h, d, 1], 0), width - 1)
            if solid[r, c] or occupancy[r, c] >= 0:
                distance = d
                break
        laser_out[i, 0] = distance
        # Colour: a resource on the cell hides the goal under it.
        lying = floor[r0, c0]
        if lying >= 0:
            surface = resource_type[lying]
        elif goal[r0, c0] > 0:
            surface = goal[r0, c0] + 2
        else:
            surface = 0
        for channel in range(2):
            value = colour_signatures[surface, channel] + colour_noise[i, channel]
            colour_out[i, channel] = min(max(value, 0.0), full_scale)
        # Thermal: heat of the cells ahead that the robot can see.
        for cell in range(thermal_offsets.shape[1]):
            hidden = False
            for s in range(thermal_sight.shape[2]):
                r = min(max(r0 + thermal_sight[h, cell, s, 0], 0), height - 1)
                c = min(max(c0 + thermal_sight[h, cell, s, 1], 0), width - 1)
                if solid[r, c]:
                    hidden = True
                    break
            r = min(max(r0 + thermal_offsets[h, cell, 0], 0), height - 1)
            c = min(max(c0 + thermal_offsets[h, cell, 1], 0), width - 1)
            value = 0.0 if hidden else heat[r, c]
            if noisy_heat:
                value = value * thermal_noise[i, cell]
            thermal_out[i, cell] = value
        # Pheromone: own field and the sum of the others in the window.
        for cell in range(window_offsets.shape[1]):
            r = min(max(r0 + window_offsets[h, cell, 0], 0), height - 1)
            c = min(max(c0 + window_offsets[h, cell, 1], 0), width - 1)
            own = fields[i, r, c]
            if use_total:
                others = max(total[r, c] - own, 0.0)
            else:
                others = 0.0
                for f in range(n_fields):
                    if f != i:
                        others += fields[f, r, c]
            own_out[i, cell] = own
            others_out[i, cell] = others


_BLOCKED_BY_ROBOT, _BLOCKED_BY_WALL = int(Counter.BLOCKED_BY_ROBOT), int(Counter.BLOCKED_BY_WALL)
_WAITS, _LASER_ON_ROBOT = int(Counter.WAITS), int(Counter.LASER_ON_ROBOT)
_NEAR_GOAL = int(Counter.NEAR_GOAL)


@njit(cache=True, nogil=True)
def count_interference(
    solid, occupancy, robot_pos, robot_heading, blocked, motion, near_goal, laser_offsets,
    counters,
):  # fmt: skip
    """This step's interference counts; see :func:`stigmergy.dynamics.count_interference`.

    Args:
        near_goal: (H, W) bool — cells within the crowding radius of a goal cell.
        laser_offsets: (8, laser_range, 2) int64 — :func:`stigmergy.sensors.laser_offsets`.
        counters: (n, N_COUNTERS) int64, incremented in place.
    """
    height, width = solid.shape
    for i in range(robot_pos.shape[0]):
        r, c, h = robot_pos[i, 0], robot_pos[i, 1], robot_heading[i]
        if blocked[i]:
            if solid[r + _FORWARD[h, 0], c + _FORWARD[h, 1]]:
                counters[i, _BLOCKED_BY_WALL] += 1
            else:
                counters[i, _BLOCKED_BY_ROBOT] += 1
        if motion[i] == _STAY:
            counters[i, _WAITS] += 1
        for k in range(laser_offsets.shape[1]):
            rr = min(max(r + laser_offsets[h, k, 0], 0), height - 1)
            cc = min(max(c + laser_offsets[h, k, 1], 0), width - 1)
            if solid[rr, cc]:
                break
            if occupancy[rr, cc] >= 0:
                counters[i, _LASER_ON_ROBOT] += 1
                break
        if near_goal[r, c]:
            counters[i, _NEAR_GOAL] += 1
