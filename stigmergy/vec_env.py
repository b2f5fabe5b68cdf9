"""Teams as a Stable-Baselines3 ``VecEnv``: every robot of one or more worlds is one
sub-environment, so one network learns from, and drives, every robot.

## Description
``TeamVecEnv(n_worlds, **world)`` is the vector env of :mod:`stigmergy.vector` — every
robot of ``n_worlds`` worlds, all stepped in one compiled call — behind SB3's ``VecEnv``
interface (the same keywords as :func:`stigmergy.batched_env`). Its sub-environments are
the robots in order: world 0's ``robot_0 … robot_{n-1}``, then world 1's, and so on,
``num_envs = n_worlds · n_robots``. It needs the ``rl`` extra.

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
``s + i``, and a world takes its first robot's), as a batched env reset with that seed
would; each later episode of a world is seeded from the stream of the one before, so a
seeded run repeats.

## Sub-environment Attributes
``get_attr``, ``set_attr`` and ``env_method`` reach one :class:`RobotSlot` per robot,
which holds ``world`` (its world's number), ``index`` (its row there), ``robot_id``,
``config``, ``render_mode`` (None: the vector env does not render), the spaces and
``action_masks()``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from stigmergy.config import ForagingConfig
from stigmergy.forms import VECTOR_FORMS
from stigmergy.vector import VectorForagingEnv


class RobotSlot:
    """One robot of one world: what ``get_attr`` and ``env_method`` reach.

    Attributes:
        team: The :class:`TeamVecEnv` it belongs to.
        world: The number of its world.
        index: The robot's row in that world.
        robot_id: ``robot_{index}``.
    """

    def __init__(self, team: TeamVecEnv, world: int, index: int) -> None:
        self.team = team
        self.world = world
        self.index = index
        self.robot_id = f"robot_{index}"
        self.config = team.vector.config
        self.render_mode = None
        self.observation_space = team.vector.single_observation_space
        self.action_space = team.vector.single_action_space
        self._row = world * team.n_robots + index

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
        threads: Threads that step the worlds (:class:`~stigmergy.vector.VectorForagingEnv`).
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
        threads: int | None = None,
        **world_params: Any,
    ) -> None:
        if isinstance(n_worlds, bool) or not isinstance(n_worlds, int) or n_worlds < 1:
            raise ValueError(f"n_worlds={n_worlds!r}: must be an integer >= 1")
        if observation_form not in VECTOR_FORMS:
            raise ValueError(
                f"observation_form={observation_form!r}: TeamVecEnv needs a vector form, "
                f"one of {VECTOR_FORMS}"
            )
        self.vector = VectorForagingEnv(
            n_worlds, config, observation_form=observation_form, threads=threads,
            **world_params,
        )  # fmt: skip
        self.n_worlds, self.n_robots = n_worlds, self.vector.n_robots
        self.slots = [
            RobotSlot(self, w, index) for w in range(n_worlds) for index in range(self.n_robots)
        ]
        self._actions = np.zeros(0, dtype=np.int64)
        self.num_envs = len(self.slots)  # VecEnv.__init__ reads the slots' render_mode
        super().__init__(
            self.num_envs, self.vector.single_observation_space, self.vector.single_action_space
        )

    # -- the VecEnv interface -----------------------------------------------------

    def reset(self) -> np.ndarray:
        """Start every world's episode, each from its seed (module docstring)."""
        seeds = [self._seeds[w * self.n_robots] for w in range(self.n_worlds)]
        observations, _ = self.vector.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        """Step every world; a world whose episode ended is reset (module docstring)."""
        observations, rewards, terminated, truncated, infos = self.vector.step(self._actions)
        cut_short = (truncated & ~terminated).tolist()
        robot_infos: list[dict[str, Any]] = [{"TimeLimit.truncated": cut} for cut in cut_short]
        if "final_obs" in infos:
            for k in np.flatnonzero(infos["_final_obs"]).tolist():
                robot_infos[k]["terminal_observation"] = infos["final_obs"][k]
        # copies: SB3 keeps the last observations while the next step is taken, and the
        # vector env writes its steps into the same buffers
        return observations, rewards.copy(), terminated | truncated, robot_infos

    def action_masks(self) -> np.ndarray:
        """(num_envs, 6 · n_deposit_levels) bool — what each robot may do now."""
        return self.vector.action_masks()

    def close(self) -> None:
        self.vector.close()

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
        """None per world: the vector env does not render (render a batched env)."""
        return [None] * self.n_worlds
