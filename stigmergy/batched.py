"""The foraging world with one array per quantity for the whole team: the fast API.

## Description
The same world as :mod:`stigmergy.env` — the same config, seeds, physics and sensors —
without a dict per robot: every step takes one array of actions and returns one array
per observation key, reward and flag, with a row per robot, in the order of
``robot_ids`` (``robot_0 … robot_{n-1}``). No step runs Python per robot, so a team's
step costs what its kernels cost (compare MAgent2's native batched API and VMAS's
batched tensors). The PettingZoo env (:class:`~stigmergy.env.ForagingParallelEnv`) is
a per-robot view built on this one: for the same seed and actions the two give the
same trajectories.

A batch policy with a compiled step can hand the rest of an episode to the world:
:meth:`BatchedForagingEnv.run` runs it in one compiled call
(:meth:`stigmergy.world.World.run`), and the env is left in the final state.

## Action Space
``actions`` is an ``(n_robots,)`` integer array of ids of ``Discrete(6 ·
n_deposit_levels)``, ``motion + 6 · deposit_level`` (see :mod:`stigmergy.env`); a
value out of range raises a ``ValueError`` naming the robot. ``action_space`` is one
robot's ``Discrete``.

## Observation Space
With ``observation_form="dict"``, a dict ``key → (n_robots, ...)`` array with the keys,
dtypes and values of the Dict observation (:mod:`stigmergy.spaces`); with a vector form
one ``(n_robots, D)`` array (:mod:`stigmergy.forms`). ``observation_space`` is one
robot's space. Every array is fresh, never a view of the world.

## Action Masks
With ``action_masks=True`` the ``(n_robots, 6 · n_deposit_levels)`` int8 masks
(:mod:`stigmergy.masks`) are the observation's ``action_mask`` key (dict form) or the
info's (vector forms).

## Rewards
``(n_robots,)`` float32: +1 to each robot that delivers a target resource.

## Info
A dict of arrays with a row per robot, with the same keys at reset and after every
step: ``counters``, ``(n_robots, len(COUNTERS))`` int64 in the column order of
:data:`stigmergy.counters.COUNTERS`; ``step``, ``(n_robots,)`` int64, the steps taken.
What every robot knows before it senses anything is no per-step quantity and lives in
the attribute ``knowledge`` (a :class:`~stigmergy.knowledge.Knowledge`), not in the info.

## Episode End
``terminated`` (every robot, once every target is delivered) and ``truncated`` (after
``max_cycles`` steps) are ``(n_robots,)`` bool arrays; after either, ``step`` refuses
until the next ``reset``.

## Arguments
Those of :func:`stigmergy.parallel_env`: ``config`` and/or its fields by name,
``render_mode``, ``observation_form``, ``action_masks``, ``world``, ``engine``.

## Version History
* v0: first release.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

from stigmergy import masks
from stigmergy import render as rendering
from stigmergy.config import ForagingConfig
from stigmergy.constants import N_MOTIONS, N_STATE_CHANNELS
from stigmergy.forms import OBSERVATION_FORMS, encode, vector_space
from stigmergy.knowledge import Knowledge
from stigmergy.pheromone import dense_stack
from stigmergy.spaces import action_space, observation_space
from stigmergy.types import WorldLayout
from stigmergy.world import EpisodeRun, Streams, World, check_engine

if TYPE_CHECKING:
    from stigmergy.ui.viewer import Viewer

METADATA = {
    "name": "stigmergy_foraging_v0",
    "render_modes": ["human", "rgb_array", "ansi"],
    "render_fps": 10,
    "is_parallelizable": True,
}


def robot_observation_space(
    config: ForagingConfig, observation_form: str, with_masks: bool
) -> spaces.Space:
    """A new space object for one robot's observation in ``observation_form``."""
    readings = observation_space(config)
    if observation_form != "dict":
        return vector_space(observation_form, readings)
    if not with_masks:
        return readings
    n_actions = N_MOTIONS * config.n_deposit_levels
    mask = spaces.Box(0, 1, shape=(n_actions,), dtype=np.int8)
    return spaces.Dict({**readings.spaces, "action_mask": mask})


def episode_streams(
    seed: int | None, seeder: np.random.Generator | None
) -> tuple[Streams, np.random.Generator]:
    """The random streams of an episode reset with ``seed``, and the seeder of the next
    episode reset without one: with no seed, the episode's is drawn from ``seeder`` (the
    last one returned), or from fresh entropy if there is none."""
    if seed is not None:
        episode_seed = np.random.SeedSequence(seed)
    elif seeder is not None:
        episode_seed = np.random.SeedSequence(int(seeder.integers(2**63)))
    else:
        episode_seed = np.random.SeedSequence()
    world_seed, next_seed = episode_seed.spawn(2)
    return Streams.from_seed_sequence(world_seed), np.random.default_rng(next_seed)


class BatchedForagingEnv:
    """The foraging world stepped for all robots at once; see the module docstring."""

    metadata = METADATA

    def __init__(
        self,
        config: ForagingConfig | None = None,
        *,
        render_mode: str | None = None,
        observation_form: str = "dict",
        action_masks: bool = False,
        world: WorldLayout | None = None,
        engine: str = "fast",
        **world_params: Any,
    ) -> None:
        if config is not None and not isinstance(config, ForagingConfig):
            raise TypeError(
                f"config={config!r}: must be a ForagingConfig (or pass its fields by name)"
            )
        if world is not None and not isinstance(world, WorldLayout):
            raise TypeError(
                f"world={world!r}: must be a WorldLayout (see stigmergy.fixtures.world_from_ascii)"
            )
        base = config if config is not None else ForagingConfig()
        self.config = base.replace(**world_params) if world_params else base
        if render_mode is not None and render_mode not in METADATA["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r}: must be one of {METADATA['render_modes']}"
            )
        if observation_form not in OBSERVATION_FORMS:
            raise ValueError(
                f"observation_form={observation_form!r}: must be one of {OBSERVATION_FORMS}"
            )
        if world is not None and len(world.robot_pos) != self.config.n_robots:
            raise ValueError(
                f"the fixed world has {len(world.robot_pos)} robots; "
                f"n_robots={self.config.n_robots}"
            )
        check_engine(engine)  # here, not at the first reset
        self.engine = engine
        self.render_mode = render_mode
        self.observation_form = observation_form
        self.action_masks = bool(action_masks)
        self.fixed_layout = world
        self.n_robots = self.config.n_robots
        self.n_actions = N_MOTIONS * self.config.n_deposit_levels
        self.robot_ids = tuple(f"robot_{i}" for i in range(self.n_robots))
        self.possible_agents = list(self.robot_ids)
        #: One robot's spaces, built once.
        self.observation_space = robot_observation_space(
            self.config, observation_form, self.action_masks
        )
        self.action_space = action_space(self.config)
        h, w = self.config.height + 2, self.config.width + 2
        self.state_space = spaces.Box(
            0, max(self.n_robots, 7), (N_STATE_CHANNELS, h, w), dtype=np.int16
        )
        #: What every robot of this world knows a priori (the same for all of them).
        self.knowledge = Knowledge.from_config(self.config)
        self.world: World | None = None
        #: Whether the episode has ended (terminated or truncated); reset starts another.
        self.episode_over = True
        self._readings = observation_space(self.config)
        self._seeder: np.random.Generator | None = None
        self._viewer: Viewer | None = None
        self._behaviours: tuple[World | None, dict[str, str]] = (None, {})

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray] | np.ndarray, dict[str, Any]]:
        """Start an episode; the world depends on ``seed`` alone.

        Without a seed the episode's seed is drawn from the stream of the last
        seeded reset (or from fresh entropy if there was none).

        Returns:
            The observations and the info (module docstring).
        """
        streams, self._seeder = episode_streams(seed, self._seeder)
        self.world = World(self.config, streams, self.fixed_layout, self.engine)
        self.episode_over = False
        return self._observations(), self._info()

    def step(
        self, actions: np.ndarray
    ) -> tuple[dict[str, np.ndarray] | np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Apply one action id per robot.

        Args:
            actions: (n_robots,) integer ids of ``Discrete(6 · n_deposit_levels)``.

        Returns:
            observations, (n_robots,) float32 rewards, (n_robots,) bool terminated and
            truncated, and the info (module docstring).

        Raises:
            ValueError: naming the first robot whose action is out of range, or the
                shape or dtype of ``actions``; nothing has changed then.
        """
        self._require_running()
        ids = self._check_actions(actions)
        level, motion = np.divmod(ids, N_MOTIONS)
        return self.advance(motion, level)

    def advance(
        self, motion: np.ndarray, deposit_level: np.ndarray
    ) -> tuple[dict[str, np.ndarray] | np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """:meth:`step` from actions already split and checked.

        Args:
            motion: (n_robots,) int64 motions, 0 … 5.
            deposit_level: (n_robots,) int64 levels, 0 … n_deposit_levels − 1.
        """
        world = self._require_running()
        events, readings = world.advance(motion, deposit_level)
        finished = world.targets_left == 0
        truncated = not finished and world.state.step >= self.config.max_cycles
        observations = self._observations(readings)
        info = self._info()
        self.episode_over = finished or truncated
        if self.render_mode == "human":
            self.render()  # a window follows the episode without render() calls
        n = self.n_robots
        # np.ones / np.zeros: np.full costs several times more for a handful of robots.
        return (
            observations,
            events.rewards,
            (np.ones if finished else np.zeros)(n, dtype=bool),
            (np.ones if truncated else np.zeros)(n, dtype=bool),
            info,
        )

    def run(
        self,
        act: Any,
        policy_state: tuple,
        observations: dict[str, np.ndarray],
        behaviour_counts: np.ndarray,
        behaviour_codes: np.ndarray,
    ) -> EpisodeRun:
        """Run the rest of the episode in one compiled call, a compiled policy step
        deciding every robot's action (:meth:`stigmergy.world.World.run`, which documents
        the arguments); the episode is over afterwards.

        Args:
            observations: The last observations this env returned (dict form).

        Raises:
            ValueError: the world cannot run compiled (the reason is named), or the
                observations are not in the dict form.
        """
        world = self._require_running()
        if self.observation_form != "dict":
            raise ValueError(f"run() needs observation_form='dict', not {self.observation_form!r}")
        run = world.run(act, policy_state, observations, behaviour_counts, behaviour_codes)
        self.episode_over = True
        if self.render_mode == "human":
            self.render()
        return run

    def action_mask(self) -> np.ndarray:
        """(n_robots, 6 · n_deposit_levels) int8 — which actions can change the world
        now (:mod:`stigmergy.masks`), whether or not ``action_masks`` is on."""
        return masks.action_masks(self._require_world().state, self.config)

    def render(self) -> str | np.ndarray | None:
        """The world in ``render_mode``: a window (``"human"``, returns None), an
        (height, width, 3) uint8 array of the same picture, or text (``"ansi"``)."""
        if self.render_mode is None:
            return None
        world = self._require_world()
        if self.render_mode == "ansi":
            return rendering.ansi(world.state)
        labels_world, labels = self._behaviours
        behaviours = labels if labels_world is world else {}
        if self.render_mode == "human":
            self.viewer.show(world.state, behaviours)
            return None
        return self.viewer.frame(world.state, behaviours)

    def annotate(self, behaviours: dict[str, str]) -> None:
        """Label what each robot's policy is doing, for the status panel.

        Args:
            behaviours: ``robot_id → label`` (e.g. ``"return to goal"``). The labels
                hold until the next call or the next ``reset``.
        """
        self._behaviours = (self.world, {str(k): str(v) for k, v in behaviours.items()})

    @property
    def viewer(self) -> Viewer:
        """The :class:`~stigmergy.ui.viewer.Viewer` behind ``"human"`` and ``"rgb_array"``;
        built on first use (needs pygame)."""
        if self._viewer is None:
            from stigmergy.ui.viewer import Viewer

            self._viewer = Viewer(
                self.config, window=self.render_mode == "human", fps=METADATA["render_fps"]
            )
        return self._viewer

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def state(self) -> np.ndarray:
        """(6, H, W) int16 global state; see :func:`stigmergy.render.state_channels`."""
        return rendering.state_channels(self._require_world().state)

    def pheromone_fields(self) -> np.ndarray:
        """(n_robots, height, width) float32 copy of every robot's field, arena only."""
        return dense_stack(self._require_world().state.pheromone)[:, 1:-1, 1:-1].copy()

    # -- helpers ---------------------------------------------------------------------

    def _require_world(self) -> World:
        if self.world is None:
            raise RuntimeError("call reset() before step(), render() or state()")
        return self.world

    def _require_running(self) -> World:
        if self.episode_over:  # True until the first reset, so one test serves both
            self._require_world()
            raise RuntimeError("the episode is over; call reset() to start another")
        return self.world  # type: ignore[return-value]

    def _check_actions(self, actions: Any) -> np.ndarray:
        """(n,) int64 action ids, or a one-line ValueError about the first bad one."""
        ids = np.asarray(actions)
        n = self.n_robots
        if ids.shape != (n,):
            raise ValueError(
                f"actions must be one action id per robot, shape ({n},); got shape {ids.shape}"
            )
        if ids.dtype.kind not in "iu":  # booleans and floats are never action ids
            raise ValueError(f"actions must be integer action ids; got dtype {ids.dtype}")
        ids = ids.astype(np.int64, copy=False)
        # Seen as unsigned, a negative id is huge: one reduction checks both ends.
        if n and int(ids.view(np.uint64).max()) >= self.n_actions:
            robot = int(np.argmax((ids < 0) | (ids >= self.n_actions)))
            raise ValueError(
                f"action {np.asarray(actions)[robot]} of robot {robot} ({self.robot_ids[robot]})"
                f" is outside Discrete({self.n_actions}): give an integer 0…{self.n_actions - 1}"
            )
        return ids

    def _observations(
        self, batch: dict[str, np.ndarray] | None = None
    ) -> dict[str, np.ndarray] | np.ndarray:
        """The observations of ``batch`` (the world's readings; read now when None)."""
        if batch is None:
            batch = self._require_world().observe()
        if self.observation_form != "dict":
            return encode(self.observation_form, batch, self._readings)
        if self.action_masks:
            batch["action_mask"] = self.action_mask()
        return batch

    def _info(self) -> dict[str, Any]:
        state = self._require_world().state
        step = np.empty(self.n_robots, dtype=np.int64)
        step.fill(state.step)
        info: dict[str, Any] = {"counters": state.counters.copy(), "step": step}
        if self.action_masks and self.observation_form != "dict":
            info["action_mask"] = self.action_mask()
        return info
