"""The policy interface: what drives one robot.

A policy is reset at the start of every episode with its robot's id, spaces, a
seeded generator and the robot's a-priori knowledge (a
:class:`~stigmergy.knowledge.Knowledge`), then asked for one action per
observation. An action is one int, the Discrete action id
``encode_action(motion, deposit_level)``. A policy sees only its own robot's sensor
readings; a policy that reads the world state says so with ``privileged = True``
and gets ``env.state()`` as well.

A complete custom policy::

    from agents import Policy
    from stigmergy.constants import Motion, encode_action

    class Straight(Policy):
        name = "straight"

        def act(self, observation):
            if observation["laser"][0] == 0:          # wall ahead: turn
                self.behaviour = "turn"
                return encode_action(Motion.TURN_RIGHT)
            self.behaviour = "forward"
            return encode_action(Motion.FORWARD, 1)   # move and lay pheromone
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from stigmergy.knowledge import Knowledge


class Policy:
    """Base class of policies; subclasses override :meth:`act` and maybe :meth:`on_reset`.

    Attributes:
        name: Registry name of the policy.
        behaviour: Label of what the policy did on its last step, for the status
            panel and the experiments (e.g. ``"wander"``, ``"return to goal"``).
        privileged: True only for baselines that read the world state.
        robot_id, observation_space, action_space, rng, knowledge: set by
            :meth:`reset`.
    """

    name: ClassVar[str] = "policy"
    privileged: ClassVar[bool] = False

    def __init__(self, **params: Any) -> None:
        if params:
            raise TypeError(f"{type(self).__name__} takes no parameters; got {sorted(params)}")
        self.behaviour = "idle"

    def reset(
        self,
        robot_id: str,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        rng: np.random.Generator,
        knowledge: Knowledge | Mapping[str, Any],
    ) -> None:
        """Prepare for a new episode, then call :meth:`on_reset`.

        Args:
            robot_id: The robot this instance drives, e.g. ``"robot_3"``.
            observation_space: The robot's (Dict) observation space.
            action_space: The robot's ``Discrete(6 · n_deposit_levels)`` space.
            rng: The policy's own generator, seeded from the episode seed.
            knowledge: The robot's a-priori knowledge, the env's ``knowledge``; a
                mapping holding its fields is read with ``Knowledge.from_mapping``.
        """
        self.robot_id = robot_id
        self.observation_space = observation_space
        self.action_space = action_space
        self.rng = rng
        self.knowledge = Knowledge.from_mapping(knowledge)
        self.behaviour = "idle"
        self.on_reset()

    def on_reset(self) -> None:
        """Hook: set up the episode's state; every attribute :meth:`reset` sets is there."""

    def act(self, observation: Mapping[str, np.ndarray]) -> int:
        """The Discrete action id ``encode_action(motion, deposit_level)`` for this step."""
        raise NotImplementedError


class PrivilegedPolicy(Policy):
    """A baseline that also reads the global state (``env.state()``) each step."""

    privileged: ClassVar[bool] = True

    def act(  # type: ignore[override]
        self, observation: Mapping[str, np.ndarray], state: np.ndarray
    ) -> int:
        raise NotImplementedError
