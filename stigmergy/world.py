"""One episode's world: its state, its physics and its random streams.

:meth:`World.step` reads as the outline of a step::

    motions → heat refresh (if the floor changed) → deposits → pheromone physics

and :meth:`World.observe` reads every sensor of every robot at once afterwards
(the paper's "centralised sensor updates"), so no robot acts on stale readings.

Two engines compute the same thing: ``"fast"`` runs the compiled kernels of
:mod:`stigmergy.kernels`, ``"reference"`` the numpy functions of
:mod:`stigmergy.dynamics`, :mod:`stigmergy.pheromone` and :mod:`stigmergy.sensors`,
which define the world and against which the kernels are tested.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stigmergy import kernels, sensors
from stigmergy.config import ForagingConfig
from stigmergy.constants import COLOUR_FULL_SCALE, COLOUR_SIGNATURES
from stigmergy.dynamics import (
    StepEvents,
    apply_motions,
    count_interference,
    initial_state,
    near_goal_mask,
    targets_left,
    type_b_is_target,
)
from stigmergy.generator import generate_layout
from stigmergy.heat import HeatModel
from stigmergy.pheromone import PheromonePhysics, deposit
from stigmergy.types import WorldLayout, WorldState


@dataclass(frozen=True)
class Streams:
    """The episode's independent random streams, split from its seed."""

    world: np.random.Generator
    sensors: np.random.Generator
    tie_break: np.random.Generator

    @classmethod
    def from_seed_sequence(cls, seed: np.random.SeedSequence) -> Streams:
        world, noise, tie_break = (np.random.default_rng(s) for s in seed.spawn(3))
        return cls(world=world, sensors=noise, tie_break=tie_break)


ENGINES = ("fast", "reference")


def check_engine(engine: str) -> None:
    """Raise a ValueError unless ``engine`` is one of :data:`ENGINES`."""
    if engine not in ENGINES:
        raise ValueError(f"engine={engine!r}: must be one of {ENGINES}")


_NO_PRIORITY = np.empty(0, dtype=np.int64)
#: The "no second stack" marker of :func:`stigmergy.kernels.deposit_and_diffuse`.
_IN_PLACE = np.zeros((0, 0, 0), dtype=np.float32)
#: Pheromone stacks up to this size are double-buffered (32 MiB).
DOUBLE_BUFFER_BYTES = 32 * 2**20
_NO_NOISE = np.empty((0, 9), dtype=np.float64)


class World:
    """The state of one episode and the models that advance it.

    Args:
        config: World parameters.
        streams: Random streams of the episode.
        layout: A fixed layout to start from; generated from ``streams.world`` if None.
        engine: ``"fast"`` (compiled kernels) or ``"reference"`` (numpy).
    """

    def __init__(
        self,
        config: ForagingConfig,
        streams: Streams,
        layout: WorldLayout | None = None,
        engine: str = "fast",
    ) -> None:
        check_engine(engine)
        self.engine = engine
        self.config = config
        self.streams = streams
        self.layout = layout if layout is not None else generate_layout(config, streams.world)
        self.state: WorldState = initial_state(self.layout)
        self.heat_model = HeatModel(self.layout.solid, config.heat_radius)
        self.physics = PheromonePhysics(
            self.layout.solid,
            config.diffusion_rate,
            config.evaporation_rate,
            config.pheromone_floor,
        )
        self._refresh_heat()
        #: Cells where a robot counts as crowding a goal (the layout's goal is static).
        self.near_goal = near_goal_mask(self.layout.goal)
        #: Targets not yet delivered; the episode ends when it reaches 0.
        self.targets_left = targets_left(self.state, config)
        if engine == "fast":
            self._prepare_kernels()

    def _prepare_kernels(self) -> None:
        """Scratch buffers and lookup tables of the compiled engine."""
        config, state = self.config, self.state
        self._claim = np.full(state.solid.size, -1, dtype=np.int64)
        self._floor_events = np.zeros(state.n_robots, dtype=np.int64)
        # A second stack makes the physics step fastest; past DOUBLE_BUFFER_BYTES the
        # step runs in place instead, so that large worlds keep one stack in memory.
        self._spare_pheromone = (
            np.zeros_like(state.pheromone)
            if state.pheromone.nbytes <= DOUBLE_BUFFER_BYTES
            else _IN_PLACE
        )
        self._deposit_unit = np.float32(config.deposit_unit)
        self._offsets = (
            sensors.laser_offsets(config.laser_range),
            sensors.thermal_offsets(),
            sensors.thermal_sightlines(),
            sensors.window_offsets(config.pheromone_radius),
        )
        self._window = side = 2 * config.pheromone_radius + 1
        # A large team reads others' pheromone from the sum of all fields, kept by the
        # physics step, rather than from every field at every window cell: the sum adds
        # one streamed add per cell and field, the gather n · k² scattered reads per
        # field, several times dearer each.
        summed = 8 * config.n_robots * side * side > state.solid.size
        self._total = np.zeros(state.solid.shape if summed else (1, 1))

    def step(self, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        """Advance one step.

        Args:
            motion: (n,) int64 motions.
            deposit_level: (n,) int64 deposit levels, 0 … n_deposit_levels − 1.
        """
        if self.engine == "fast":
            return self._step_fast(motion, deposit_level)
        events = apply_motions(self.state, self.config, motion, self.streams.tie_break)
        count_interference(self.state, self.config, motion, self.near_goal)
        self.targets_left = targets_left(self.state, self.config)
        if events.floor_changed:
            self._refresh_heat()
        amount = deposit_level * np.float32(self.config.deposit_unit)
        deposit(self.state.pheromone, self.state.robot_pos, amount)
        self.physics.step(self.state.pheromone)
        return events

    def _step_fast(self, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        state, config = self.state, self.config
        rewards = np.empty(state.n_robots, dtype=np.float32)
        arrays = (
            state.solid, state.goal, state.floor, state.occupancy, state.resource_type,
            state.resource_status, state.robot_pos, state.robot_heading, state.robot_load,
            state.counters, state.blocked, motion,
        )  # fmt: skip
        type_b = config.collect_type_b and type_b_is_target(state, config)
        events = self._floor_events
        changed = kernels.step_robots(*arrays, _NO_PRIORITY, type_b, rewards, self._claim, events)
        if changed == kernels.NEEDS_PRIORITY:
            # Drawn exactly when the reference draws it, so both engines agree.
            priority = self.streams.tie_break.permutation(state.n_robots)
            changed = kernels.step_robots(*arrays, priority, type_b, rewards, self._claim, events)
        kernels.count_interference(
            state.solid, state.occupancy, state.robot_pos, state.robot_heading, state.blocked,
            motion, self.near_goal, self._offsets[0], state.counters,
        )  # fmt: skip
        state.step += 1
        floor_changed, deliveries = changed & 1, changed >> 1
        if floor_changed:
            # Exact updates of the stamps that changed (see stigmergy.heat).
            for robot in np.flatnonzero(events):
                self.heat_model.add(state.heat, state.robot_pos[robot], float(events[robot]))
        self.targets_left -= deliveries
        physics = self.physics
        kernels.deposit_and_diffuse(
            state.pheromone, self._spare_pheromone, state.robot_pos, deposit_level,
            self._deposit_unit, physics.keep, physics.share, physics.floor, self._total,
        )  # fmt: skip
        if self._spare_pheromone is not _IN_PLACE:
            # Double buffering: the new fields were written into the spare stack.
            state.pheromone, self._spare_pheromone = self._spare_pheromone, state.pheromone
        return StepEvents(rewards=rewards, floor_changed=bool(floor_changed), deliveries=deliveries)

    def _observe_fast(self) -> dict[str, np.ndarray]:
        state, config, rng = self.state, self.config, self.streams.sensors
        n, side = state.n_robots, self._window
        # Drawn in the reference's order: colour first, then thermal.
        colour_noise = rng.normal(0.0, config.colour_noise * COLOUR_FULL_SCALE, size=(n, 2))
        if config.thermal_noise:
            thermal_noise = rng.uniform(
                1.0 - config.thermal_noise, 1.0 + config.thermal_noise, size=(n, 9)
            )
        else:
            thermal_noise = _NO_NOISE
        empty = np.empty
        laser, heading, carrying, blocked = (empty((n, 1), dtype=np.int64) for _ in range(4))
        colour = empty((n, 2), dtype=np.float32)
        heat = empty((n, 3, 3), dtype=np.float32)
        own = empty((n, side, side), dtype=np.float32)
        others = empty((n, side, side), dtype=np.float32)
        kernels.read_sensors(
            state.solid, state.occupancy, state.floor, state.goal, state.resource_type,
            state.heat, state.pheromone, state.robot_pos, state.robot_heading,
            state.robot_load, state.blocked, *self._offsets, COLOUR_SIGNATURES,
            colour_noise, thermal_noise, self._total, laser, colour, heat.reshape(n, 9), heading,
            carrying, blocked, own.reshape(n, -1), others.reshape(n, -1),
        )  # fmt: skip
        stage = np.zeros((n, 1), dtype=np.int64)
        if config.collect_type_b and type_b_is_target(state, config):
            stage += 1
        return {
            "laser": laser,
            "colour": colour,
            "thermal": heat,
            "heading": heading,
            "carrying": carrying,
            "blocked": blocked,
            "stage": stage,
            "pheromone_own": own,
            "pheromone_others": others,
        }

    def observe(self) -> dict[str, np.ndarray]:
        """Every robot's sensor readings, one row per robot, in fresh arrays."""
        if self.engine == "fast":
            return self._observe_fast()
        state, config, rng = self.state, self.config, self.streams.sensors
        n = state.n_robots
        own, others = sensors.pheromone_window(state, config.pheromone_radius)
        return {
            "laser": sensors.laser(state, config.laser_range)[:, None],
            "colour": sensors.colour(sensors.surface_under(state), config.colour_noise, rng),
            "thermal": sensors.thermal(state, config.thermal_noise, rng),
            "heading": state.robot_heading.copy()[:, None],
            "carrying": state.carried_type()[:, None],
            "blocked": state.blocked.astype(np.int64)[:, None],
            "stage": np.full((n, 1), int(type_b_is_target(state, config)), dtype=np.int64),
            "pheromone_own": own,
            "pheromone_others": others,
        }

    def _refresh_heat(self) -> None:
        self.state.heat = self.heat_model.field(np.argwhere(self.state.floor >= 0))
