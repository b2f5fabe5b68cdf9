"""Batched policies: one object decides for many robots, arrays in and arrays out.

A :class:`BatchPolicy` is reset once for its robots, with each robot's own seeded
generator and a-priori knowledge, then asked for every robot's action at once:
``act_batch(observations)`` takes the observation batch (a dict of ``(n, ...)``
arrays, the rows of the robots it drives, in their order) and returns an ``(n,)``
int64 array of Discrete action ids ``encode_action(motion, deposit_level)``. It
still decides for each robot from that robot's row alone: batching is a way of
computing, never a way of sharing what the robots sense.

Each step it also sets ``behaviour_codes``, an ``(n,)`` int array of indices into its
label table ``behaviours`` (e.g. ``("wander", "return to goal")``), which is what
the per-robot ``behaviour`` string is to a :class:`~agents.base.Policy`.

Two adapters join the two kinds:

* :class:`PerRobot` (or :func:`as_batch`) drives per-robot policies as one batch, so
  that any team, a mixed one included, runs on the batched path;
* :class:`OneRobot` drives one robot with a batch policy, so that a batch policy
  works wherever a per-robot one is expected (the play window, ``team_actions``).
  ``agents.make`` applies it: a ``BatchPolicy`` class is a valid team spec.

A per-robot policy class names its batched twin in its ``batched`` class attribute
(an import spec); the twin's :meth:`BatchPolicy.supports` says for which parameters it
computes exactly what the per-robot class does. ``experiments.run_episode`` uses the
twins when every robot of the team has one.

A complete batch policy, the ``Straight`` robot of :mod:`agents.base` for any
number of robots::

    import numpy as np
    from agents import BatchPolicy
    from stigmergy.constants import Motion, encode_action

    class StraightBatch(BatchPolicy):
        name = "straight_batch"
        behaviours = ("forward", "turn")

        def act_batch(self, observations):
            wall = observations["laser"][:, 0] == 0          # (n,) wall ahead
            self.behaviour_codes = wall.astype(np.int64)     # 1: "turn"
            return np.where(
                wall, encode_action(Motion.TURN_RIGHT), encode_action(Motion.FORWARD, 1)
            ).astype(np.int64)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from agents.base import Policy
from stigmergy.constants import N_MOTIONS
from stigmergy.knowledge import Knowledge
from stigmergy.stepping import RefusedDecision, code_refusal


class BatchPolicy:
    """Base class of batched policies; subclasses override :meth:`act_batch` and maybe
    :meth:`on_reset`, :meth:`supports` and ``fingerprint()``.

    Attributes:
        name: Registry name of the policy.
        behaviours: Label table; ``behaviours[behaviour_codes[i]]`` is what robot ``i``
            did on the last step. A subclass may grow it during an episode (append only).
        behaviour_codes: (n,) int64, set by :meth:`act_batch`.
        privileged: True only for baselines that read the world state; their
            ``act_batch`` takes ``state`` (``env.state()``) as its second argument.
        robot_ids, observation_space, action_space, rngs, knowledge: set by :meth:`reset`
            (one generator and one :class:`~stigmergy.knowledge.Knowledge` per robot).
    """

    name: ClassVar[str] = "batch"
    privileged: ClassVar[bool] = False
    behaviours: tuple[str, ...] = ("idle",)

    def __init__(self, **params: Any) -> None:
        if params:
            raise TypeError(f"{type(self).__name__} takes no parameters; got {sorted(params)}")
        self.behaviour_codes = np.zeros(0, dtype=np.int64)

    @classmethod
    def supports(cls, params: Mapping[str, Any]) -> bool:
        """Whether this class computes its per-robot twin with ``params`` exactly."""
        return True

    def reset(
        self,
        robot_ids: Sequence[str],
        observation_space: spaces.Space,
        action_space: spaces.Space,
        rngs: Sequence[np.random.Generator],
        knowledge: Sequence[Knowledge | Mapping[str, Any]],
    ) -> None:
        """Prepare for a new episode, then call :meth:`on_reset`.

        Args:
            robot_ids: The robots it drives, in the order of the rows it will get.
            observation_space: One robot's observation space (every robot's is alike).
            action_space: One robot's ``Discrete(6 · n_deposit_levels)`` space.
            rngs: One generator per robot, seeded from the episode seed.
            knowledge: Each robot's a-priori knowledge (or a mapping of its fields).

        Raises:
            ValueError: when ``rngs`` or ``knowledge`` do not hold one entry per robot.
        """
        n = len(robot_ids)
        if len(rngs) != n or len(knowledge) != n:
            raise ValueError(
                f"{type(self).__name__}.reset: {n} robots need {n} generators and {n} "
                f"knowledge entries; got {len(rngs)} and {len(knowledge)}"
            )
        self.robot_ids = tuple(robot_ids)
        self.observation_space = observation_space
        self.action_space = action_space
        self.rngs = list(rngs)
        self.knowledge = [Knowledge.from_mapping(k) for k in knowledge]
        self.behaviour_codes = np.zeros(n, dtype=np.int64)
        self.prepare_reset()
        self.on_reset()

    @property
    def n_robots(self) -> int:
        return len(self.robot_ids)

    def prepare_reset(self) -> None:
        """What a base class sets up before the subclass's :meth:`on_reset` (nothing here)."""

    def on_reset(self) -> None:
        """Hook: set up the episode's state; every attribute :meth:`reset` sets is there."""

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """(n,) int64 action ids for this step, one per robot, in row order."""
        raise NotImplementedError

    def labels(self) -> list[str]:
        """Each robot's behaviour label of the last step."""
        table = self.behaviours
        return [table[code] for code in self.behaviour_codes.tolist()]


class PerRobot(BatchPolicy):
    """Per-robot policies driven as one batch: each acts on its own row, in turn.

    Args:
        policies: One :class:`~agents.base.Policy` instance per robot, in row order.

    Attributes:
        current: The robot whose policy is acting (or acted last), for error messages.
    """

    name = "per_robot"

    def __init__(self, policies: Sequence[Policy]) -> None:
        super().__init__()
        self.policies = list(policies)
        self.privileged = any(getattr(p, "privileged", False) for p in self.policies)
        self.behaviours: tuple[str, ...] = ()
        self._codes: dict[str, int] = {}
        self.current = ""

    def on_reset(self) -> None:
        if len(self.policies) != self.n_robots:
            raise ValueError(
                f"PerRobot holds {len(self.policies)} policies for {self.n_robots} robots"
            )
        for policy, robot_id, rng, knowledge in zip(
            self.policies, self.robot_ids, self.rngs, self.knowledge, strict=True
        ):
            policy.reset(robot_id, self.observation_space, self.action_space, rng, knowledge)

    def act_batch(
        self, observations: Mapping[str, np.ndarray] | np.ndarray, state: Any = None
    ) -> np.ndarray:
        from stigmergy.env import decode_actions

        rows = _rows(observations, self.n_robots)
        chosen = []
        for i, (policy, row) in enumerate(zip(self.policies, rows, strict=True)):
            self.current = self.robot_ids[i]
            privileged = getattr(policy, "privileged", False)
            chosen.append(policy.act(row, state) if privileged else policy.act(row))
            self.behaviour_codes[i] = self._code(str(getattr(policy, "behaviour", "")))
        # Ids and (motion, level) pairs, as the per-robot env accepts them.
        n_levels = self.action_space.n // N_MOTIONS
        for i, action in enumerate(chosen):
            self.current = self.robot_ids[i]
            motion, level, valid = decode_actions([action], n_levels)
            if not valid:
                raise ValueError(f"action {action!r} is outside {self.action_space}")
            chosen[i] = int(motion[0] + N_MOTIONS * level[0])
        return np.asarray(chosen, dtype=np.int64)

    def _code(self, label: str) -> int:
        code = self._codes.get(label)
        if code is None:
            code = self._codes[label] = len(self.behaviours)
            self.behaviours = (*self.behaviours, label)
        return code


def _rows(observations: Mapping[str, np.ndarray] | np.ndarray, n: int) -> list[Any]:
    """One observation per robot: the ``i``-th row of every key (views, no copies)."""
    if isinstance(observations, np.ndarray):
        return list(observations)
    keys = tuple(observations)
    columns = (list(observations[key]) for key in keys)
    return [dict(zip(keys, row, strict=True)) for row in zip(*columns, strict=True)] or [
        {} for _ in range(n)
    ]


def as_batch(policies: BatchPolicy | Sequence[Policy]) -> BatchPolicy:
    """A batch policy from a batch policy (itself) or per-robot policies (:class:`PerRobot`)."""
    if isinstance(policies, BatchPolicy):
        return policies
    return PerRobot(policies)


class OneRobot(Policy):
    """A :class:`~agents.base.Policy` that drives one robot with a :class:`BatchPolicy`.

    Args:
        batch: The batch policy, used for this robot alone.
    """

    def __init__(self, batch: BatchPolicy) -> None:
        super().__init__()
        self.batch = batch
        self.name = batch.name  # type: ignore[misc]  # the instance reports its batch's name
        self.privileged = batch.privileged  # type: ignore[misc]
        if callable(getattr(batch, "fingerprint", None)):
            self.fingerprint = batch.fingerprint

    def on_reset(self) -> None:
        self.batch.reset(
            [self.robot_id], self.observation_space, self.action_space, [self.rng],
            [self.knowledge],
        )  # fmt: skip

    def act(self, observation: Mapping[str, np.ndarray] | np.ndarray, state: Any = None) -> int:
        alone = getattr(self.batch, "act_one", None)
        if alone is not None and isinstance(observation, Mapping) and not self.privileged:
            action = alone(observation)  # no stacking: the batch policy reads one robot
            self.behaviour = self._label()
            return action
        if isinstance(observation, Mapping):
            batch = {key: np.asarray(value)[None] for key, value in observation.items()}
        else:
            batch = np.asarray(observation)[None]
        args = (batch, state) if self.privileged else (batch,)
        action = int(np.asarray(self.batch.act_batch(*args)).reshape(-1)[0])
        self.behaviour = self._label()
        return action

    def _label(self) -> str:
        """The label of the batch policy's code for this step, refused as on the other
        paths when the code is not one of its behaviours."""
        code, table = int(self.batch.behaviour_codes[0]), self.batch.behaviours
        why = code_refusal(code, len(table))
        if why is not None:
            raise RefusedDecision(0, 0, why)
        return table[code]

    def overridden(self, observation: Mapping[str, np.ndarray], action: int) -> None:
        """This step's action was chosen by hand (``stigmergy play``): the batch policy is
        told (its ``overridden_batch``, if it has one), so that it keeps track of its
        robot as if it had chosen the action."""
        told = getattr(self.batch, "overridden_batch", None)
        if callable(told):
            batch = {key: np.asarray(value)[None] for key, value in observation.items()}
            told(batch, np.asarray([action], dtype=np.int64))
        self.behaviour = "manual"
