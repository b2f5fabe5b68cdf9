"""Teams as a Stable-Baselines3 ``VecEnv``: every robot of one or more worlds is one
sub-environment, so one network learns from, and drives, every robot.

## Description
``TeamVecEnv(n_worlds, **world)`` holds ``n_worlds`` batched worlds
(:class:`~stigmergy.batched.BatchedForagingEnv`, the same keywords as
:func:`stigmergy.parallel_env`) and steps each in one call for its whole team. Its
sub-environments are the robots in order: world 0's ``robot_0 … robot_{n-1}``, then
world 1's, and so on, ``num_envs = n_worlds · n_robots``. It needs the ``rl`` extra.

It is what SuperSuit's ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` build,
with what SB3 and SB3-Contrib ask of a ``VecEnv`` that those lack: ``seed()`` (so
``PPO(..., seed=s)`` works) and the action masks (``action_masks()``,
``env_method("action_masks")`` and ``has_attr("action_masks")``, what ``MaskablePPO``
reads).

## Observation and Action Spaces
One robot's spaces: the ``Box`` of a vector ``observation_form`` (``"flat"`` by
default, :mod:`stigmergy.forms`) and ``Discrete(6 · n_deposit_levels)``. Observations
are ``(num_envs, D)`` arrays, actions ``(num_envs,)`` action ids.

## Action Masks
``action_masks()`` is the ``(num_envs, 6 · n_deposit_levels)`` bool array of the actions
that can change the world now (:mod:`stigmergy.masks`), for the observations last
returned; ``env_method("action_masks")`` gives the same rows as a list.

## Rewards and Episode End
Each robot's reward, float32. A world whose episode ends (every target delivered, or
``max_cycles`` steps) ends it for all its robots: their ``dones`` are True, their infos
hold ``terminal_observation`` (the robot's last observation) and
``TimeLimit.truncated`` (True when time ran out), and the world is reset at once, in
SB3's convention: the observations returned are the new episode's first. Per-episode
returns for SB3's logs come from wrapping it in ``VecMonitor``.

## Seeding
``seed(s)`` (which ``PPO(seed=s)`` calls) takes effect at the next ``reset()``: world
``w`` starts from seed ``s + w · n_robots`` (SB3 gives sub-environment ``i`` the seed
``s + i``, and a world takes its first robot's); each later episode of a world is
seeded from the stream of the one before, so a seeded run repeats.

## Sub-environment Attributes
``get_attr``, ``set_attr`` and ``env_method`` reach one :class:`RobotSlot` per robot,
which holds ``world`` (its batched env), ``index`` (its row there), ``robot_id``,
``config``, ``render_mode``, the spaces and ``action_masks()``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from stigmergy.batched import BatchedForagingEnv
from stigmergy.config import ForagingConfig
from stigmergy.forms import VECTOR_FORMS


class RobotSlot:
    """One robot of one world: what ``get_attr`` and ``env_method`` reach.

    Attributes:
        team: The :class:`TeamVecEnv` it belongs to.
        world: The batched env that holds the robot.
        index: The robot's row in that world.
        robot_id: ``robot_{index}``.
    """

    def __init__(self, team: TeamVecEnv, world: BatchedForagingEnv, index: int, row: int):
        self.team = team
        self.world = world
        self.index = index
        self.robot_id = world.robot_ids[index]
        self.config = world.config
        self.render_mode = world.render_mode
        self.observation_space = world.observation_space
        self.action_space = world.action_space
        self._row = row

    def action_masks(self) -> np.ndarray:
        """(6 · n_deposit_levels,) bool — this robot's row of the team's masks."""
        return self.team.action_masks()[self._row]


class TeamVecEnv(VecEnv):
    """Every robot of ``n_worlds`` worlds as a sub-environment (see the module docstring).

    Args:
        n_worlds: How many worlds are stepped side by side.
        config: The worlds' :class:`~stigmergy.config.ForagingConfig` (or pass its fields
            by name).
        observation_form: A vector form (:data:`~stigmergy.forms.VECTOR_FORMS`).
        render_mode: The worlds' render mode; ``get_images()`` gives one picture per world.
        engine: The worlds' engine, as for :func:`stigmergy.parallel_env`.
        **world_params: Fields of the config.

    Raises:
        ValueError: for ``n_worlds`` below 1, a form that is not a vector form, or a bad
            world parameter (the config's own message).
    """

    def __init__(
        self,
        n_worlds: int = 1,
        config: ForagingConfig | None = None,
        *,
        observation_form: str = "flat",
        render_mode: str | None = None,
        engine: str = "fast",
        **world_params: Any,
    ) -> None:
        if isinstance(n_worlds, bool) or not isinstance(n_worlds, int) or n_worlds < 1:
            raise ValueError(f"n_worlds={n_worlds!r}: must be an integer >= 1")
        if observation_form not in VECTOR_FORMS:
            raise ValueError(
                f"observation_form={observation_form!r}: TeamVecEnv needs a vector form, "
                f"one of {VECTOR_FORMS}"
            )
        self.worlds = [
            BatchedForagingEnv(config, observation_form=observation_form,
                               render_mode=render_mode, engine=engine, **world_params)
            for _ in range(n_worlds)
        ]  # fmt: skip
        self.n_robots = self.worlds[0].n_robots
        self.slots = [
            RobotSlot(self, world, index, w * self.n_robots + index)
            for w, world in enumerate(self.worlds)
            for index in range(self.n_robots)
        ]
        self._actions = np.zeros(0, dtype=np.int64)
        self._masks: np.ndarray | None = None
        first = self.worlds[0]
        self.num_envs = len(self.slots)  # VecEnv.__init__ reads the slots' render_mode
        super().__init__(self.num_envs, first.observation_space, first.action_space)

    # -- the VecEnv interface -----------------------------------------------------

    def reset(self) -> np.ndarray:
        """Start every world's episode, each from its seed (module docstring)."""
        observations = []
        for w, world in enumerate(self.worlds):
            observation, _ = world.reset(seed=self._seeds[w * self.n_robots])
            observations.append(observation)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._masks = None
        return np.concatenate(observations)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        """Step every world; a world whose episode ended is reset (module docstring)."""
        n = self.n_robots
        observations, rewards, dones, infos = [], [], [], []
        for w, world in enumerate(self.worlds):
            observation, reward, terminated, truncated, _ = world.step(
                self._actions[w * n : (w + 1) * n]
            )
            cut_short = bool(truncated[0]) and not bool(terminated[0])
            robot_infos = [{"TimeLimit.truncated": cut_short} for _ in range(n)]
            if world.episode_over:
                for info, last in zip(robot_infos, observation, strict=True):
                    info["terminal_observation"] = last
                observation, _ = world.reset()
            observations.append(observation)
            rewards.append(reward)
            dones.append(terminated | truncated)
            infos.extend(robot_infos)
        self._masks = None
        return np.concatenate(observations), np.concatenate(rewards), np.concatenate(dones), infos

    def action_masks(self) -> np.ndarray:
        """(num_envs, 6 · n_deposit_levels) bool — what each robot may do now."""
        if self._masks is None:
            self._masks = np.concatenate([world.action_mask() for world in self.worlds]) > 0
        return self._masks

    def close(self) -> None:
        for world in self.worlds:
            world.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of each robot's :class:`RobotSlot`; AttributeError if it has none."""
        return [getattr(self.slots[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.slots[i], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call the method of each robot's :class:`RobotSlot`, e.g. ``"action_masks"``."""
        return [
            getattr(self.slots[i], method_name)(*method_args, **method_kwargs)
            for i in self._get_indices(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No robot is wrapped in a Gymnasium wrapper."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One picture per world (``render_mode="rgb_array"``), not one per robot."""
        return [world.render() for world in self.worlds]
