"""One episode of a world and a team, and the frozen record that it leaves.

:func:`run_episode` is the only way experiments run the world: the CLI, the local pool
and the Dask workers all call it, so a record depends on nothing but its configuration,
team and seed. Seeding: ``env.reset(seed=seed)`` seeds the world; policy ``i`` gets
``default_rng(SeedSequence(seed, spawn_key=(1, i)))``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import numpy as np

from experiments.episodes import interference, paths
from experiments.episodes.canonical import stable_hash
from experiments.episodes.fingerprint import team_fingerprints
from experiments.episodes.policy_errors import REFUSALS, PolicyError, failures
from experiments.episodes.seeds import policy_rng
from experiments.episodes.team import PolicySpec, canonical_team
from stigmergy.constants import N_MOTIONS
from stigmergy.counters import COUNTERS, Counter
from stigmergy.stepping import RefusedDecision, refusal

#: Bumped whenever a record's fields or their meaning change; part of every key.
RECORD_SCHEMA = 2

#: The scalar figures of an episode (:meth:`EpisodeRecord.metrics`): its own, with the
#: interference and timing figures (:mod:`experiments.episodes.interference`), then the team's
#: total of every per-robot counter of :mod:`stigmergy.counters`.
METRICS: tuple[str, ...] = (
    "steps", "completed", "delivered", "delivered_share", "efficiency",
    *interference.FIGURES, *COUNTERS,
)  # fmt: skip

#: The counter that counts deliveries of each item type (1: A, 2: B).
DELIVERY_COUNTERS = {1: COUNTERS[Counter.DELIVERIES_A], 2: COUNTERS[Counter.DELIVERIES_B]}


def code_version() -> str:
    """Installed version of the project; part of every key, so new code never reuses old records."""
    try:
        return metadata.version("stigmergy")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def episode_key(
    config: Mapping[str, Any],
    team: Sequence[PolicySpec],
    seed: int,
    code: Mapping[str, Any] | None = None,
) -> str:
    """Stable key of an episode: a hash of everything that determines its record.

    Args:
        config: Every world parameter.
        team: Canonical policy spec of each robot.
        seed: Episode seed.
        code: The team's :func:`~experiments.episodes.fingerprint.team_fingerprints`; computed
            here when not given (a study computes them once for all its episodes).
    """
    return stable_hash(
        {
            "schema": RECORD_SCHEMA,
            "version": code_version(),
            "config": dict(config),
            "team": list(team),
            "seed": seed,
            "code": dict(team_fingerprints(team) if code is None else code),
        }
    )


@dataclass(frozen=True)
class RobotRecord:
    """What one robot did in an episode.

    Every counter of :mod:`stigmergy.counters` reads as an attribute too:
    ``record.moves`` is ``record.counters["moves"]``.

    Attributes:
        robot_id: ``robot_i``.
        policy: Its canonical policy spec.
        counters: Each per-robot counter's value at the end, by name, in the order of
            :data:`stigmergy.counters.COUNTERS`.
        behaviours: Steps spent under each behaviour label the policy reported.
        policy_counters: The policy's own counters at the end, by name (what the robot
            counted itself: ``agents.CompiledPolicy.counters``; empty for a policy that
            declares none, or a record stored before they were kept).
    """

    robot_id: str
    policy: PolicySpec
    counters: dict[str, int]
    behaviours: dict[str, int]
    policy_counters: dict[str, int] = field(default_factory=dict)

    def __getattr__(self, name: str) -> int | float:
        # Looked up only when no field or property has the name: the counters; one that
        # the record predates reads NaN.
        counters = self.__dict__.get("counters", {})
        if name in counters:
            return counters[name]
        if name in COUNTERS:
            return float("nan")
        raise AttributeError(f"{type(self).__name__} has no attribute or counter {name!r}")

    @property
    def deliveries(self) -> int:
        """Resources of every type it delivered to their goal."""
        return sum(self.counters[name] for name in DELIVERY_COUNTERS.values())

    @property
    def absent_counters(self) -> tuple[str, ...]:
        """Counters of :data:`~stigmergy.counters.COUNTERS` this record predates."""
        return tuple(name for name in COUNTERS if name not in self.counters)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form: the counters stand beside the other fields, one key each."""
        return {
            "robot_id": self.robot_id,
            "policy": dict(self.policy),
            **self.counters,
            "behaviours": dict(self.behaviours),
            "policy_counters": dict(self.policy_counters),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RobotRecord:
        """Inverts :meth:`to_dict`; a record stored before a counter was added lacks it
        (:attr:`absent_counters`), and a counter since removed is dropped."""
        return cls(
            robot_id=data["robot_id"],
            policy=dict(data["policy"]),
            counters={name: int(data[name]) for name in COUNTERS if name in data},
            behaviours=dict(data["behaviours"]),
            policy_counters={k: int(v) for k, v in data.get("policy_counters", {}).items()},
        )


@dataclass(frozen=True)
class EpisodeRecord:
    """Everything an episode leaves, in plain types that round-trip through JSON.

    Attributes:
        key: :func:`episode_key` of (config, team, seed).
        config: Every world parameter (``ForagingConfig.to_dict()``).
        team: Canonical policy spec of each robot.
        seed: Seed passed to ``env.reset``.
        completed: Every target was delivered.
        truncated: The episode hit ``max_cycles`` first.
        steps: Steps taken: steps to completion, or ``max_cycles`` when truncated.
        n_targets: Resources that had to be delivered.
        deliveries: One ``(step, robot_index, item_type)`` per delivery, in order; the
            step is 1-based (the step whose action delivered).
        robots: Per-robot figures, in robot order.
        wall_time_s: Seconds the episode took; left out of equality (it is not a result).
        path: How it ran: ``"compiled"`` (the whole loop in compiled code), ``"batched"``
            (each group of robots in one call a step) or ``"per_robot"``; left out of
            equality (every path gives the same record).
        path_note: Why it did not run compiled ("" when it did).
    """

    key: str
    config: dict[str, Any]
    team: tuple[PolicySpec, ...]
    seed: int
    completed: bool
    truncated: bool
    steps: int
    n_targets: int
    deliveries: tuple[tuple[int, int, int], ...]
    robots: tuple[RobotRecord, ...]
    wall_time_s: float = field(default=0.0, compare=False)
    path: str = field(default="", compare=False)
    path_note: str = field(default="", compare=False)

    @property
    def n_robots(self) -> int:
        return len(self.robots)

    @property
    def delivered(self) -> int:
        return len(self.deliveries)

    def total(self, counter: str) -> int | float:
        """Sum over the team of a per-robot counter (``"moves"``, …) or ``"deliveries"``;
        NaN for a counter the record predates."""
        return sum(getattr(robot, counter) for robot in self.robots)

    @property
    def absent_counters(self) -> tuple[str, ...]:
        """Counters this record predates (stored before they were added): they read NaN."""
        absent = {name for robot in self.robots for name in robot.absent_counters}
        return tuple(name for name in COUNTERS if name in absent)

    @property
    def efficiency(self) -> float:
        """Deliveries per 1000 robot-steps: what one robot achieves per unit of its time."""
        return 1000.0 * self.delivered / (self.steps * self.n_robots) if self.steps else 0.0

    def metrics(self) -> dict[str, float]:
        """The scalar results of the episode, one name per figure (tables, stats, CSV)."""
        figures: dict[str, float] = {
            "steps": float(self.steps),
            "completed": float(self.completed),
            "delivered": float(self.delivered),
            "delivered_share": self.delivered / self.n_targets,
            "efficiency": self.efficiency,
        }
        figures |= interference.figures(self)
        return figures | {counter: float(self.total(counter)) for counter in COUNTERS}

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form; :meth:`from_dict` inverts it exactly."""
        return {
            "key": self.key,
            "config": dict(self.config),
            "team": [dict(spec) for spec in self.team],
            "seed": self.seed,
            "completed": self.completed,
            "truncated": self.truncated,
            "steps": self.steps,
            "n_targets": self.n_targets,
            "deliveries": [list(event) for event in self.deliveries],
            "robots": [robot.to_dict() for robot in self.robots],
            "wall_time_s": self.wall_time_s,
            "path": self.path,
            "path_note": self.path_note,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EpisodeRecord:
        return cls(
            key=data["key"],
            config=dict(data["config"]),
            team=tuple(dict(spec) for spec in data["team"]),
            seed=int(data["seed"]),
            completed=bool(data["completed"]),
            truncated=bool(data["truncated"]),
            steps=int(data["steps"]),
            n_targets=int(data["n_targets"]),
            deliveries=tuple(tuple(int(x) for x in event) for event in data["deliveries"]),
            robots=tuple(RobotRecord.from_dict(robot) for robot in data["robots"]),
            wall_time_s=float(data.get("wall_time_s", 0.0)),
            path=str(data.get("path", "")),
            path_note=str(data.get("path_note", "")),
        )


def _refusing_robot(env: Any, actions: Mapping[str, Any]) -> str | None:
    """The first robot whose action the env refuses on its own, if one is."""
    from stigmergy.env import decode_actions

    for robot_id, action in actions.items():
        try:
            if not decode_actions([action], env.config.n_deposit_levels)[2]:
                return robot_id
        except (TypeError, ValueError):
            return robot_id
    return None


def resolve_world(world: Any) -> Any:
    """A ``ForagingConfig`` from a config or a mapping of its parameters."""
    from stigmergy import ForagingConfig

    if isinstance(world, ForagingConfig):
        return world
    if isinstance(world, Mapping):
        return ForagingConfig.from_mapping(world)
    raise TypeError(f"world {world!r}: must be a ForagingConfig or a mapping of its parameters")


def run_episode(world: Any, team: Any, seed: int) -> EpisodeRecord:
    """Run one episode to completion or truncation and return its record.

    Args:
        world: A ``ForagingConfig`` or a mapping of its parameters.
        team: One policy spec for every robot, a list with one per robot, or a mapping
            ``robot_id → spec`` (see :mod:`experiments.episodes.team`).
        seed: Episode seed (non-negative int).
    """
    record, env = simulate(world, team, seed)
    env.close()
    return record


def make_policies(env: Any, specs: Sequence[PolicySpec], seed: int) -> dict:
    """``robot_id → policy``, each built from its spec and reset with its own generator
    (``policy_rng(seed, index)``) and the robots' a-priori knowledge, the env's
    :class:`~stigmergy.knowledge.Knowledge`. The env has been reset."""
    import agents

    policies = {}
    for index, (robot_id, spec) in enumerate(zip(env.possible_agents, specs, strict=True)):
        params = {k: v for k, v in spec.items() if k != "policy"}
        policy = agents.make(spec["policy"], **params)
        try:
            policy.reset(
                robot_id,
                env.observation_space(robot_id),
                env.action_space(robot_id),
                policy_rng(seed, index),
                env.knowledge,
            )
        except REFUSALS:
            raise
        except failures() as error:  # a crash in the user's reset
            raise PolicyError(policy, robot_id, None, error) from error
        policies[robot_id] = policy
    return policies


def team_actions(
    env: Any,
    policies: Mapping[str, Any],
    observations: Mapping[str, Any],
    manual: Mapping[str, tuple[int, str]] | None = None,
    step: int | None = None,
) -> tuple[dict[str, Any], dict[str, str]]:
    """This step's action of every robot still in the episode, and its behaviour label.

    A policy acts on its robot's observation (a privileged one on ``env.state()`` as
    well). A robot in ``manual`` takes the ``(action, label)`` given there instead, and
    its policy's ``overridden(observation, action)``, if it has one, is told.

    Returns:
        ``(actions, labels)``, both keyed by robot id.

    Raises:
        PolicyError: a policy raised; it names the policy, its robot and ``step``.
    """
    manual = manual or {}
    privileged = any(getattr(policies[r], "privileged", False) for r in env.agents)
    state = env.state() if privileged else None
    actions: dict[str, Any] = {}
    labels: dict[str, str] = {}
    for robot_id in env.agents:
        policy, observation = policies[robot_id], observations[robot_id]
        if robot_id in manual:
            actions[robot_id], labels[robot_id] = manual[robot_id]
            overridden = getattr(policy, "overridden", None)
            if overridden is not None:
                overridden(observation, actions[robot_id])
            continue
        try:
            if getattr(policy, "privileged", False):
                actions[robot_id] = policy.act(observation, state)
            else:
                actions[robot_id] = policy.act(observation)
            labels[robot_id] = str(getattr(policy, "behaviour", ""))
        except failures() as error:
            raise PolicyError(policy, robot_id, step, error) from error
    return actions, labels


class EpisodeTally:
    """What an episode's record needs, gathered step by step.

    Args:
        robot_ids: The env's ``possible_agents``.
    """

    def __init__(self, robot_ids: Sequence[str]) -> None:
        self.robot_ids = list(robot_ids)
        self.steps = 0
        self.behaviours: dict[str, dict[str, int]] = {rid: {} for rid in self.robot_ids}
        # Every counter starts at zero; the step infos carry the running totals.
        self.counters = {rid: dict.fromkeys(COUNTERS, 0) for rid in self.robot_ids}
        self.policy_counters: dict[str, dict[str, int]] = {rid: {} for rid in self.robot_ids}

    def count_behaviours(self, labels: Mapping[str, str]) -> None:
        """One more step under each robot's label."""
        for robot_id, label in labels.items():
            histogram = self.behaviours[robot_id]
            histogram[label] = histogram.get(label, 0) + 1

    def count_step(self, infos: Mapping[str, Mapping]) -> None:
        """Take in a step's ``infos``: the counters."""
        self.steps += 1
        for robot_id in self.robot_ids:
            if robot_id in infos:
                info = infos[robot_id]
                self.counters[robot_id] = {name: int(info[name]) for name in COUNTERS}

    def robot_records(self, specs: Sequence[PolicySpec]) -> tuple[RobotRecord, ...]:
        """Each robot's record, with its counters as the last step's ``infos`` gave them."""
        return tuple(
            RobotRecord(
                robot_id=robot_id,
                policy=spec,
                counters=dict(self.counters[robot_id]),
                behaviours=dict(sorted(self.behaviours[robot_id].items())),
                policy_counters=dict(self.policy_counters[robot_id]),
            )
            for robot_id, spec in zip(self.robot_ids, specs, strict=True)
        )


def simulate(world: Any, team: Any, seed: int, *, path: str = "auto") -> tuple[EpisodeRecord, Any]:
    """Like :func:`run_episode`, but also return the env, left in its final state
    (for snapshots of the pheromone fields). The caller closes it.

    The env is the batched one (:class:`~stigmergy.batched.BatchedForagingEnv`) on the
    compiled and batched paths, the PettingZoo one on the per-robot path; both render,
    give ``state()`` and ``pheromone_fields()`` of the final state, and hold the
    ``world``. The record's deliveries are the world's log
    (:attr:`stigmergy.world.World.delivery_log`) on every path.

    Args:
        path: ``"auto"`` runs the whole loop compiled when the team offers it and the
            world can (:meth:`stigmergy.world.World.run`), else the batched path
            (:mod:`experiments.episodes.paths`) when every robot's policy has a batched
            form, else the per-robot one; ``"compiled"``, ``"batched"`` and
            ``"per_robot"`` force one. All leave the same record.
    """
    import stigmergy

    if path not in paths.PATHS:
        raise ValueError(f"path={path!r}: must be one of {paths.PATHS}")
    started = time.perf_counter()
    config = resolve_world(world)
    specs = canonical_team(team, config.n_robots)
    groups, every_robot_batched = (
        paths.team_groups(specs) if path != "per_robot" else ([], False)
    )
    if path in ("batched", "compiled") or (path == "auto" and every_robot_batched):
        env = stigmergy.BatchedForagingEnv(config)
        observations, info = env.reset(seed=seed)
        paths.reset_groups(groups, env, seed, info)
        run = paths.run_batched(env, groups, observations, path)
        tally = EpisodeTally(env.possible_agents)
        tally.steps, tally.counters, tally.behaviours = run.steps, run.counters, run.behaviours
        tally.policy_counters = run.policy_counters
        completed, truncated, labels = run.completed, run.truncated, run.labels
        taken, note = run.path, run.note
    else:
        env = stigmergy.parallel_env(config=config)
        observations, _ = env.reset(seed=seed)
        tally, completed, truncated, labels = _run_per_robot(env, specs, seed, observations)
        taken = "per_robot"
        note = "the per-robot path was asked for" if path == "per_robot" else (
            paths.per_robot_reason(specs)
        )
    # The last behaviours, for the status panel of a picture of the final state.
    env.annotate(labels)
    config_dict = config.to_dict()
    record = EpisodeRecord(
        key=episode_key(config_dict, specs, seed),
        config=config_dict,
        team=specs,
        seed=int(seed),
        completed=completed,
        truncated=truncated,
        steps=tally.steps,
        n_targets=config.n_targets,
        deliveries=tuple(env.world.delivery_log),
        robots=tally.robot_records(specs),
        wall_time_s=time.perf_counter() - started,
        path=taken,
        path_note=note,
    )
    return record, env


def _run_per_robot(
    env: Any, specs: Sequence[PolicySpec], seed: int, observations: Mapping
) -> tuple[EpisodeTally, bool, bool, dict[str, str]]:
    """The episode through the PettingZoo API, one policy call per robot per step."""
    policies = make_policies(env, specs, seed)
    tally = EpisodeTally(env.possible_agents)
    completed = truncated = False
    while env.agents and not (completed or truncated):
        step = tally.steps + 1
        actions, labels = team_actions(env, policies, observations, step=step)
        tally.count_behaviours(labels)
        try:
            observations, _, terminations, truncations, infos = env.step(actions)
        except (TypeError, ValueError) as error:
            robot_id = _refusing_robot(env, actions)
            if robot_id is None:
                raise
            action, cause = actions[robot_id], error
            if isinstance(action, int | np.integer) and not isinstance(action, bool):
                # an action id out of range: refused as on the other paths
                n_actions = N_MOTIONS * env.config.n_deposit_levels
                robot = env.possible_agents.index(robot_id)
                cause = RefusedDecision(robot, step, str(refusal(int(action), 0, n_actions, 1)))
            raise PolicyError(policies[robot_id], robot_id, step, cause) from error
        tally.count_step(infos)
        completed = any(terminations.values())
        truncated = not completed and any(truncations.values())
    labels = {rid: str(getattr(policy, "behaviour", "")) for rid, policy in policies.items()}
    for robot_id, policy in policies.items():
        tally.policy_counters[robot_id] = paths.counter_values(policy, 1)[0]
    return tally, completed, truncated, labels
