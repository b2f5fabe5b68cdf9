"""The two engines that advance and observe a :class:`~stigmergy.world.World`.

An engine is chosen by name (:data:`ENGINES`) and built once per world, holding
its own buffers. Both compute the same thing: ``"reference"`` runs the numpy
functions of :mod:`stigmergy.dynamics`, :mod:`stigmergy.pheromone` and the
references of :mod:`stigmergy.sensor_table`, which define the world; ``"fast"``
runs the compiled kernels of :mod:`stigmergy.kernels`, which tests hold equal to
them. Both draw their random numbers at the same points, in the same order.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from stigmergy import kernels, sensors
from stigmergy.constants import COLOUR_SIGNATURES
from stigmergy.dynamics import (
    StepEvents,
    apply_motions,
    count_interference,
    targets_left,
    type_b_is_target,
)
from stigmergy.pheromone import deposit
from stigmergy.sensor_table import SENSORS, Sensor, draw_noise, reading_layouts
from stigmergy.tiles import TiledFields, read_windows

if TYPE_CHECKING:
    from stigmergy.world import World

_NO_PRIORITY = np.empty(0, dtype=np.int64)
#: The "no second stack" marker of :func:`stigmergy.kernels.deposit_and_diffuse`.
IN_PLACE = np.zeros((0, 0, 0), dtype=np.float32)
#: Pheromone stacks up to this size are double-buffered (32 MiB).
DOUBLE_BUFFER_BYTES = 32 * 2**20
_NO_NOISE = np.empty((0, 9), dtype=np.float64)
_NO_KERNEL_NOISE = np.empty((0, 0), dtype=np.float64)
_FUSED = kernels.SensorReadings._fields
#: The "windows read elsewhere" marker of :func:`stigmergy.kernels.read_sensors`.
_NO_STACK = np.zeros((0, 1, 1), dtype=np.float32)
_OWN, _OTHERS = _FUSED.index("pheromone_own"), _FUSED.index("pheromone_others")


class Engine(Protocol):
    """How a world takes a step and reads its sensors."""

    name: str

    def step(self, world: World, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        """Advance ``world`` one step: motions, heat, deposits, pheromone physics."""
        ...

    def observe(self, world: World) -> dict[str, np.ndarray]:
        """Every robot's readings of every sensor, one row per robot, in fresh arrays."""
        ...


class ReferenceEngine:
    """The numpy definition of the world."""

    name = "reference"

    def __init__(self, world: World, table: tuple[Sensor, ...] = SENSORS) -> None:
        self.table = table

    def step(self, world: World, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        state, config = world.state, world.config
        events = apply_motions(state, config, motion, world.streams.tie_break)
        count_interference(state, config, motion, world.near_goal)
        world.targets_left = targets_left(state, config)
        if events.floor_changed:
            world.refresh_heat()
        amount = deposit_level * np.float32(config.deposit_unit)
        deposit(state.pheromone, state.robot_pos, amount)
        world.physics.step(state.pheromone)
        return events

    def observe(self, world: World) -> dict[str, np.ndarray]:
        state, config = world.state, world.config
        noise = draw_noise(self.table, config, world.streams.sensors, state.n_robots)
        return {s.name: s.reference(state, config, noise.get(s.name)) for s in self.table}


class FastEngine:
    """The compiled kernels, with the buffers and lookup tables they need."""

    name = "fast"

    def __init__(self, world: World, table: tuple[Sensor, ...] = SENSORS) -> None:
        config, state = world.config, world.state
        self.table = table
        self.arrays = kernels.WorldArrays(
            state.solid, state.goal, state.resource_at, state.occupancy, state.resource_type,
            state.resource_status, state.robot_pos, state.robot_heading, state.robot_load,
            state.counters, state.blocked, state.heat,
        )  # fmt: skip
        n = state.n_robots
        self.buffers = kernels.StepBuffers(
            claim=np.full(state.solid.size, -1, dtype=np.int64),
            floor_events=np.zeros(n, dtype=np.int64),
            target=np.empty(n, dtype=np.int64),
            heading=np.empty(n, dtype=np.int64),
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
        # The built-in table is read whole by read_sensors, already in its order.
        self._in_kernel_order = self._order == _FUSED
        self._noisy = tuple(s for s in table if s.noise is not None)
        # Flattened once: the kernels take their named tuples as trailing arrays.
        self._step_arrays = (*self.arrays, *self.buffers)
        self._sensor_arrays = (*self.arrays, *self.tables)

    def step(self, world: World, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        state, config, buffers = world.state, world.config, self.buffers
        rewards = np.empty(state.n_robots, dtype=np.float32)
        type_b = config.collect_type_b and type_b_is_target(state, config)
        tables = (world.near_goal, self.tables.laser)
        needs_priority, floor_changed, deliveries = kernels.step_robots(
            motion, _NO_PRIORITY, type_b, rewards, *tables, *self._step_arrays
        )
        if needs_priority:
            # Drawn exactly when the reference draws it, so both engines agree.
            priority = world.streams.tie_break.permutation(state.n_robots)
            _, floor_changed, deliveries = kernels.step_robots(
                motion, priority, type_b, rewards, *tables, *self._step_arrays
            )
        state.step += 1
        if floor_changed:
            # Exact updates of the stamps that changed (see stigmergy.heat).
            events = buffers.floor_events
            changed = np.flatnonzero(events)
            world.heat_model.add_many(state.heat, state.robot_pos[changed], events[changed])
        world.targets_left -= deliveries
        physics = world.physics
        if self.tiled:
            state.pheromone.advance(state.robot_pos, deposit_level, self.deposit_unit, self.total)
            return StepEvents(rewards=rewards, floor_changed=floor_changed, deliveries=deliveries)
        kernels.deposit_and_diffuse(
            state.pheromone, self.spare_pheromone, self.live_fields, state.robot_pos,
            deposit_level, self.deposit_unit, physics.keep, physics.share, physics.flush_below,
            self.total,
        )  # fmt: skip
        if self.spare_pheromone is not IN_PLACE:
            # Double buffering: the new fields were written into the spare stack.
            state.pheromone, self.spare_pheromone = self.spare_pheromone, state.pheromone
        return StepEvents(rewards=rewards, floor_changed=floor_changed, deliveries=deliveries)

    def observe(self, world: World) -> dict[str, np.ndarray]:
        state, config = world.state, world.config
        n = state.n_robots
        noise = draw_noise(self._noisy, config, world.streams.sensors, n)
        fused = [np.empty(shape, dtype=dtype) for shape, dtype in self._fused_outputs]
        kernels.read_sensors(
            _NO_STACK if self.tiled else state.pheromone, self.total, noise["colour"],
            noise.get("thermal", _NO_NOISE), int(type_b_is_target(state, config)),
            *self._sensor_arrays, *fused,
        )  # fmt: skip
        if self.tiled:
            tiles = state.pheromone
            read_windows(
                tiles.values, tiles.slots, tiles.count, tiles.tile_map, self.total,
                state.robot_pos, state.robot_heading, self.tables.window, state.solid.shape,
                fused[_OWN].reshape(n, -1), fused[_OTHERS].reshape(n, -1),
            )  # fmt: skip
        readings = dict(zip(_FUSED, fused, strict=True))
        if self._in_kernel_order:
            return readings
        for sensor, shape, dtype in self._separate:
            if sensor.kernel is None:
                readings[sensor.name] = sensor.reference(state, config, noise.get(sensor.name))
            else:
                out = np.empty(shape, dtype=dtype)
                sensor.kernel(
                    self.arrays, noise.get(sensor.name, _NO_KERNEL_NOISE), out.reshape(n, -1)
                )
                readings[sensor.name] = out
        return {name: readings[name] for name in self._order}


#: The engines by name.
ENGINES: dict[str, type[FastEngine] | type[ReferenceEngine]] = {
    FastEngine.name: FastEngine,
    ReferenceEngine.name: ReferenceEngine,
}


def check_engine(engine: str) -> None:
    """Raise a ValueError unless ``engine`` names one of :data:`ENGINES`."""
    if engine not in ENGINES:
        raise ValueError(f"engine={engine!r}: must be one of {tuple(ENGINES)}")
