"""Compiled kernels of the per-step hot path (numba, cached on disk).

Each kernel computes exactly what its numpy reference computes — the motions of
:mod:`stigmergy.dynamics`, the physics of :class:`stigmergy.pheromone.PheromonePhysics`
and the sensors of :mod:`stigmergy.sensors` — in one pass over robots and cells,
writing into arrays it is given. Tests run whole episodes on both engines and hold
them equal. Random draws stay outside the kernels, in the same order as the
reference, so both engines consume the episode's streams identically.

The kernels work on the world's arrays as one :class:`WorldArrays`, built once per
world from the same array objects as its :class:`~stigmergy.types.WorldState`;
:mod:`stigmergy.stepping` orchestrates them into a step. The two kernels
:func:`step_robots` and :func:`read_sensors` take their named
tuples flattened into trailing ``*arrays`` and rebuild them on entry: numba types
plain array arguments in C, but a named tuple argument in Python, which costs
several microseconds per call — more than a one-robot step's motions.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from stigmergy.constants import HEADINGS, N_HEADINGS, Item, Motion, ResourceStatus, Surface
from stigmergy.counters import Counter

_FORWARD = HEADINGS
_MOVE, _LEFT, _RIGHT = int(Motion.FORWARD), int(Motion.TURN_LEFT), int(Motion.TURN_RIGHT)
_GRAB, _DROP = int(Motion.GRAB), int(Motion.DROP)
_MOVES, _TURNS, _BLOCKED = int(Counter.MOVES), int(Counter.TURNS), int(Counter.BLOCKED_MOVES)
_GRABS, _DROPS, _DELIVERIES_A = int(Counter.GRABS), int(Counter.DROPS), int(Counter.DELIVERIES_A)
_ON_FLOOR, _CARRIED = int(ResourceStatus.ON_FLOOR), int(ResourceStatus.CARRIED)
_DELIVERED = int(ResourceStatus.DELIVERED)
_TYPE_A, _TYPE_B = int(Item.TYPE_A), int(Item.TYPE_B)
_FLOOR, _GOAL_A = int(Surface.FLOOR), int(Surface.GOAL_A)


class WorldArrays(NamedTuple):
    """The arrays of a :class:`~stigmergy.types.WorldState` that the kernels read and
    write in place (same objects, same shapes and dtypes)."""

    solid: np.ndarray  # (H, W) bool
    goal: np.ndarray  # (H, W) int8
    resource_at: np.ndarray  # (H, W) int64
    occupancy: np.ndarray  # (H, W) int64
    resource_type: np.ndarray  # (N,) int8
    resource_status: np.ndarray  # (N,) int8
    robot_pos: np.ndarray  # (n, 2) int64
    robot_heading: np.ndarray  # (n,) int64
    robot_load: np.ndarray  # (n,) int64
    counters: np.ndarray  # (n, N_COUNTERS) int64
    blocked: np.ndarray  # (n,) bool
    heat: np.ndarray  # (H, W) float64
    odometry: np.ndarray  # (n, 2) int64
    works_for: np.ndarray  # (n,) int64


class StepBuffers(NamedTuple):
    """Scratch and output arrays of :func:`step_robots`, kept across steps."""

    claim: np.ndarray  # (H·W,) int64, all -1 between calls
    floor_events: np.ndarray  # (n,) int64: -1 took a resource off the floor, +1 left one
    target: np.ndarray  # (n,) int64: flat cell a robot moves into, -1 if it does not
    heading: np.ndarray  # (n,) int64: heading after this step's turn
    delivered: np.ndarray  # (n,) int64: item type a robot delivered this step, 0 if none


class SensorTables(NamedTuple):
    """Egocentric offset tables of :mod:`stigmergy.sensors`, per heading."""

    laser: np.ndarray  # (8, laser_range, 2)
    thermal: np.ndarray  # (8, 9, 2)
    thermal_sight: np.ndarray  # (8, 9, S, 2)
    window: np.ndarray  # (8, k², 2)
    colour_signatures: np.ndarray  # (5, 2) float32


class SensorReadings(NamedTuple):
    """Outputs of :func:`read_sensors`, one row per robot, written in place; shaped
    as the observation's values (C-contiguous)."""

    laser: np.ndarray  # (n, 1) int64
    colour: np.ndarray  # (n, 2) float32
    thermal: np.ndarray  # (n, 3, 3) float32
    heading: np.ndarray  # (n, 1) int64
    carrying: np.ndarray  # (n, 1) int64
    blocked: np.ndarray  # (n, 1) int64
    stage: np.ndarray  # (n, 1) int64
    pheromone_own: np.ndarray  # (n, k, k) float32
    pheromone_others: np.ndarray  # (n, k, k) float32
    odometry: np.ndarray  # (n, 2) int64


_N_WORLD = len(WorldArrays._fields)
_TABLES_END = _N_WORLD + len(SensorTables._fields)


# -- motion ------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def step_robots(motion, priority, type_b_target, rewards, near_goal, laser_offsets, *arrays):
    """Turn, move, grab and drop for every robot; see :mod:`stigmergy.dynamics`.

    Args:
        motion: (n,) int64 motions.
        priority: (n,) int64 tie-break ranks, or an empty array when none was
            drawn; if two robots aim at one cell and ``priority`` is empty, the
            kernel changes nothing and asks for one.
        type_b_target: Whether type B counts as a target.
        rewards: (n,) float32 output, +1 per delivery.
        near_goal, laser_offsets: The tables of :func:`count_interference`, whose
            counts are added once the robots have moved.
        *arrays: The fields of a :class:`WorldArrays` (changed in place), then those
            of the :class:`StepBuffers`.

    Returns:
        ``(needs_priority, floor_changed, deliveries)``: whether the call must be
        repeated with a priority (nothing changed), whether a resource left or
        reached the floor, and the number of targets delivered.
    """
    world, buffers = WorldArrays(*arrays[:_N_WORLD]), StepBuffers(*arrays[_N_WORLD:])
    conflict = _aim(world, motion, buffers)
    if conflict and priority.shape[0] == 0:
        _release_claims(buffers)
        return True, False, 0
    if conflict:
        _settle_conflicts(priority, buffers)
    _release_claims(buffers)
    _move(world, motion, buffers)
    floor_changed, deliveries = _grab_and_drop(world, motion, type_b_target, rewards, buffers)
    count_interference(
        world.solid, world.occupancy, world.robot_pos, world.robot_heading, world.blocked,
        motion, near_goal, laser_offsets, world.counters,
    )  # fmt: skip
    return False, floor_changed, deliveries


@njit(cache=True, nogil=True, inline="always")
def _aim(world, motion, buffers):
    """New headings, and the free cell each forward mover claims; True on a conflict."""
    width = world.solid.shape[1]
    target, heading, claim = buffers.target, buffers.heading, buffers.claim
    conflict = False
    for i in range(world.robot_pos.shape[0]):
        h = world.robot_heading[i]
        if motion[i] == _RIGHT:
            h = (h + 1) % N_HEADINGS
        elif motion[i] == _LEFT:
            h = (h - 1) % N_HEADINGS
        heading[i] = h
        target[i] = -1
        if motion[i] == _MOVE:
            r = world.robot_pos[i, 0] + _FORWARD[h, 0]
            c = world.robot_pos[i, 1] + _FORWARD[h, 1]
            if not world.solid[r, c] and world.occupancy[r, c] < 0:
                t = r * width + c
                target[i] = t
                conflict |= claim[t] >= 0
                claim[t] = i
    return conflict


@njit(cache=True, nogil=True, inline="always")
def _release_claims(buffers):
    """Back to all -1, touching only the cells claimed."""
    for t in buffers.target:
        if t >= 0:
            buffers.claim[t] = -1


@njit(cache=True, nogil=True, inline="always")
def _settle_conflicts(priority, buffers):
    """Robots aiming at one cell: the highest priority wins, the others are blocked."""
    target, claim = buffers.target, buffers.claim
    _release_claims(buffers)
    for i in range(target.shape[0]):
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


@njit(cache=True, nogil=True, inline="always")
def _move(world, motion, buffers):
    """Apply the turns and the settled moves, and count them."""
    width = world.solid.shape[1]
    target, heading, counters = buffers.target, buffers.heading, world.counters
    pos, occupancy = world.robot_pos, world.occupancy
    n = pos.shape[0]
    for i in range(n):
        if heading[i] != world.robot_heading[i]:
            counters[i, _TURNS] += 1
            world.robot_heading[i] = heading[i]
        moving = target[i] >= 0
        world.blocked[i] = motion[i] == _MOVE and not moving
        if world.blocked[i]:
            counters[i, _BLOCKED] += 1
        if moving:
            occupancy[pos[i, 0], pos[i, 1]] = -1
    # Vacate every old cell before filling any new one.
    for i in range(n):
        if target[i] >= 0:
            r, c = target[i] // width, target[i] % width
            pos[i, 0] = r
            pos[i, 1] = c
            occupancy[r, c] = i
            counters[i, _MOVES] += 1


@njit(cache=True, nogil=True, inline="always")
def _grab_and_drop(world, motion, type_b_target, rewards, buffers):
    """Grabs, drops and deliveries; returns ``(floor_changed, deliveries)``."""
    floor_changed = False
    deliveries = 0
    resource_at, status, load, counters = (
        world.resource_at,
        world.resource_status,
        world.robot_load,
        world.counters,
    )
    events, delivered = buffers.floor_events, buffers.delivered
    for i in range(world.robot_pos.shape[0]):
        rewards[i] = 0.0
        events[i] = 0
        delivered[i] = 0
        r, c = world.robot_pos[i, 0], world.robot_pos[i, 1]
        if motion[i] == _GRAB and load[i] < 0 and resource_at[r, c] >= 0:
            k = resource_at[r, c]
            load[i] = k
            status[k] = _CARRIED
            resource_at[r, c] = -1
            counters[i, _GRABS] += 1
            events[i] = -1
            floor_changed = True
        elif motion[i] == _DROP and load[i] >= 0:
            k = load[i]
            kind = world.resource_type[k]
            is_target = kind == _TYPE_A or (kind == _TYPE_B and type_b_target)
            if is_target and world.goal[r, c] == kind:
                status[k] = _DELIVERED
                counters[i, _DELIVERIES_A + kind - _TYPE_A] += 1
                rewards[i] = 1.0
                delivered[i] = kind
                deliveries += 1
            elif resource_at[r, c] < 0:
                status[k] = _ON_FLOOR
                resource_at[r, c] = k
                events[i] = 1
                floor_changed = True
            else:
                continue  # a resource already lies here: the drop does nothing
            load[i] = -1
            counters[i, _DROPS] += 1
    return floor_changed, deliveries


# -- pheromone physics ---------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def _diffuse_row(above, here, below, w_keep, w_share, flush_below, row, check):
    """``row[1:-1]`` from the rows around it, cell ``j + 1`` weighted by ``w_keep[j]``
    and ``w_share[j]``; the stencil of :func:`_diffuse_field`. Returns, if ``check``,
    whether any value it wrote is non-zero, else False."""
    zero = row.dtype.type(0.0)
    written = False
    # Same order of additions as the numpy path, so both give the same floats.
    for j in range(row.shape[0] - 2):
        around = (
            above[j] + above[j + 1] + above[j + 2]
            + here[j] + here[j + 2]
            + below[j] + below[j + 1] + below[j + 2]
        )  # fmt: skip
        value = w_keep[j] * here[j + 1] + w_share[j] * around
        value = value if value >= flush_below else zero
        row[j + 1] = value
        # A tenth of the cost of a step of fields in cache: left out when not asked.
        if check:
            written |= value != zero
    return written


@njit(cache=True, nogil=True, inline="always")
def _diffuse_field(old, new, keep, share, flush_below, width, check):
    """One physics step of a field ``old`` into ``new``, whose border is 0: both, and
    the weights, flat ``(H · W,)`` views of a grid ``width`` cells wide.

    The grid is swept as one flat row, from the first interior cell to the last:
    the walls' cells between two interior rows are written too, and their zero
    weights keep them 0 (no value is negative or infinite). One long loop is
    vectorised where rows of a small arena, each with its tail, were not. Returns, if
    ``check``, whether any value is non-zero."""
    start = width + 1
    # The row ``_diffuse_row`` writes is new[start - 1 : -start + 1].
    return _diffuse_row(
        old, old[width:], old[2 * width:], keep[start:], share[start:], flush_below,
        new[start - 1 : new.shape[0] - start + 1], check,
    )  # fmt: skip


@njit(cache=True, nogil=True)
def deposit_and_diffuse(
    fields, out, live, robot_pos, deposit_level, deposit_unit, keep, share, flush_below, total
):  # fmt: skip
    """Deposit ``level[i] · unit`` into field ``i`` at robot ``i``'s cell, then write
    one physics step of every field into ``out``.

    ``out`` is either a second stack of the same shape (border already 0), which
    lets the stencil read and write whole rows straight away, or an empty
    ``(0, 0, 0)`` array, and then the step is done in place with copies of two rows
    at a time, for stacks too large to keep twice. ``keep`` and ``share`` are the
    (H, W) weights of :class:`~stigmergy.pheromone.PheromonePhysics` (evaporation
    folded in, 0 on solid cells); values below ``flush_below`` become 0. When
    ``total`` has the shape of a field it receives, in float64, the sum of all fields
    after the step (fields added in order), which the sensors of a large team read
    instead of every field.

    ``live`` ((n,) bool, updated in place) says which fields may hold a non-zero
    value: a field that is not live is all zero in ``fields`` and in ``out``. The
    physics of zero is +0.0, whatever the flush (no value is ever negative: neither
    deposits nor weights are), so a field that is not live and gets no deposit is
    skipped, and adds nothing to ``total`` (whose sums start at +0.0 and add no negative
    value, so are never -0.0, and adding a zero would change no bit). A field that got
    no deposit and comes out all zero is no longer live; on the double-buffered path
    its slot in ``fields``, which the caller reuses as the next ``out``, is zeroed once
    then. The check of a row costs a tenth of its step, so it stops at the first
    non-zero row, and a field that got a deposit stays live without it (it would nearly
    always find the field non-zero). ``live`` all True is always correct: the first
    step finds the zero fields of the robots that do not deposit.
    """
    for i in range(robot_pos.shape[0]):
        if deposit_level[i]:
            amount = np.float32(deposit_level[i] * deposit_unit)
            fields[i, robot_pos[i, 0], robot_pos[i, 1]] += amount
            live[i] = True
    n, height, width = fields.shape
    summing = total.shape[0] == height and total.shape[1] == width
    if summing:
        total[:] = 0.0
    if out.shape[0] == 0:
        _diffuse_in_place(fields, live, deposit_level, keep, share, flush_below)
    else:
        # Flat views made once per call: a view per field costs a tenth of its step.
        flat_fields, flat_out = fields.reshape(n, -1), out.reshape(n, -1)
        flat_keep, flat_share = keep.reshape(-1), share.reshape(-1)
        for k in range(n):
            if not live[k]:
                continue
            old = flat_fields[k]
            check = deposit_level[k] == 0
            written = _diffuse_field(
                old, flat_out[k], flat_keep, flat_share, flush_below, width, check
            )
            if check and not written:
                live[k] = False
                old[:] = 0.0
        fields = out
    if summing:
        for k in range(n):
            if not live[k]:
                continue
            field = fields[k]
            for i in range(1, height - 1):
                sums, row = total[i], field[i]
                for j in range(1, width - 1):
                    sums[j] += row[j]


@njit(cache=True, nogil=True)
def _diffuse_in_place(fields, live, deposit_level, keep, share, flush_below):
    """The physics step of the live fields written over their own input, keeping two
    rows as they were; a field that got no deposit and comes out all zero is no longer
    live."""
    width = fields.shape[2]
    above = np.empty(width, dtype=fields.dtype)
    here = np.empty(width, dtype=fields.dtype)
    for k in range(fields.shape[0]):
        if not live[k]:
            continue
        field = fields[k]
        check = deposit_level[k] == 0
        written = False
        _copy_row(field[0], above)
        for i in range(1, fields.shape[1] - 1):
            _copy_row(field[i], here)
            written |= _diffuse_row(
                above, here, field[i + 1], keep[i, 1:], share[i, 1:], flush_below, field[i],
                check and not written,
            )  # fmt: skip
            _copy_row(here, above)
        live[k] = written or not check


@njit(cache=True, nogil=True, inline="always")
def _copy_row(source, out):
    """``out[:] = source`` for two rows of one length (a loop: the slice assignment's
    broadcasting checks cost seconds of compilation)."""
    for j in range(out.shape[0]):
        out[j] = source[j]


# -- sensors -------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def read_sensors(fields, total, colour_noise, thermal_noise, stage, *arrays):
    """The sensors of :mod:`stigmergy.sensors` that :data:`SensorReadings` holds, for
    every robot.

    Args:
        fields: (n, H, W) float32 pheromone stack, or an empty (0, 1, 1) one: the
            pheromone windows are left to the caller (fields kept in tiles).
        total: (H, W) float64 sum of all fields, or a (1, 1) array to sum per window.
        colour_noise: (n, 2) added to the colour readings (drawn by the caller).
        thermal_noise: (n, 9) factors of the heat, or an empty array: no noise.
        stage: 1 once type B has become a target, else 0 (the same for every robot).
        *arrays: The fields of a :class:`WorldArrays`, of the :class:`SensorTables`
            and of the :class:`SensorReadings` (written in place), in this order.
    """
    world = WorldArrays(*arrays[:_N_WORLD])
    tables = SensorTables(*arrays[_N_WORLD:_TABLES_END])
    out = SensorReadings(*arrays[_TABLES_END:])
    n = world.robot_pos.shape[0]
    height, width = world.solid.shape
    # A large team reads the sum of all fields (from the physics step) minus its own.
    use_total = total.shape[0] == height and total.shape[1] == width
    full_scale = _largest(tables.colour_signatures)
    dense = fields.shape[0] > 0
    # Flat views made once per call: a view per robot or cell costs reference counting.
    thermal = out.thermal.reshape(n, -1)
    own, others = out.pheromone_own.reshape(n, -1), out.pheromone_others.reshape(n, -1)
    solid, occupancy = world.solid, world.occupancy
    for i in range(n):
        r0, c0, h = world.robot_pos[i, 0], world.robot_pos[i, 1], world.robot_heading[i]
        out.heading[i, 0] = h
        load = world.robot_load[i]
        out.carrying[i, 0] = world.resource_type[load] if load >= 0 else 0
        out.blocked[i, 0] = 1 if world.blocked[i] else 0
        out.odometry[i, 0], out.odometry[i, 1] = world.odometry[i, 0], world.odometry[i, 1]
        out.stage[i, 0] = stage
        out.laser[i, 0] = _laser(solid, occupancy, r0, c0, tables.laser[h])
        surface = _surface(world.resource_at, world.goal, world.resource_type, r0, c0)
        for channel in range(2):
            value = tables.colour_signatures[surface, channel] + colour_noise[i, channel]
            out.colour[i, channel] = min(max(value, 0.0), full_scale)
        _thermal(
            solid, world.heat, r0, c0, tables.thermal[h], tables.thermal_sight[h],
            thermal_noise, i, thermal[i],
        )  # fmt: skip
        if dense:
            _pheromone(fields, total, use_total, i, r0, c0, tables.window[h], own[i], others[i])


@njit(cache=True, nogil=True, inline="always")
def _largest(values):
    """The largest of a 2-D array's values (``values.max()``, seconds cheaper to compile)."""
    largest = values[0, 0]
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            largest = max(largest, values[i, j])
    return largest


@njit(cache=True, nogil=True, inline="always")
def _clip(value, size):
    """``value`` clipped to ``0 … size − 1`` (the grid's border is solid)."""
    return min(max(value, 0), size - 1)


@njit(cache=True, nogil=True, inline="always")
def _laser(solid, occupancy, r0, c0, offsets):
    """Free cells ahead of (r0, c0) before the first solid cell or robot."""
    height, width = solid.shape
    for d in range(offsets.shape[0]):
        r = _clip(r0 + offsets[d, 0], height)
        c = _clip(c0 + offsets[d, 1], width)
        if solid[r, c] or occupancy[r, c] >= 0:
            return d
    return offsets.shape[0]


@njit(cache=True, nogil=True, inline="always")
def _surface(resource_at, goal, resource_type, r, c):
    """Surface code under (r, c); a resource hides the goal."""
    lying = resource_at[r, c]
    if lying >= 0:
        return resource_type[lying]
    if goal[r, c] > 0:
        return goal[r, c] + _GOAL_A - _TYPE_A
    return _FLOOR


@njit(cache=True, nogil=True, inline="always")
def _thermal(solid, heat, r0, c0, offsets, sightlines, noise, i, out):
    """Heat of the cells ahead of (r0, c0) that the robot can see, times its noise."""
    height, width = solid.shape
    noisy = noise.shape[0] > 0
    for cell in range(offsets.shape[0]):
        hidden = False
        for s in range(sightlines.shape[1]):
            if solid[_clip(r0 + sightlines[cell, s, 0], height),
                     _clip(c0 + sightlines[cell, s, 1], width)]:  # fmt: skip
                hidden = True
                break
        r = _clip(r0 + offsets[cell, 0], height)
        c = _clip(c0 + offsets[cell, 1], width)
        value = 0.0 if hidden else heat[r, c]
        # Multiplied in float64 before the float32 store, as the reference does.
        out[cell] = value * noise[i, cell] if noisy else value


@njit(cache=True, nogil=True, inline="always")
def _pheromone(fields, total, use_total, i, r0, c0, offsets, own_out, others_out):
    """Own field and the sum of the others in the window around (r0, c0)."""
    height, width = fields.shape[1], fields.shape[2]
    for cell in range(offsets.shape[0]):
        r = _clip(r0 + offsets[cell, 0], height)
        c = _clip(c0 + offsets[cell, 1], width)
        own = fields[i, r, c]
        if use_total:
            others = max(total[r, c] - own, 0.0)
        else:
            others = 0.0
            for f in range(fields.shape[0]):
                if f != i:
                    others += fields[f, r, c]
        own_out[cell] = own
        others_out[cell] = others


# -- interference --------------------------------------------------------------------

_STAY = int(Motion.STAY)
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
