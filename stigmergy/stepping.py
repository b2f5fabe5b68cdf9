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

The arguments are plain tuples in the field order of the named tuples below and of
:mod:`stigmergy.kernels` (:class:`~stigmergy.kernels.WorldArrays`,
:class:`~stigmergy.kernels.StepBuffers`, :class:`~stigmergy.kernels.SensorTables`,
:class:`~stigmergy.kernels.SensorReadings`): a named tuple is several times slower to
type, and star arguments cost seconds of compilation. Calls from Python hand them over
in one bundle (:mod:`stigmergy.bundles`), which numba checks once, not array by array.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from stigmergy import draws, heat, kernels
from stigmergy.constants import HEADINGS, N_HEADINGS, N_MOTIONS, Item, Motion, ResourceStatus

#: Rows of the world's packed streams (:meth:`stigmergy.world.World.packed_streams`).
SENSOR_STREAM, TIE_STREAM, ODOMETRY_STREAM = 0, 1, 2
#: The ``noise`` a sensor kernel gets when it has none.
NO_NOISE = np.empty((0, 0), dtype=np.float64)
#: ``status`` of :func:`episode_loop`: steps, targets left, deliveries logged, outcome,
#: the number of action ids (given), and the robot, action and code of a refused decision.
STEP, LEFT, LOGGED, OUTCOME, ACTIONS, BAD_ROBOT, BAD_ACTION, BAD_CODE = range(8)
STATUS_SIZE = 8
#: Outcomes; REFUSED: a decision was outside the action space or the behaviour codes.
RUNNING, COMPLETED, TRUNCATED, REFUSED = range(4)
#: What the loop writes into ``actions`` and ``codes`` before each decision: a step whose
#: policy leaves one unwritten is refused.
UNWRITTEN = -1
_TYPE_A, _DELIVERED = int(Item.TYPE_A), int(ResourceStatus.DELIVERED)
_STAY, _FORWARD = int(Motion.STAY), int(Motion.FORWARD)


class RefusedDecision(ValueError):
    """A policy's decision refused before the world takes it (:func:`episode_loop`, and
    the batched and per-robot paths alike, with the message of :func:`refusal`): an
    action id outside the action space, a behaviour code outside the policy's, or
    either left unwritten by a kernel. The message names the value; the caller names the
    policy, the robot and the step.

    Attributes:
        robot: The robot's row among the policy's robots.
        step: The step (1-based) the decision was for.
    """

    def __init__(self, robot: int, step: int, message: str) -> None:
        super().__init__(message)
        self.robot, self.step = robot, step


def refusal(action: int, code: int, n_actions: int, n_codes: int) -> str | None:
    """Why the decision ``(action, code)`` is refused, or None when it is sound."""
    if action == UNWRITTEN or code == UNWRITTEN:
        what = "action" if action == UNWRITTEN else "behaviour code"
        return f"the kernel left the robot's {what} unwritten"
    if not 0 <= action < n_actions:
        last = n_actions - 1
        return f"action {action} is outside Discrete({n_actions}): an action id is 0…{last}"
    return code_refusal(code, n_codes)


def code_refusal(code: int, n_codes: int) -> str | None:
    """Why the behaviour code ``code`` of a policy of ``n_codes`` behaviours is refused."""
    if 0 <= code < n_codes:
        return None
    last = n_codes - 1
    return f"behaviour code {code} is outside the policy's {n_codes} behaviours (0…{last})"


class Physics(NamedTuple):
    """The pheromone physics of a dense stack (:func:`~stigmergy.kernels.deposit_and_diffuse`)."""

    live: np.ndarray  # (n,) bool, updated in place
    total: np.ndarray  # (H, W) float64 sum of the fields, or (1, 1): none kept
    keep: np.ndarray  # (H, W) float32, 0 on solid cells
    share: np.ndarray  # (H, W) float32, 0 on solid cells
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
    streams: np.ndarray  # (3, 6) uint64 packed sensor, tie-break and odometry streams
    collect_b: bool
    n_type_a: int
    odometry_drift: float


class Noise(NamedTuple):
    """The sensor noise of an observation: drawn into ``colour`` and ``thermal`` from
    the sensor stream when ``draw``, else given there by the caller."""

    draw: bool
    streams: np.ndarray  # (3, 6) uint64
    colour_scale: float  # colour_noise · full scale: normal(0, scale)
    thermal_low: float  # uniform(low, low + span) factors of the heat
    thermal_span: float
    colour: np.ndarray  # (n, 2) float64
    thermal: np.ndarray  # (n, 9) float64, or (0, 9): no thermal noise
    collect_b: bool
    n_type_a: int
    pheromone_low: float  # uniform(low, low + span) factors of the pheromone windows
    pheromone_span: float
    own: np.ndarray  # (n, k²) float64 factors of the own window, or (0, k²): no noise
    others: np.ndarray  # (n, k²) float64 factors of the others' window, or (0, k²)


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


@njit(nogil=True, inline="always")
def hold_failed(motion, level, works_for):
    """:func:`stigmergy.dynamics.hold_failed`: the motions and levels the world takes
    (``motion`` itself while no robot has failed, else a copy)."""
    failed = False
    for i in range(works_for.shape[0]):
        if works_for[i] <= 0:
            failed = True
        else:
            works_for[i] -= 1
    if not failed:
        return motion, level
    motion, level = motion.copy(), level.copy()
    for i in range(works_for.shape[0]):
        if works_for[i] <= 0:
            motion[i], level[i] = _STAY, 0
    return motion, level


@njit(nogil=True, inline="always")
def record_odometry(odometry, motion, blocked, heading, drift, stream):
    """:func:`stigmergy.dynamics.record_odometry`, drawing its slips from ``stream``."""
    for i in range(odometry.shape[0]):
        recorded = heading[i]
        if drift > 0:
            u = draws.uniform(stream)
            if u < drift / 2:
                recorded -= 1
            elif u < drift:
                recorded += 1
        if motion[i] == _FORWARD and not blocked[i]:
            recorded %= N_HEADINGS
            odometry[i, 0] += HEADINGS[recorded, 0]
            odometry[i, 1] += HEADINGS[recorded, 1]


@njit(nogil=True, inline="always")
def step_world(motion, level, rewards, fields, spare, physics, rules, world, buffers):
    """One step of every robot; see the module docstring.

    Args:
        motion, level: (n,) int64 motions and deposit levels.
        rewards: (n,) float32 output.
        fields: (n, H, W) float32 pheromone stack, or an empty one: the fields are kept
            in tiles and stepped by the caller.
        spare: Its second stack, written with the new fields, or an empty one: the
            physics runs in place.
        physics, rules, world, buffers: :class:`Physics`, :class:`Rules`, the world's
            ``WorldArrays`` and ``StepBuffers``, as tuples.

    Returns:
        ``(floor_changed, deliveries)``; the buffers' ``floor_events`` and
        ``delivered`` say which robot did what.
    """
    live, total, keep, share, flush_below, deposit_unit = physics
    near_goal, laser, heat_offsets, heat_gradient, heat_shifts = rules[:5]
    priority, streams, collect_b, n_type_a, drift = rules[5:]
    resource_type, resource_status, robot_pos = world[4], world[5], world[6]
    robot_heading, blocked, odometry, works_for = world[7], world[10], world[12], world[13]
    motion, level = hold_failed(motion, level, works_for)
    type_b = type_b_is_target(resource_type, resource_status, collect_b, n_type_a)
    none = priority[:0]  # no priority yet: the kernel asks for one on a conflict
    needs_priority, floor_changed, deliveries = kernels.step_robots(
        motion, none, type_b, rewards, near_goal, laser, *world, *buffers
    )
    if needs_priority:
        # Drawn exactly when the reference draws it, so both engines agree.
        draws.permutation(streams[TIE_STREAM], priority)
        _, floor_changed, deliveries = kernels.step_robots(
            motion, priority, type_b, rewards, near_goal, laser, *world, *buffers
        )
    record_odometry(odometry, motion, blocked, robot_heading, drift, streams[ODOMETRY_STREAM])
    if floor_changed:
        # Exact updates of the stamps that changed (see stigmergy.heat).
        events, solid, field = buffers[1], world[0], world[11]  # floor_events, solid, heat
        for i in range(events.shape[0]):
            if events[i] != 0:
                heat.add_stamp(
                    field, solid, robot_pos[i, 0], robot_pos[i, 1], float(events[i]),
                    heat_offsets, heat_gradient, heat_shifts,
                )  # fmt: skip
    if fields.shape[0] > 0:
        kernels.deposit_and_diffuse(
            fields, spare, live, robot_pos, level, deposit_unit, keep, share, flush_below,
            total,
        )  # fmt: skip
    return floor_changed, deliveries


@njit(nogil=True, inline="always")
def observe_world(fields, total, noise, world, tables, readings):
    """Every fused sensor of every robot, after this step's noise.

    Args:
        fields: (n, H, W) float32 stack, or an empty (0, 1, 1) one: the pheromone
            windows are left to the caller (fields kept in tiles).
        total: (H, W) float64 sum of the fields, or (1, 1).
        noise, world, tables, readings: :class:`Noise`, the world's ``WorldArrays``,
            its ``SensorTables`` and the ``SensorReadings`` to write, as tuples.
    """
    draw, streams, colour_scale, thermal_low, thermal_span = noise[:5]
    colour, thermal, collect_b, n_type_a = noise[5:9]
    pheromone_low, pheromone_span, own, others = noise[9:]
    if draw:
        # In the order of sensor_table.draw_noise: every colour value, every thermal
        # factor, then the factors of the own and the others' pheromone windows
        # (numpy's normal(0, s) is 0 + s·z, uniform(a, b) a + (b-a)·u).
        stream = streams[SENSOR_STREAM]
        for i in range(colour.shape[0]):
            for c in range(colour.shape[1]):
                colour[i, c] = 0.0 + colour_scale * draws.standard_normal(stream)
        for i in range(thermal.shape[0]):
            for c in range(thermal.shape[1]):
                thermal[i, c] = thermal_low + thermal_span * draws.uniform(stream)
        for factors in (own, others):
            for i in range(factors.shape[0]):
                for c in range(factors.shape[1]):
                    factors[i, c] = pheromone_low + pheromone_span * draws.uniform(stream)
    stage = 1 if type_b_is_target(world[4], world[5], collect_b, n_type_a) else 0
    kernels.read_sensors(fields, total, colour, thermal, stage, *world, *tables, *readings)
    if fields.shape[0] > 0:  # dense: the windows are read; tiles: the caller reads them
        noisy_windows(own, others, readings[7], readings[8])


@njit(nogil=True, inline="always")
def noisy_windows(own_noise, others_noise, own, others):
    """The pheromone windows times their factors, in place (float64 products rounded to
    float32, as :func:`stigmergy.sensors.noisy_window`); nothing without noise."""
    n = own_noise.shape[0]
    if n == 0:
        return
    flat_own, flat_others = own.reshape(n, -1), others.reshape(n, -1)
    for i in range(n):
        for c in range(own_noise.shape[1]):
            flat_own[i, c] = np.float32(np.float64(flat_own[i, c]) * own_noise[i, c])
            flat_others[i, c] = np.float32(np.float64(flat_others[i, c]) * others_noise[i, c])


@njit(nogil=True, inline="always")
def episode_loop(act, fused, extra, args):
    """Decide, step and observe until the episode ends.

    Args:
        act: The policy step, ``policy_state = act(policy_state, readings, actions,
            codes)``: it returns its state (the same arrays, or grown ones).
        fused: ``fused(readings)`` — the ``SensorReadings`` among the readings.
        extra: ``extra(world, readings)`` — the sensors read outside
            ``read_sensors``, each by its kernel.
        args: ``(fields, spare, step_args, observe_args, policy_state, readings, counts,
            codes, log, status, max_cycles, checked)``: the arguments of :func:`step_world` and
            :func:`observe_world` after their ``fields`` (and ``spare``; the readings
            are the loop's), the readings in table order (the last observation,
            written each step), ``counts`` (n, k) int64 steps per behaviour code,
            ``codes`` (n,) int64 this step's codes, ``log`` (N, 3) int64
            room for ``(step, robot, item)`` of every delivery, ``status``
            (``STATUS_SIZE``,) int64 (``STEP``, ``LEFT``, ``LOGGED``, ``OUTCOME``; the
            number of action ids at ``ACTIONS``).

    Unless ``checked`` is False (the benchmark of what the check costs), every decision
    is checked before the world takes it: an action id outside
    ``0 … status[ACTIONS] - 1`` or a behaviour code outside ``0 … k - 1`` (left
    unwritten included: both are set to ``UNWRITTEN`` before each decision) ends the
    loop with ``OUTCOME`` ``REFUSED`` and the robot, the action and the code at
    ``BAD_ROBOT``, ``BAD_ACTION`` and ``BAD_CODE``; the world stays at the step before.

    Returns:
        The pheromone stack and its spare, swapped as the engine swaps them, and the
        policy's last state.
    """
    fields, spare, step_args, observe_args, policy_state, readings = args[:6]
    counts, codes, log, status, max_cycles, checked = args[6:]
    physics, rules, world, buffers = step_args
    total, noise, _, tables = observe_args
    delivered = buffers[4]  # StepBuffers.delivered
    n = delivered.shape[0]
    rewards = np.empty(n, dtype=np.float32)
    actions = np.zeros(n, np.int64)
    motion, level = np.zeros(n, np.int64), np.zeros(n, np.int64)
    n_actions, n_codes = status[ACTIONS], counts.shape[1]
    while True:
        if checked:
            actions[:] = UNWRITTEN
            codes[:] = UNWRITTEN
        policy_state = act(policy_state, readings, actions, codes)
        for i in range(n):
            if checked and not (0 <= actions[i] < n_actions and 0 <= codes[i] < n_codes):
                status[OUTCOME], status[BAD_ROBOT] = REFUSED, i
                status[BAD_ACTION], status[BAD_CODE] = actions[i], codes[i]
                return fields, spare, policy_state
            counts[i, codes[i]] += 1
            level[i], motion[i] = divmod(actions[i], N_MOTIONS)
        _, deliveries = step_world(
            motion, level, rewards, fields, spare, physics, rules, world, buffers
        )
        if spare.shape[0] > 0:
            fields, spare = spare, fields
        status[STEP] += 1
        status[LEFT] -= deliveries
        if deliveries:
            for i in range(n):
                if delivered[i]:
                    # Element by element: a row assignment costs seconds of compilation.
                    row = status[LOGGED]
                    log[row, 0], log[row, 1], log[row, 2] = status[STEP], i, delivered[i]
                    status[LOGGED] += 1
        observe_world(fields, total, noise, world, tables, fused(readings))
        extra(world, readings)
        if status[LEFT] == 0:
            status[OUTCOME] = COMPLETED
            return fields, spare, policy_state
        if status[STEP] >= max_cycles:
            status[OUTCOME] = TRUNCATED
            return fields, spare, policy_state
