"""One episode's world: its state, its physics and its random streams.

:meth:`World.step` reads as the outline of a step::

    motions → heat refresh (if the floor changed) → deposits → pheromone physics

and :meth:`World.observe` reads every sensor of every robot at once afterwards
(the paper's "centralised sensor updates"), so no robot acts on stale readings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stigmergy import sensors
from stigmergy.config import ForagingConfig
from stigmergy.dynamics import StepEvents, apply_motions, initial_state, targets_left
from stigmergy.dynamics import type_b_is_target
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


class World:
    """The state of one episode and the models that advance it.

    Args:
        config: World parameters.
        streams: Random streams of the episode.
        layout: A fixed layout to start from; generated from ``streams.world`` if None.
    """

    def __init__(
        self, config: ForagingConfig, streams: Streams, layout: WorldLayout | None = None
    ) -> None:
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

    def step(self, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        """Advance one step.

        Args:
            motion: (n,) int64 motions.
            deposit_level: (n,) int64 deposit levels, 0 … n_deposit_levels − 1.
        """
        events = apply_motions(self.state, self.config, motion, self.streams.tie_break)
        if events.floor_changed:
            self._refresh_heat()
        amount = deposit_level * np.float32(self.config.deposit_unit)
        deposit(self.state.pheromone, self.state.robot_pos, amount)
        self.physics.step(self.state.pheromone)
        return events

    def observe(self) -> dict[str, np.ndarray]:
        """Every robot's sensor readings, one row per robot, in fresh arrays."""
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

    @property
    def targets_left(self) -> int:
        return targets_left(self.state, self.config)

    def _refresh_heat(self) -> None:
        self.state.heat = self.heat_model.field(np.argwhere(self.state.floor >= 0))
