"""The foraging world as a PettingZoo parallel environment.

## Description
Robots forage in a walled grid (the reactive robot of a Matlab foraging study,
extended to a swarm): type-A resources must be carried to the goal of type A, type-B resources
are to be avoided (or, with ``collect_type_b``, collected after all of A). Every
robot lays its own pheromone, which diffuses and evaporates each step.

This class is a per-robot view: the world is held and stepped by the batched env
(:mod:`stigmergy.batched`), whose arrays it splits into one entry per robot id. Both
give the same trajectories for the same seed; the batched env is the faster one.

## Action Space
``Discrete(6 · n_deposit_levels)``: action ``motion + 6 · deposit_level`` with motion
0 stay, 1 forward, 2 turn left 45°, 3 turn right 45°, 4 grab, 5 drop; deposit
level ``k`` adds ``k · deposit_unit`` pheromone at the robot's cell after it moves.
A ``(motion, deposit_level)`` pair is accepted too.

## Observation Space
A ``Dict`` of sensor readings (see :mod:`stigmergy.spaces`), or one vector of the same
values (``observation_form`` ``"flat"``, ``"normalised"`` in [0, 1], or ``"gymnasium"``,
the order and dtype of ``FlattenObservation``; see :mod:`stigmergy.forms`). The bounds
depend only on the sensors, never on the team or the resources, so one space serves
every world with the same sensors; each robot has its own space objects.

## Action Masks
With ``action_masks=True`` each robot's mask of the actions that can change the world
(:mod:`stigmergy.masks`; int8, 1 = allowed, PettingZoo's convention) is the
``action_mask`` key of its Dict observation, or of its ``infos`` for the vector forms.

## Rewards
+1 to the robot that delivers a target resource to the goal of its type.

## Info
Each robot's ``infos`` entry holds its counters (:data:`stigmergy.counters.COUNTERS`),
``step`` and, with masks in a vector form, ``action_mask``: the same keys at reset and
after every step, so that libraries that take the keys of the first infos for per-step
quantities (TorchRL, BenchMARL) read them right. What every robot knows a priori is the
attribute ``knowledge`` (a :class:`~stigmergy.knowledge.Knowledge`), not an info.

## Starting State
A world generated from the seed of ``reset`` alone (:mod:`stigmergy.generator`),
or a fixed hand-built ``world``; robots face a random cardinal heading.

## Episode End
Termination for every robot once every target is delivered; truncation after
``max_cycles`` steps.

## Arguments
``config`` (a :class:`~stigmergy.config.ForagingConfig`) and/or any of its fields by
name, ``render_mode`` (``"human"``: a pygame window of the paper's panels, see
:mod:`stigmergy.ui.viewer`; ``"rgb_array"``: the same picture as an array; ``"ansi"``:
text), ``observation_form`` (``"dict"``, ``"flat"``, ``"normalised"``, ``"gymnasium"``),
``action_masks`` (bool), ``world`` (a fixed :class:`~stigmergy.types.WorldLayout`).

## Version History
* v0: first release.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from stigmergy.batched import METADATA, BatchedForagingEnv, robot_observation_space
from stigmergy.config import ForagingConfig
from stigmergy.constants import N_MOTIONS
from stigmergy.counters import COUNTERS
from stigmergy.spaces import action_space

if TYPE_CHECKING:
    from stigmergy.ui.viewer import Viewer
    from stigmergy.world import World


#: The types of action ids :func:`decode_actions` takes without a look at their kind.
_PLAIN_IDS = frozenset({int, np.int64, np.int32, np.intp})


def decode_actions(values: list[Any], n_levels: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Motions and deposit levels from integer action ids or (motion, level) pairs.

    Returns:
        (k,) int64 motions, (k,) int64 levels, and whether every action lies in
        ``Discrete(6 · n_levels)`` (or its pairs in range).

    Raises:
        ValueError: for values that are neither (a float that is not whole, a string).
    """
    limit = N_MOTIONS * n_levels
    if all(type(value) in _PLAIN_IDS and 0 <= value < limit for value in values):
        # The common case, action ids in range: no checks left to make. For a few
        # robots, Python's arithmetic costs less than numpy's call of one ufunc.
        if len(values) <= 8:
            motion = np.array([value % N_MOTIONS for value in values], dtype=np.int64)
            return motion, np.array([value // N_MOTIONS for value in values], np.int64), True
        level, motion = np.divmod(np.array(values, dtype=np.int64), N_MOTIONS)
        return motion, level, True
    kinds = set(map(type, values))
    if bool in kinds or np.bool_ in kinds:  # True is an int to numpy, never an action here
        raise ValueError(f"actions must be integers, not booleans; got {values!r}")
    try:
        raw = np.asarray(values)
    except ValueError:  # a mix of ids and pairs: turn every id into its pair
        raw = np.asarray([_as_pair(value) for value in values])
    if raw.dtype.kind == "f" and np.array_equal(raw, np.round(raw)):
        raw = raw.astype(np.int64)
    if raw.dtype.kind not in "iu":
        raise ValueError(
            f"actions must be integers or (motion, deposit_level) pairs of integers; got {values!r}"
        )
    raw = raw.astype(np.int64, copy=False)
    if raw.ndim == 1:
        # Seen as unsigned, a negative id is huge: one reduction checks both ends.
        valid = raw.size == 0 or int(raw.view(np.uint64).max()) < N_MOTIONS * n_levels
        level, motion = np.divmod(raw, N_MOTIONS)
        return motion, level, valid
    if raw.ndim == 2 and raw.shape[1] == 2:
        if any(_has_bool(pair) for pair in values):
            raise ValueError(f"actions must be integers, not booleans; got {values!r}")
        motion, level = raw[:, 0].copy(), raw[:, 1].copy()
        valid = bool(
            ((motion >= 0) & (motion < N_MOTIONS) & (level >= 0) & (level < n_levels)).all()
        )
        return motion, level, valid
    raise ValueError(
        f"actions must be integers or (motion, deposit_level) pairs; got shape {raw.shape}"
    )


def _has_bool(pair: Any) -> bool:
    if isinstance(pair, np.ndarray):
        return pair.dtype.kind == "b"
    return isinstance(pair, list | tuple) and any(type(x) in (bool, np.bool_) for x in pair)


def _as_pair(value: Any) -> tuple[Any, Any] | Any:
    array = np.asarray(value)
    if array.ndim == 0 and array.dtype.kind in "iu":
        level, motion = divmod(int(array), N_MOTIONS)
        return motion, level
    return value


class ForagingParallelEnv(ParallelEnv):
    """PettingZoo parallel adapter: a per-robot view of
    :class:`~stigmergy.batched.BatchedForagingEnv`, which holds the world."""

    metadata = METADATA

    def __init__(self, config: ForagingConfig | None = None, **options: Any) -> None:
        # The keywords are the batched env's (see Arguments above): one definition.
        #: The batched env behind this view: one array per quantity for the whole team.
        self.batched = BatchedForagingEnv(config, **options)
        self.config = self.batched.config
        self.engine = self.batched.engine
        self.render_mode = self.batched.render_mode
        self.observation_form = self.batched.observation_form
        self.action_masks = self.batched.action_masks
        self.fixed_layout = self.batched.fixed_layout
        self.possible_agents = list(self.batched.robot_ids)
        self.agents: list[str] = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._info_keys = (*COUNTERS, "step")
        #: What every robot knows before it senses anything (the same for all of them).
        self.knowledge = self.batched.knowledge
        # Built on first request, then kept: one object per robot, so that seeding one
        # robot's space draws nothing from another's.
        self._observation_spaces: dict[str, spaces.Space] = {}
        self._action_spaces: dict[str, spaces.Discrete] = {}
        self.state_space = self.batched.state_space

    @property
    def world(self) -> World | None:
        """The episode's :class:`~stigmergy.world.World` (None before the first reset)."""
        return self.batched.world

    def observation_space(self, agent: str) -> spaces.Space:
        space = self._observation_spaces.get(agent)
        if space is None:
            self._check_known(agent)
            space = self._observation_spaces[agent] = robot_observation_space(
                self.config, self.observation_form, self.action_masks
            )
        return space

    def action_space(self, agent: str) -> spaces.Discrete:
        space = self._action_spaces.get(agent)
        if space is None:
            self._check_known(agent)
            space = self._action_spaces[agent] = action_space(self.config)
        return space

    def action_mask(self, agent: str) -> np.ndarray:
        """(6 · n_deposit_levels,) int8 — which of ``agent``'s actions can change the
        world now (:mod:`stigmergy.masks`), whether or not ``action_masks`` is on."""
        self._check_known(agent)
        return self.batched.action_mask()[self._index[agent]]

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, Any], dict[str, dict]]:
        """Start an episode; the world depends on ``seed`` alone.

        Without a seed the episode's seed is drawn from the stream of the last
        seeded reset (or from fresh entropy if there was none).
        """
        observations, info = self.batched.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return self._per_robot(observations), self._infos(info)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply one action per live robot; a robot missing from ``actions`` stays put."""
        if self.world is None:
            raise RuntimeError("call reset() before step(), render() or state()")
        motion, level = self._parse_actions(actions)
        observations, rewards, terminated, truncated, info = self.batched.advance(motion, level)
        acting = self.agents  # every robot acts until all finish together
        finished, cut_short = bool(terminated[0]), bool(truncated[0])
        per_robot = (
            self._per_robot(observations),
            dict(zip(acting, rewards.tolist(), strict=True)),
            dict.fromkeys(acting, finished),
            dict.fromkeys(acting, cut_short),
            self._infos(info),
        )
        if finished or cut_short:
            self.agents = []
        return per_robot

    def render(self) -> str | np.ndarray | None:
        """The world in ``render_mode``: a window (``"human"``, returns None), an
        (height, width, 3) uint8 array of the same picture, or text (``"ansi"``)."""
        return self.batched.render()

    def annotate(self, behaviours: dict[str, str]) -> None:
        """Label what each robot's policy is doing, for the status panel.

        Args:
            behaviours: ``robot_id → label`` (e.g. ``"return to goal"``), usually each
                policy's ``behaviour`` after its ``act``. The labels hold until the next
                call or the next ``reset``.
        """
        self.batched.annotate(behaviours)

    @property
    def viewer(self) -> Viewer:
        """The :class:`~stigmergy.ui.viewer.Viewer` behind ``"human"`` and ``"rgb_array"``;
        built on first use (needs pygame). Its ``selected`` and ``overlay`` pick the
        robot and the pheromone shown."""
        return self.batched.viewer

    def close(self) -> None:
        self.batched.close()

    def state(self) -> np.ndarray:
        """(6, H, W) int16 global state; see :func:`stigmergy.render.state_channels`."""
        return self.batched.state()

    def pheromone_fields(self) -> np.ndarray:
        """(n_robots, height, width) float32 copy of every robot's field, arena only."""
        return self.batched.pheromone_fields()

    # -- helpers ---------------------------------------------------------------------

    def _check_known(self, agent: str) -> None:
        if agent not in self._index:
            raise KeyError(
                f"unknown robot {agent!r}; robots are robot_0 … robot_{self.config.n_robots - 1}"
            )

    def _parse_actions(self, actions: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """(n,) motions and deposit levels; raises before anything changes."""
        if not self.agents:
            raise RuntimeError("the episode is over; call reset() to start another")
        if not isinstance(actions, dict):
            raise TypeError(f"actions={actions!r}: must be a dict robot_id → action")
        n = self.config.n_robots
        robots = list(actions)
        if robots == self.agents and len(robots) == n:
            index = None  # every robot, in order: the common case
        else:
            for agent in robots:
                self._check_known(agent)
                if agent not in self.agents:
                    raise ValueError(f"{agent} has finished its episode and takes no action")
            index = np.fromiter((self._index[a] for a in robots), dtype=np.int64, count=len(robots))
        n_levels = self.config.n_deposit_levels
        motion, level, valid = decode_actions(list(actions.values()), n_levels)
        if not valid:
            bad = (level < 0) | (level >= self.config.n_deposit_levels)
            bad |= (motion < 0) | (motion >= N_MOTIONS)
            agent = robots[int(np.argmax(bad))]
            n_actions = N_MOTIONS * n_levels
            raise ValueError(
                f"action {actions[agent]!r} of {agent} is outside Discrete({n_actions}): give "
                f"an integer 0…{n_actions - 1} or a (motion, deposit_level) pair "
                f"with motion 0…{N_MOTIONS - 1} and level 0…{self.config.n_deposit_levels - 1}"
            )
        if index is None:
            return motion, level
        every_motion = np.zeros(n, dtype=np.int64)
        every_level = np.zeros(n, dtype=np.int64)
        every_motion[index], every_level[index] = motion, level
        return every_motion, every_level

    def _per_robot(self, batch: dict[str, np.ndarray] | np.ndarray) -> dict[str, Any]:
        """Each robot's row of the batched observations, keyed by robot id."""
        agents = self.possible_agents
        if self.observation_form != "dict":
            return dict(zip(agents, batch, strict=True))
        if len(agents) < 16:
            return {agent: {k: v[i] for k, v in batch.items()} for i, agent in enumerate(agents)}
        # For teams, splitting each batch into rows in C beats indexing per robot.
        keys = tuple(batch)
        rows = zip(*(list(batch[key]) for key in keys), strict=True)
        return {
            agent: dict(zip(keys, row, strict=True))
            for agent, row in zip(agents, rows, strict=True)
        }

    def _infos(self, info: dict[str, Any]) -> dict[str, dict]:
        keys, step = self._info_keys, int(info["step"][0])
        infos = {
            agent: dict(zip(keys, [*row, step], strict=True))
            for agent, row in zip(self.possible_agents, info["counters"].tolist(), strict=True)
        }
        if "action_mask" in info:
            for robot_info, mask in zip(infos.values(), info["action_mask"], strict=True):
                robot_info["action_mask"] = mask
        return infos
