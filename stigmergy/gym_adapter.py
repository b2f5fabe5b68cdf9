"""A single-robot Gymnasium view of the foraging world, for single-agent RL libraries.

``gymnasium.make("stigmergy/Foraging-v0")`` builds it (registered on import of
:mod:`stigmergy`). It accepts the same arguments as :func:`stigmergy.parallel_env`
except ``n_robots``, which is 1. Its :meth:`~SingleRobotEnv.action_masks` is what
SB3-Contrib's ``MaskablePPO`` reads, so masked training needs no wrapper.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from stigmergy.env import ForagingParallelEnv

ROBOT = "robot_0"


class SingleRobotEnv(gym.Env):
    """One robot in the foraging world, as a :class:`gymnasium.Env`."""

    metadata = ForagingParallelEnv.metadata

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if kwargs.get("n_robots", 1) != 1:
            raise ValueError("SingleRobotEnv drives one robot; use parallel_env for teams")
        self._env = ForagingParallelEnv(render_mode=render_mode, **kwargs)
        self.render_mode = render_mode
        self.observation_space = self._env.observation_space(ROBOT)
        self.action_space = self._env.action_space(ROBOT)

    @property
    def config(self):
        return self._env.config

    @property
    def knowledge(self):
        """The robot's a-priori :class:`~stigmergy.knowledge.Knowledge` (not in the infos,
        whose keys are the same at reset and after every step)."""
        return self._env.knowledge

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        observations, infos = self._env.reset(seed=seed, options=options)
        return observations[ROBOT], infos[ROBOT]

    def step(self, action: np.ndarray):
        observations, rewards, terminations, truncations, infos = self._env.step({ROBOT: action})
        return (
            observations[ROBOT],
            rewards[ROBOT],
            terminations[ROBOT],
            truncations[ROBOT],
            infos[ROBOT],
        )

    def action_masks(self) -> np.ndarray:
        """(n_actions,) bool — the actions that can change the world now
        (:mod:`stigmergy.masks`): what SB3-Contrib's ``MaskablePPO`` asks an env for."""
        return self._env.action_mask(ROBOT).astype(bool)

    def render(self):
        return self._env.render()

    def close(self) -> None:
        self._env.close()
