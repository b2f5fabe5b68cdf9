"""One episode's world: its state, its physics and its random streams.

:meth:`World.step` reads as the outline of a step::

    motions → heat refresh (if the floor changed) → deposits → pheromone physics

and :meth:`World.observe` reads every sensor of every robot at once afterwards
(the paper's "centralised sensor updates"), so no robot acts on stale readings.
Both are delegated to the world's engine (:mod:`stigmergy.engines`): ``"fast"``
runs compiled kernels, ``"reference"`` the numpy functions that define the world.
:meth:`World.run` runs the rest of an episode in one compiled call, with a compiled
policy step deciding between the steps (fast engine).

Every step reports its events (:class:`~stigmergy.dynamics.StepEvents`: who delivered
which item, what left or reached the floor), and the world keeps the episode's
deliveries in :attr:`World.delivery_log`, whichever way it was stepped.

The random streams: the fast engine draws its noise, tie-breaks and odometry slips from
packed copies of the PCG64 states of ``streams.sensors``, ``streams.tie_break`` and
``streams.odometry``
(:meth:`World.packed_streams`). Reading :attr:`World.streams` brings the Generators up
to the compiled draws, and the next compiled draw starts from wherever Python's draws
left them, so either side may draw; hold the world, not its ``Streams``, to see them
current.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from stigmergy import draws
from stigmergy.config import ForagingConfig
from stigmergy.dynamics import StepEvents, draw_failures, initial_state, near_goal_mask
from stigmergy.engines import DOUBLE_BUFFER_BYTES, ENGINES, Engine, check_engine
from stigmergy.generator import generate_layout
from stigmergy.heat import HeatModel
from stigmergy.pheromone import PheromonePhysics
from stigmergy.stepping import COMPLETED, TRUNCATED
from stigmergy.tiles import TiledFields, choose_storage
from stigmergy.types import WorldLayout, WorldState

__all__ = ["DOUBLE_BUFFER_BYTES", "ENGINES", "EpisodeRun", "Streams", "World", "check_engine"]


@dataclass(frozen=True)
class Streams:
    """The episode's independent random streams, split from its seed."""

    layout: np.random.Generator  # generates the world's layout
    sensors: np.random.Generator
    tie_break: np.random.Generator
    odometry: np.random.Generator  # the odometry's slips (odometry_drift)
    failures: np.random.Generator  # which robots fail, and when (failure_fraction)

    @classmethod
    def from_seed_sequence(cls, seed: np.random.SeedSequence) -> Streams:
        # The first three children are those of spawn(3): the streams that came first.
        layout, noise, tie_break, odometry, failures = (
            np.random.default_rng(s) for s in seed.spawn(5)
        )
        return cls(layout, noise, tie_break, odometry, failures)

    def packed(self) -> list[np.random.Generator]:
        """The streams compiled code draws from, in the rows of
        :meth:`World.packed_streams`."""
        return [self.sensors, self.tie_break, self.odometry]


class EpisodeRun(NamedTuple):
    """How :meth:`World.run` left the episode."""

    completed: bool  # every target delivered
    truncated: bool  # max_cycles reached first
    readings: dict[str, np.ndarray]  # the last observation, (n, ...) per key, table order
    policy_state: tuple  # the policy's state after its last step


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
        self._streams = streams
        self.layout = layout if layout is not None else generate_layout(config, streams.layout)
        # (3, 6) uint64 — the sensor, tie-break and odometry streams for compiled
        # draws, and whether the Generators are current (Python may draw from them).
        self._packed = np.zeros((3, draws.STATE_COLUMNS), dtype=np.uint64)
        self._generators_current = True
        self.state: WorldState = initial_state(self.layout)
        self.state.works_for[:] = draw_failures(config, streams.failures, self.state.n_robots)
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
        #: ``(step, robot, item type)`` of every delivery so far, in order; the step is
        #: 1-based (the step whose action delivered), robots in index order within it.
        self.delivery_log: list[tuple[int, int, int]] = []
        self.engine: Engine = ENGINES[engine](self)

    @property
    def streams(self) -> Streams:
        """The episode's random streams, brought up to every compiled draw."""
        if not self._generators_current:
            draws.unpack(self._packed, self._streams.packed())
            self._generators_current = True
        return self._streams

    def packed_streams(self) -> np.ndarray:
        """(3, 6) uint64 — the states of ``streams.sensors``, ``streams.tie_break`` and
        ``streams.odometry`` (rows ``stepping.SENSOR_STREAM``, ``TIE_STREAM``,
        ``ODOMETRY_STREAM``) for compiled draws, brought up to every draw Python made;
        the same array object every call."""
        if self._generators_current:
            self._packed[:] = draws.pack(self._streams.packed())
            self._generators_current = False
        return self._packed

    def step(self, motion: np.ndarray, deposit_level: np.ndarray) -> StepEvents:
        """Advance one step.

        Args:
            motion: (n,) int64 motions.
            deposit_level: (n,) int64 deposit levels, 0 … n_deposit_levels − 1.
        """
        return self._logged(self.engine.step(self, motion, deposit_level))

    def advance(
        self, motion: np.ndarray, deposit_level: np.ndarray
    ) -> tuple[StepEvents, dict[str, np.ndarray]]:
        """:meth:`step`, then :meth:`observe`, in one compiled call on the fast engine
        (one call from Python, not two, for an env's step)."""
        events, readings = self.engine.advance(self, motion, deposit_level)
        return self._logged(events), readings

    def _logged(self, events: StepEvents) -> StepEvents:
        """``events``, their deliveries added to the log."""
        if events.deliveries:
            step = self.state.step
            for robot in np.flatnonzero(events.delivered).tolist():
                self.delivery_log.append((step, robot, int(events.delivered[robot])))
        return events

    def run_unavailable(self) -> str | None:
        """Why :meth:`run` cannot run this world, or None when it can: it needs the fast
        engine, dense pheromone fields and sensors that all read in compiled code
        (fused, or a ``kernel`` without a Python noise draw)."""
        return self.engine.run_unavailable(self)

    def run(
        self,
        act: Any,
        policy_state: tuple,
        readings: Mapping[str, np.ndarray],
        behaviour_counts: np.ndarray,
        behaviour_codes: np.ndarray,
        check_decisions: bool = True,
    ) -> EpisodeRun:
        """Run the rest of the episode in one compiled call: each step, the policy step
        decides every robot's action, then the world steps and observes.

        Args:
            act: The policy step, an ``@njit`` function called as ``policy_state =
                act(policy_state, readings, actions_out, codes_out)`` (it returns its
                state: the same arrays, or grown ones): ``readings`` is the tuple of every
                sensor's ``(n, ...)`` reading, in the order of the sensor table
                (:data:`~stigmergy.sensor_table.SENSORS`); it writes ``actions_out``
                (n,) int64 Discrete action ids and ``codes_out`` (n,) int64 behaviour
                codes.
            policy_state: The policy's tuple of arrays, handed from step to step
                (:attr:`EpisodeRun.policy_state` is the last).
            readings: The world's last observation (``observe()`` after the reset or
                the last step), which the first decision reads.
            behaviour_counts: (n, k) int64, incremented at ``[i, code]`` each step.
            behaviour_codes: (n,) int64, the codes of each step (the last step's at
                the end).
            check_decisions: Check every decision before the world takes it (below);
                False only to measure what the check costs (``stigmergy bench``).

        Raises:
            ValueError: the world cannot run compiled (:meth:`run_unavailable`), or
                its episode is over.
            stepping.RefusedDecision: the policy step wrote an action id outside the
                action space or a code outside ``behaviour_counts``' columns, or left
                one unwritten (both are set to -1 before each decision); the world is
                left at the step before it.
            TypeError: ``act`` is not a numba function.
        """
        reason = self.run_unavailable()
        if reason is not None:
            raise ValueError(f"World.run: {reason}")
        if self.targets_left == 0 or self.state.step >= self.config.max_cycles:
            raise ValueError("World.run: the episode is over")
        outcome, last, policy_state = self.engine.run(
            self, act, policy_state, readings, behaviour_counts, behaviour_codes,
            check_decisions,
        )  # fmt: skip
        return EpisodeRun(outcome == COMPLETED, outcome == TRUNCATED, last, policy_state)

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
