"""One episode's world: its state, its physics and its random streams.

:meth:`World.step` reads as the outline of a step::

    motions → heat refresh (if the floor changed) → deposits → pheromone physics

and :meth:`World.observe` reads every sensor of every robot at once afterwards
(the paper's "centralised sensor updates"), so no robot acts on stale readings.
Both are delegated to the world's engine (:mod:`stigmergy.engines`): ``"fast"``
runs compiled kernels, ``"reference"`` the numpy functions that define the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stigmergy.config import ForagingConfig
from stigmergy.dynamics import StepEvents, initial_state, near_goal_mask
from stigmergy.engines import DOUBLE_BUFFER_BYTES, ENGINES, Engine, check_engine
from stigmergy.generator import generate_layout
from stigmergy.heat import HeatModel
from stigmergy.pheromone import PheromonePhysics
from stigmergy.tiles import TiledFields, choose_storage
from stigmergy.types import WorldLayout, WorldState

__all__ = ["DOUBLE_BUFFER_BYTES", "ENGINES", "Streams", "World", "check_engine"]


@dataclass(frozen=True)
class Streams:
    """The episode's independent random streams, split from its seed."""

    layout: np.random.Generator  # generates the world's layout
    sensors: np.random.Generator
    tie_break: np.random.Generator

    @classmethod
    def from_seed_sequence(cls, seed: np.random.SeedSequence) -> Streams:
        layout, noise, tie_break = (np.random.default_rng(s) for s in seed.spawn(3))
        return cls(layout=layout, sensors=noise, tie_break=tie_break)


class World:
    """The state of one episode and the models that advance it.

    Args:
        config: World parameters.
        streams: Random streams of the episode.
        layout: A fixed layout to start from; generated from ``streams.layout`` if None.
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
        self.config = config
        self.streams = streams
        self.layout = layout if layout is not None else generate_layout(config, streams.layout)
        self.state: WorldState = initial_state(self.layout)
        # The reference engine keeps the numpy stamps that define the shadows.
        self.heat_model = HeatModel(
            self.layout.solid, config.heat_radius, compiled=engine != "reference"
        )
        self.physics = PheromonePhysics(
            self.layout.solid,
            config.diffusion_rate,
            config.evaporation_rate,
            config.pheromone_floor,
        )
        # Every resource starts on the floor, so the heat of the layout's resources is
        # the field refresh_heat() would sum (in another order: the sums are exact).
        self.state.heat = self.heat_model.field(self.layout.resource_pos)
        #: ``"dense"`` or ``"tiled"``: how the pheromone fields are kept.
        self.storage = _storage(config, engine)
        if self.storage == "tiled":
            # The same zero fields, in tiles; the dense stack was never touched.
            self.state.pheromone = TiledFields(
                self.state.n_robots, self.layout.shape, self.physics.keep, self.physics.share,
                self.physics.flush_below,
            )  # fmt: skip
        #: Cells where a robot counts as crowding a goal (the layout's goal is static).
        self.near_goal = near_goal_mask(self.layout.goal)
        #: Targets not yet delivered; the episode ends when it reaches 0.
        self.targets_left = config.n_targets
        self.engine: Engine = ENGINES[engine](self)

    def step(self, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        """Advance one step.

        Args:
            motion: (n,) int64 motions.
            deposit_level: (n,) int64 deposit levels, 0 … n_deposit_levels − 1.
        """
        return self.engine.step(self, motion, deposit_level)

    def observe(self) -> dict[str, np.ndarray]:
        """Every robot's sensor readings, one row per robot, in fresh arrays, in the
        order of :data:`~stigmergy.sensor_table.SENSORS`."""
        return self.engine.observe(self)

    def refresh_heat(self) -> None:
        """Recompute the heat field from the resources lying on the floor."""
        self.state.heat = self.heat_model.field(np.argwhere(self.state.resource_at >= 0))


def _storage(config: ForagingConfig, engine: str) -> str:
    """The storage of the fields: the reference engine defines the world on the stack."""
    if engine == "fast":
        return choose_storage(config)
    if config.pheromone_storage == "tiled":
        raise ValueError(
            f"pheromone_storage='tiled': needs engine='fast', not {engine!r} (the reference "
            "engine keeps the dense stack)"
        )
    return "dense"
