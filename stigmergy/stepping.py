"""A world step in compiled code, orchestrated once: the fast engine's step and
observation, and whole episodes with a compiled policy step.

:func:`step_world` is the outline of :meth:`~stigmergy.world.World.step` for the
compiled kernels::

    motions (+ a tie-break permutation when robots contest a cell) and interference
    → exact heat updates of the floor events → deposits and pheromone physics

and :func:`observe_world` that of :meth:`~stigmergy.world.World.observe`: the sensor
noise, then every fused sensor (:func:`stigmergy.kernels.read_sensors`). The noise and
the tie-breaks are drawn from the world's packed PCG64 streams (:mod:`stigmergy.draws`:
row :data:`SENSOR_STREAM` and :data:`TIE_STREAM`), at the points and in the order in
which the reference engine draws them from its numpy Generators, so both engines
consume the streams identically.

:class:`~stigmergy.engines.FastEngine` calls the two from Python each step;
:func:`episode_loop` calls them in a loop with a compiled policy step between, without
returning to Python until the episode ends (:meth:`~stigmergy.world.World.run`). Both
reach them through entry points that :mod:`stigmergy.jit_cache` caches under the
sources they compile.

The arguments are named tuples flattened into trailing ``*arrays`` (numba types plain
array arguments in C, a named tuple in Python): :class:`Physics`, :class:`Rules`, then
the world's :class:`~stigmergy.kernels.WorldArrays` and
:class:`~stigmergy.kernels.StepBuffers` for a step; :class:`Noise`, the world's arrays,
the :class:`~stigmergy.kernels.SensorTables` and the
:class:`~stigmergy.kernels.SensorReadings` for an observation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from stigmergy import draws, heat, kernels
from stigmergy.constants import N_MOTIONS, Item, ResourceStatus

#: Rows of the world's packed streams (:meth:`stigmergy.world.World.packed_streams`).
SENSOR_STREAM, TIE_STREAM = 0, 1
#: The ``noise`` a sensor kernel gets when it has none.
NO_NOISE = np.empty((0, 0), dtype=np.float64)
#: ``status`` of :func:`episode_loop`: steps, targets left, deliveries logged, outcome.
STEP, LEFT, LOGGED, OUTCOME = range(4)
RUNNING, COMPLETED, TRUNCATED = range(3)
_TYPE_A, _DELIVERED = int(Item.TYPE_A), int(ResourceStatus.DELIVERED)


class Physics(NamedTuple):
    """The pheromone physics of a dense stack (:func:`~stigmergy.kernels.deposit_and_diffuse`)."""

    live: np.ndarray  # (n,) bool, updated in place
    total: np.ndarray  # (H, W) float64 sum of the fields, or (1, 1): none kept
    keep: np.ndarray  # (H-2, W-2) float32
    share: np.ndarray  # (H-2, W-2) float32
    flush_below: np.float32
    deposit_unit: np.float32


class Rules(NamedTuple):
    """What a step needs beyond the world's arrays: its tables and its streams."""

    near_goal: np.ndarray  # (H, W) bool
    laser: np.ndarray  # (8, laser_range, 2) int64
    heat_offsets: np.ndarray  # (K, 2) int64, stigmergy.heat.gradient_offsets
    heat_gradient: np.ndarray  # (K,) float64
    heat_shifts: np.ndarray  # (K, S, 2) float64, stigmergy.heat.sight_shifts
    priority: np.ndarray  # (n,) int64 scratch of the tie-break permutation
    streams: np.ndarray  # (2, 6) uint64 packed sensor and tie-break streams
    collect_b: bool
    n_type_a: int


class Noise(NamedTuple):
    """The sensor noise of an observation: drawn into ``colour`` and ``thermal`` from
    the sensor stream when ``draw``, else given there by the caller."""

    draw: bool
    streams: np.ndarray  # (2, 6) uint64
    colour_scale: float  # colour_noise · full scale: normal(0, scale)
    thermal_low: float  # uniform(low, low + span) factors of the heat
    thermal_span: float
    colour: np.ndarray  # (n, 2) float64
    thermal: np.ndarray  # (n, 9) float64, or (0, 9): no thermal noise
    collect_b: bool
    n_type_a: int


_N_PHYSICS, _N_RULES, _N_NOISE = len(Physics._fields), len(Rules._fields), len(Noise._fields)
_N_WORLD = len(kernels.WorldArrays._fields)
# Static slice bounds (numba slices a tuple only by constants, not by expressions).
_RULES_END = _N_PHYSICS + _N_RULES
_WORLD_END = _RULES_END + _N_WORLD


@njit(nogil=True, inline="always")
def type_b_is_target(resource_type, resource_status, collect_b, n_type_a):
    """:func:`stigmergy.dynamics.type_b_is_target` on the world's arrays."""
    if not collect_b:
        return False
    delivered = 0
    for k in range(resource_type.shape[0]):
        if resource_type[k] == _TYPE_A and resource_status[k] == _DELIVERED:
            delivered += 1
    return delivered == n_type_a


@njit(nogil=True)
def step_world(motion, level, rewards, fields, spare, *arrays):
    """One step of every robot; see the module docstring.

    Args:
        motion, level: (n,) int64 motions and deposit levels.
        rewards: (n,) float32 output.
        fields: (n, H, W) float32 pheromone stack, or an empty one: the fields are kept
            in tiles and stepped by the caller.
        spare: Its second stack, written with the new fields, or an empty one: the
            physics runs in place.
        *arrays: The fields of :class:`Physics`, :class:`Rules`, the world's
            ``WorldArrays`` and ``StepBuffers``.

    Returns:
        ``(floor_changed, deliveries)``; the buffers' ``floor_events`` and
        ``delivered`` say which robot did what.
    """
    physics = Physics(*arrays[:_N_PHYSICS])
    rules = Rules(*arrays[_N_PHYSICS:_RULES_END])
    state = arrays[_RULES_END:]
    world = kernels.WorldArrays(*state[:_N_WORLD])
    buffers = kernels.StepBuffers(*state[_N_WORLD:])
    type_b = type_b_is_target(
        world.resource_type, world.resource_status, rules.collect_b, rules.n_type_a
    )
    tables = (rules.near_goal, rules.laser)
    none = rules.priority[:0]  # no priority yet: the kernel asks for one on a conflict
    needs_priority, floor_changed, deliveries = kernels.step_robots(
        motion, none, type_b, rewards, *tables, *state
    )
    if needs_priority:
        # Drawn exactly when the reference draws it, so both engines agree.
        draws.permutation(rules.streams[TIE_STREAM], rules.priority)
        _, floor_changed, deliveries = kernels.step_robots(
            motion, rules.priority, type_b, rewards, *tables, *state
        )
    if floor_changed:
        # Exact updates of the stamps that changed (see stigmergy.heat).
        events, pos = buffers.floor_events, world.robot_pos
        for i in range(events.shape[0]):
            if events[i] != 0:
                heat.add_stamp(
                    world.heat, world.solid, pos[i, 0], pos[i, 1], float(events[i]),
                    rules.heat_offsets, rules.heat_gradient, rules.heat_shifts,
                )  # fmt: skip
    if fields.shape[0] > 0:
        kernels.deposit_and_diffuse(
            fields, spare, physics.live, world.robot_pos, level, physics.deposit_unit,
            physics.keep, physics.share, physics.flush_below, physics.total,
        )  # fmt: skip
    return floor_changed, deliveries


@njit(nogil=True)
def observe_world(fields, total, *arrays):
    """Every fused sensor of every robot, after this step's noise.

    Args:
        fields: (n, H, W) float32 stack, or an empty (0, 1, 1) one: the pheromone
            windows are left to the caller (fields kept in tiles).
        total: (H, W) float64 sum of the fields, or (1, 1).
        *arrays: The fields of :class:`Noise`, the world's ``WorldArrays``, its
            ``SensorTables`` and the ``SensorReadings`` to write.
    """
    noise = Noise(*arrays[:_N_NOISE])
    rest = arrays[_N_NOISE:]
    world = kernels.WorldArrays(*rest[:_N_WORLD])
    if noise.draw:
        # In the order of sensor_table.draw_noise: every colour value, then every
        # thermal factor (numpy's normal(0, s) is 0 + s·z, uniform(a, b) a + (b-a)·u).
        stream = noise.streams[SENSOR_STREAM]
        colour, thermal = noise.colour, noise.thermal
        for i in range(colour.shape[0]):
            for c in range(colour.shape[1]):
                colour[i, c] = 0.0 + noise.colour_scale * draws.standard_normal(stream)
        for i in range(thermal.shape[0]):
            for c in range(thermal.shape[1]):
                thermal[i, c] = noise.thermal_low + noise.thermal_span * draws.uniform(stream)
    stage = type_b_is_target(
        world.resource_type, world.resource_status, noise.collect_b, noise.n_type_a
    )
    kernels.read_sensors(fields, total, noise.colour, noise.thermal, int(stage), *rest)


@njit(nogil=True, inline="always")
def episode_loop(act, fused, extra, args):
    """Decide, step and observe until the episode ends.

    Args:
        act: The policy step, ``act(policy_state, readings, actions, codes)``.
        fused: ``fused(readings)`` — the ``SensorReadings`` among the readings.
        extra: ``extra(world, readings)`` — the sensors read outside
            ``read_sensors``, each by its kernel.
        args: ``(fields, spare, step_arrays, observe_arrays, policy_state, readings,
            counts, codes, log, status, max_cycles)``: the arrays of :func:`step_world`
            and :func:`observe_world` after their ``fields`` (``observe_arrays`` starts
            with ``total``), the readings in table order (the last observation,
            written each step), ``counts`` (n, k) int64 steps per behaviour code,
            ``codes`` (n,) int64 this step's codes, ``log`` (N, 3) int64
            room for ``(step, robot, item)`` of every delivery, ``status`` (4,) int64
            (``STEP``, ``LEFT``, ``LOGGED``, ``OUTCOME``).

    Returns:
        The pheromone stack and its spare, swapped as the engine swaps them.
    """
    fields, spare, step_arrays, observe_arrays, policy_state, readings = args[:6]
    counts, codes, log, status, max_cycles = args[6:]
    world = kernels.WorldArrays(*step_arrays[_RULES_END:_WORLD_END])
    delivered = step_arrays[-1]  # StepBuffers.delivered
    rewards = np.empty(world.robot_pos.shape[0], dtype=np.float32)
    n = rewards.shape[0]
    actions = np.zeros(n, np.int64)
    motion, level = np.zeros(n, np.int64), np.zeros(n, np.int64)
    total = observe_arrays[0]
    while True:
        act(policy_state, readings, actions, codes)
        for i in range(n):
            counts[i, codes[i]] += 1
            level[i], motion[i] = divmod(actions[i], N_MOTIONS)
        _, deliveries = step_world(motion, level, rewards, fields, spare, *step_arrays)
        if spare.shape[0] > 0:
            fields, spare = spare, fields
        status[STEP] += 1
        status[LEFT] -= deliveries
        if deliveries:
            for i in range(n):
                if delivered[i]:
                    log[status[LOGGED]] = (status[STEP], i, delivered[i])
                    status[LOGGED] += 1
        observe_world(fields, total, *observe_arrays[1:], *fused(readings))
        extra(world, readings)
        if status[LEFT] == 0:
            status[OUTCOME] = COMPLETED
            return fields, spare
        if status[STEP] >= max_cycles:
            status[OUTCOME] = TRUNCATED
            return fields, spare
