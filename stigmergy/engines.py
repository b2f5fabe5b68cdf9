"""The two engines that advance and observe a :class:`~stigmergy.world.World`.

An engine is chosen by name (:data:`ENGINES`) and built once per world, holding
its own buffers. Both compute the same thing: ``"reference"`` runs the numpy
functions of :mod:`stigmergy.dynamics`, :mod:`stigmergy.pheromone` and the
references of :mod:`stigmergy.sensor_table`, which define the world; ``"fast"``
runs the compiled step of :mod:`stigmergy.stepping` over the kernels of
:mod:`stigmergy.kernels`, which tests hold equal to them. Both draw their random
numbers at the same points, in the same order: the reference from the world's numpy
Generators, the fast engine from their packed copies
(:meth:`~stigmergy.world.World.packed_streams`). Only the fast engine runs whole
episodes compiled (:meth:`FastEngine.run`).

The ``world`` the methods take is the :class:`~stigmergy.world.World` that built the
engine (typed ``Any``: :mod:`stigmergy.world` imports this module, not the reverse).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from typing import Any, Protocol

import numpy as np

from stigmergy import bundles, jit_cache, kernels, sensors, stepping
from stigmergy.constants import COLOUR_FULL_SCALE, COLOUR_SIGNATURES, N_MOTIONS
from stigmergy.dynamics import (
    StepEvents,
    apply_motions,
    count_interference,
    hold_failed,
    record_odometry,
    targets_left,
)
from stigmergy.pheromone import deposit
from stigmergy.sensor_table import SENSORS, Sensor, draw_noise, reading_layouts
from stigmergy.tiles import TiledFields, read_windows

#: The "no second stack" marker of :func:`stigmergy.kernels.deposit_and_diffuse`.
IN_PLACE = np.zeros((0, 0, 0), dtype=np.float32)
#: Pheromone stacks up to this size are double-buffered (32 MiB).
DOUBLE_BUFFER_BYTES = 32 * 2**20
_FUSED = kernels.SensorReadings._fields
#: The "windows read elsewhere" marker of :func:`stigmergy.kernels.read_sensors`.
_NO_STACK = np.zeros((0, 1, 1), dtype=np.float32)
_OWN, _OTHERS = _FUSED.index("pheromone_own"), _FUSED.index("pheromone_others")


class Engine(Protocol):
    """How a world takes a step and reads its sensors."""

    name: str

    def step(self, world: Any, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        """Advance ``world`` one step: motions, heat, deposits, pheromone physics."""
        ...

    def observe(self, world: Any) -> dict[str, np.ndarray]:
        """Every robot's readings of every sensor, one row per robot, in fresh arrays."""
        ...

    def advance(
        self, world: Any, motion: np.ndarray, deposit_level: np.ndarray
    ) -> tuple[StepEvents, dict[str, np.ndarray]]:
        """:meth:`step`, then :meth:`observe`: in one compiled call where it can."""
        ...

    def run_unavailable(self, world: Any) -> str | None:
        """Why the engine cannot run ``world``'s episode compiled, or None if it can."""
        ...


class ReferenceEngine:
    """The numpy definition of the world."""

    name = "reference"

    def __init__(self, world: Any, table: tuple[Sensor, ...] = SENSORS) -> None:
        self.table = table

    def step(self, world: Any, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        state, config = world.state, world.config
        motion, deposit_level = hold_failed(state, motion, deposit_level)
        events = apply_motions(state, config, motion, world.streams.tie_break)
        record_odometry(state, motion, config.odometry_drift, world.streams.odometry)
        count_interference(state, config, motion, world.near_goal)
        world.targets_left = targets_left(state, config)
        if events.floor_changed:
            world.refresh_heat()
        amount = deposit_level * np.float32(config.deposit_unit)
        deposit(state.pheromone, state.robot_pos, amount)
        world.physics.step(state.pheromone)
        return events

    def observe(self, world: Any) -> dict[str, np.ndarray]:
        state, config = world.state, world.config
        noise = draw_noise(self.table, config, world.streams.sensors, state.n_robots)
        return {s.name: s.reference(state, config, noise.get(s.name)) for s in self.table}

    def advance(
        self, world: Any, motion: np.ndarray, deposit_level: np.ndarray
    ) -> tuple[StepEvents, dict[str, np.ndarray]]:
        return self.step(world, motion, deposit_level), self.observe(world)

    def run_unavailable(self, world: Any) -> str | None:
        return "engine='reference' steps the world in numpy; the compiled loop is the fast engine's"


class FastEngine:
    """The compiled kernels, orchestrated by :mod:`stigmergy.stepping`, with the buffers
    and lookup tables they need."""

    name = "fast"

    def __init__(self, world: Any, table: tuple[Sensor, ...] = SENSORS) -> None:
        config, state = world.config, world.state
        self.table = table
        self.arrays = kernels.WorldArrays(
            state.solid, state.goal, state.resource_at, state.occupancy, state.resource_type,
            state.resource_status, state.robot_pos, state.robot_heading, state.robot_load,
            state.counters, state.blocked, state.heat, state.odometry, state.works_for,
        )  # fmt: skip
        n = state.n_robots
        self.buffers = kernels.StepBuffers(
            claim=np.full(state.solid.size, -1, dtype=np.int64),
            floor_events=np.zeros(n, dtype=np.int64),
            target=np.empty(n, dtype=np.int64),
            heading=np.empty(n, dtype=np.int64),
            delivered=np.zeros(n, dtype=np.int64),
        )
        #: Whether the fields are kept in tiles (:mod:`stigmergy.tiles`), not a stack.
        self.tiled = isinstance(state.pheromone, TiledFields)
        # A second stack makes the physics step fastest; past DOUBLE_BUFFER_BYTES the
        # step runs in place instead, so that large worlds keep one stack in memory.
        self.spare_pheromone = (
            np.zeros_like(state.pheromone)
            if not self.tiled and state.pheromone.nbytes <= DOUBLE_BUFFER_BYTES
            else IN_PLACE
        )
        #: (n,) bool — the fields that may hold a non-zero value, kept by
        #: :func:`~stigmergy.kernels.deposit_and_diffuse`: a field that is not live is
        #: zero in the stack and in its spare, and the physics step skips it until its
        #: robot deposits again. All True to start: the first step finds the zero fields.
        #: Code that writes into a field between steps (a test laying a trail) sets its
        #: flag, or the step would skip what it wrote.
        self.live_fields = np.ones(n, dtype=bool)
        # The events of a step in which nothing was delivered and no resource moved.
        self._no_events = _frozen(np.zeros(n, dtype=np.int64))
        self.deposit_unit = np.float32(config.deposit_unit)
        self.tables = kernels.SensorTables(
            sensors.laser_offsets(config.laser_range),
            sensors.thermal_offsets(),
            sensors.thermal_sightlines(),
            sensors.window_offsets(config.pheromone_radius),
            COLOUR_SIGNATURES,
        )
        side = 2 * config.pheromone_radius + 1
        # A large team reads others' pheromone from the sum of all fields, kept by the
        # physics step, rather than from every field at every window cell: the sum adds
        # one streamed add per cell and field, the gather n · k² scattered reads per
        # field, several times dearer each.
        summed = 8 * config.n_robots * side * side > state.solid.size
        self.total = np.zeros(state.solid.shape if summed else (1, 1))
        outputs = {
            name: ((n, *shape), dtype) for name, shape, dtype in reading_layouts(table, config)
        }
        self._fused_outputs = [outputs[name] for name in _FUSED]
        self._separate = [(s, *outputs[s.name]) for s in table if not s.fused]
        self._order = tuple(s.name for s in table)
        # The built-in table is read whole by the fused kernel, already in its order.
        self._in_kernel_order = self._order == _FUSED
        self._noisy = tuple(s for s in table if s.noise is not None)
        # The built-in noise is drawn in compiled code; a sensor that draws its own in
        # Python takes every draw to numpy, in table order.
        self._compiled_noise = tuple(s.name for s in self._noisy) == _COMPILED_NOISE and all(
            s.fused for s in self._noisy
        )
        self._step, self._observe, self._advance = step_entry_points()
        # Whether a step and its observation can run as one compiled call (advance).
        self._one_call = not self.tiled and self._in_kernel_order and self._compiled_noise
        self._tables = tuple(self.tables)
        self._colour = np.zeros((n, 2))
        self._thermal = np.zeros((n if config.thermal_noise > 0 else 0, sensors.THERMAL_DEPTH * 3))
        noisy = n if config.pheromone_noise > 0 else 0
        self._own_noise, self._others_noise = np.zeros((noisy, side * side)), np.zeros(
            (noisy, side * side)
        )
        self._step_args, self._noise = self._compiled_arguments(world)
        # The same, as the one argument of the calls from Python (stigmergy.bundles).
        physics, rules, arrays, step_buffers = self._step_args
        self._bundle = bundles.engine_bundle(
            physics=physics, rules=rules, world=arrays, buffers=step_buffers, noise=self._noise,
            tables=self._tables,
        )  # fmt: skip

    def _compiled_arguments(self, world: Any) -> tuple[tuple, tuple]:
        """The arguments of the compiled step after its fields, and the noise of the
        compiled observation: plain tuples (:mod:`stigmergy.stepping`)."""
        config, n = world.config, world.state.n_robots
        streams, physics, heat = world.packed_streams(), world.physics, world.heat_model
        noise = config.thermal_noise
        step_args = (
            tuple(stepping.Physics(
                self.live_fields, self.total, physics.keep, physics.share,
                physics.flush_below, self.deposit_unit,
            )),
            tuple(stepping.Rules(
                world.near_goal, self.tables.laser, heat.offsets, heat.gradient, heat.shifts,
                np.empty(n, dtype=np.int64), streams, config.collect_type_b, config.n_type_a,
                config.odometry_drift,
            )),
            tuple(self.arrays), tuple(self.buffers),
        )  # fmt: skip
        noise_args = tuple(
            stepping.Noise(
                self._compiled_noise, streams, config.colour_noise * COLOUR_FULL_SCALE,
                # numpy's uniform(low, high) is low + (high - low) · random(): this sum
                1.0 - noise, (1.0 + noise) - (1.0 - noise), self._colour, self._thermal,
                config.collect_type_b, config.n_type_a,
                1.0 - config.pheromone_noise,
                (1.0 + config.pheromone_noise) - (1.0 - config.pheromone_noise),
                self._own_noise, self._others_noise,
            )
        )  # fmt: skip
        return step_args, noise_args

    def step(self, world: Any, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        state = world.state
        rewards = np.empty(len(self.buffers.delivered), dtype=np.float32)
        world.packed_streams()  # up to date with any draw Python made
        floor_changed, deliveries = self._step(
            motion, deposit_level, rewards, IN_PLACE if self.tiled else state.pheromone,
            self.spare_pheromone, self._bundle,
        )  # fmt: skip
        return self._stepped(world, deposit_level, rewards, floor_changed, deliveries)

    def advance(
        self, world: Any, motion: np.ndarray, deposit_level: np.ndarray
    ) -> tuple[StepEvents, dict[str, np.ndarray]]:
        if not self._one_call:
            return self.step(world, motion, deposit_level), self.observe(world)
        rewards = np.empty(len(self.buffers.delivered), dtype=np.float32)
        world.packed_streams()
        fused = self._fresh_readings()
        floor_changed, deliveries = self._advance(
            motion, deposit_level, rewards, world.state.pheromone, self.spare_pheromone,
            self._bundle, *fused,
        )  # fmt: skip
        events = self._stepped(world, deposit_level, rewards, floor_changed, deliveries)
        return events, dict(zip(_FUSED, fused, strict=True))

    def _fresh_readings(self) -> list[np.ndarray]:
        """New arrays for the fused sensors' readings, in kernel order."""
        return [np.empty(shape, dtype) for shape, dtype in self._fused_outputs]

    def _stepped(
        self, world: Any, deposit_level: np.ndarray, rewards: np.ndarray, floor_changed: bool,
        deliveries: int,
    ) -> StepEvents:  # fmt: skip
        """The world's bookkeeping after a compiled step, and the step's events."""
        state, buffers = world.state, self.buffers
        state.step += 1
        world.targets_left -= deliveries
        if self.tiled:
            state.pheromone.advance(state.robot_pos, deposit_level, self.deposit_unit, self.total)
        elif self.spare_pheromone is not IN_PLACE:
            # Double buffering: the new fields were written into the spare stack.
            state.pheromone, self.spare_pheromone = self.spare_pheromone, state.pheromone
        if not (floor_changed or deliveries):
            return StepEvents(rewards, False, 0, self._no_events, self._no_events)
        return StepEvents(
            rewards, floor_changed, deliveries, _frozen(buffers.delivered),
            _frozen(buffers.floor_events),
        )  # fmt: skip

    def observe(self, world: Any) -> dict[str, np.ndarray]:
        state, config = world.state, world.config
        n = state.n_robots
        noise: dict[str, np.ndarray] = {}
        if self._compiled_noise:
            world.packed_streams()
        else:
            noise = draw_noise(self._noisy, config, world.streams.sensors, n)
            self._colour[:] = noise["colour"]
            self._thermal[:] = noise.get("thermal", self._thermal)
            self._own_noise[:] = noise.get("pheromone_own", self._own_noise)
            self._others_noise[:] = noise.get("pheromone_others", self._others_noise)
        fused = self._fresh_readings()
        self._observe(
            _NO_STACK if self.tiled else state.pheromone, self.total, self._bundle, *fused
        )
        if self.tiled:
            tiles = state.pheromone
            read_windows(
                tiles.values, tiles.slots, tiles.count, tiles.tile_map, self.total,
                state.robot_pos, state.robot_heading, self.tables.window, state.solid.shape,
                fused[_OWN].reshape(n, -1), fused[_OTHERS].reshape(n, -1),
            )  # fmt: skip
            if self._own_noise.shape[0]:
                fused[_OWN][:] = sensors.noisy_window(fused[_OWN], self._own_noise)
                fused[_OTHERS][:] = sensors.noisy_window(fused[_OTHERS], self._others_noise)
        readings = dict(zip(_FUSED, fused, strict=True))
        if self._in_kernel_order:
            return readings
        for sensor, shape, dtype in self._separate:
            if sensor.kernel is None:
                readings[sensor.name] = sensor.reference(state, config, noise.get(sensor.name))
            else:
                out = np.empty(shape, dtype=dtype)
                sensor.kernel(
                    self.arrays, noise.get(sensor.name, stepping.NO_NOISE), out.reshape(n, -1)
                )
                readings[sensor.name] = out
        return {name: readings[name] for name in self._order}

    def run_unavailable(self, world: Any) -> str | None:
        """Why :meth:`run` cannot run this world's episodes, or None when it can."""
        if self.tiled:
            return "the pheromone fields are kept in tiles (the compiled loop steps a dense stack)"
        for sensor in self.table:
            if sensor.fused:
                continue
            if sensor.kernel is None:
                return f"sensor {sensor.name!r} has no kernel (its reading is computed in Python)"
            if sensor.noise is not None:
                return f"sensor {sensor.name!r} draws its noise in Python"
        return None

    def run(
        self, world: Any, act: Any, policy_state: tuple, readings: Mapping[str, np.ndarray],
        behaviour_counts: np.ndarray, behaviour_codes: np.ndarray, checked: bool = True,
    ) -> tuple[int, dict[str, np.ndarray], tuple]:  # fmt: skip
        """The episode's remaining steps in one compiled call; see
        :meth:`stigmergy.world.World.run`.

        Returns:
            The outcome (``stepping.COMPLETED`` or ``stepping.TRUNCATED``), the last
            observation, key by key in table order, and the policy's last state.

        Raises:
            stepping.RefusedDecision: a decision was refused (the world is left at the
                step before it).
        """
        state, config = world.state, world.config
        loop = loop_entry_point(act, self.table, len(policy_state))
        buffers = tuple(
            np.array(readings[name], dtype=dtype, order="C", copy=True)
            for name, _, dtype in reading_layouts(self.table, config)
        )
        status = np.zeros(stepping.STATUS_SIZE, dtype=np.int64)
        status[stepping.STEP], status[stepping.LEFT] = state.step, world.targets_left
        status[stepping.ACTIONS] = N_MOTIONS * config.n_deposit_levels
        # Every resource is delivered at most once: room for every delivery there can be.
        log = np.zeros((max(len(state.resource_type), 1), 3), dtype=np.int64)
        world.packed_streams()
        state.pheromone, self.spare_pheromone, policy_state = loop(
            state.pheromone, self.spare_pheromone, self._step_args,
            (self.total, self._noise, self._step_args[2], self._tables), buffers,
            behaviour_counts, behaviour_codes, log, status, config.max_cycles, checked,
            *policy_state,
        )  # fmt: skip
        state.step, world.targets_left = int(status[stepping.STEP]), int(status[stepping.LEFT])
        logged = log[: status[stepping.LOGGED]].tolist()
        world.delivery_log.extend(tuple(row) for row in logged)
        last = dict(zip(self._order, buffers, strict=True))
        if status[stepping.OUTCOME] == stepping.REFUSED:
            fields = (stepping.BAD_ROBOT, stepping.BAD_ACTION, stepping.BAD_CODE, stepping.ACTIONS)
            robot, action, code, n_actions = (int(status[k]) for k in fields)
            why = stepping.refusal(action, code, n_actions, behaviour_counts.shape[1])
            raise stepping.RefusedDecision(robot, state.step + 1, str(why))
        return int(status[stepping.OUTCOME]), last, policy_state


def _frozen(values: np.ndarray) -> np.ndarray:
    """A read-only copy of ``values``."""
    copy = values.copy()
    copy.flags.writeable = False
    return copy


#: The noisy sensors whose draws the compiled observation makes, in table order.
_COMPILED_NOISE = ("colour", "thermal", "pheromone_own", "pheromone_others")

#: The compiled step and observation called from Python: their arguments but the
#: leading ones come in a bundle (:mod:`stigmergy.bundles`), the readings one by one.
_ENTRY_POINTS = """
@njit(cache=CACHE, nogil=True)
def step(motion, level, rewards, fields, spare, bundle):
    return step_world(motion, level, rewards, fields, spare, bundle.physics, bundle.rules,
                      bundle.world, bundle.buffers)


@njit(cache=CACHE, nogil=True)
def observe(fields, total, bundle, {readings}):
    observe_world(fields, total, bundle.noise, bundle.world, bundle.tables, ({readings},))


@njit(cache=CACHE, nogil=True)
def advance(motion, level, rewards, fields, spare, bundle, {readings}):
    physics = bundle.physics
    result = step_world(motion, level, rewards, fields, spare, physics, bundle.rules,
                        bundle.world, bundle.buffers)
    now = spare if spare.shape[0] > 0 else fields  # the stack the physics wrote
    observe_world(now, physics[1], bundle.noise, bundle.world, bundle.tables, ({readings},))
    return result
"""


_LOOP_ENTRY_POINT = """from stigmergy.kernels import WorldArrays
from stigmergy.stepping import NO_NOISE


@njit(nogil=True, inline="always")
def fused(readings):
    return ({fused},)


@njit(nogil=True, inline="always")
def extra(world, readings):
    {extra}


@njit(cache=CACHE, nogil=True)
def run(fields, spare, step_args, observe_args, readings, counts, codes, log, status,
        max_cycles, checked{parameters}):
    policy_state = {state}
    return episode_loop(act, fused, extra, (fields, spare, step_args, observe_args,
                        policy_state, readings, counts, codes, log, status, max_cycles,
                        checked))
"""


@cache
def step_entry_points() -> tuple[Any, Any, Any]:
    """The compiled ``step`` and ``observe`` of :mod:`stigmergy.stepping`, and
    ``advance``, the one then the other, cached on disk under the sources they compile
    (:mod:`stigmergy.jit_cache`)."""
    # The bundle's class keys the module too: its file defines the type the body reads.
    names = {"step_world": stepping.step_world, "observe_world": stepping.observe_world,
             "EngineBundle": bundles.EngineBundle}  # fmt: skip
    body = _ENTRY_POINTS.format(readings=", ".join(f"reading_{k}" for k in range(len(_FUSED))))
    module = jit_cache.compile_module("world_step", body, names)
    return module.step, module.observe, module.advance


def loop_entry_point(act: Any, table: tuple[Sensor, ...], state_size: int) -> Any:
    """The compiled ``run`` of :func:`stigmergy.stepping.episode_loop` with the policy
    step ``act`` (whose state has ``state_size`` members) and the sensors of ``table``.

    ``run`` takes the loop's arguments (see ``episode_loop``) with the policy's state
    last, one member per parameter: numba types a typed List inside a tuple from Python
    in about a millisecond, as an argument of its own at once.

    Raises:
        TypeError: ``act`` (or a sensor's kernel) is not a numba function.
    """
    position = {sensor.name: k for k, sensor in enumerate(table)}
    fused = ", ".join(f"readings[{position[name]}]" for name in _FUSED)
    names = {"act": act, "episode_loop": stepping.episode_loop}
    calls = []
    for k, sensor in enumerate(table):
        if not sensor.fused:
            names[f"sensor_{k}"] = sensor.kernel
            out = f"readings[{k}].reshape((readings[{k}].shape[0], -1))"
            calls.append(f"sensor_{k}(arrays, NO_NOISE, {out})")
    if calls:
        calls.insert(0, "arrays = WorldArrays(*world)")
    members = [f"state_{k}" for k in range(state_size)]
    body = _LOOP_ENTRY_POINT.format(
        fused=fused, extra="\n    ".join(calls) or "pass",
        parameters="".join(f", {m}" for m in members),
        state="(" + "".join(f"{m}, " for m in members) + ")",
    )  # fmt: skip
    function = getattr(act, "py_func", act)
    stem = f"loop_{getattr(function, '__module__', '')}_{getattr(function, '__name__', '')}"
    return jit_cache.compile_module(stem.replace(".", "_"), body, names).run


#: The engines by name.
ENGINES: dict[str, type[FastEngine] | type[ReferenceEngine]] = {
    FastEngine.name: FastEngine,
    ReferenceEngine.name: ReferenceEngine,
}


def check_engine(engine: str) -> None:
    """Raise a ValueError unless ``engine`` names one of :data:`ENGINES`."""
    if engine not in ENGINES:
        raise ValueError(f"engine={engine!r}: must be one of {tuple(ENGINES)}")
