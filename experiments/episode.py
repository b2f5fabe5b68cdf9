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

from experiments import interference
from experiments.canonical import stable_hash
from experiments.fingerprint import team_fingerprints
from experiments.seeds import policy_rng
from experiments.team import PolicySpec, canonical_team
from stigmergy.counters import COUNTERS as _WORLD_COUNTERS

#: Bumped whenever a record's fields or their meaning change; part of every key.
RECORD_SCHEMA = 2

#: Per-robot counters the environment reports in ``infos``.
COUNTERS = _WORLD_COUNTERS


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
        code: The team's :func:`~experiments.fingerprint.team_fingerprints`; computed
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

    Attributes:
        robot_id: ``robot_i``.
        policy: Its canonical policy spec.
        moves, turns, blocked_moves, grabs, drops: Cumulative counters at the end.
        deliveries_a, deliveries_b: Resources of each type it delivered to their goal.
        behaviours: Steps spent under each behaviour label the policy reported.
    """

    robot_id: str
    policy: PolicySpec
    moves: int
    turns: int
    blocked_moves: int
    grabs: int
    drops: int
    deliveries_a: int
    deliveries_b: int
    behaviours: dict[str, int]
    blocked_by_robot: int = 0
    blocked_by_wall: int = 0
    waits: int = 0
    laser_on_robot: int = 0
    near_goal: int = 0

    @property
    def deliveries(self) -> int:
        return self.deliveries_a + self.deliveries_b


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

    @property
    def n_robots(self) -> int:
        return len(self.robots)

    @property
    def delivered(self) -> int:
        return len(self.deliveries)

    def total(self, counter: str) -> int:
        """Sum of a per-robot counter (``"moves"``, ``"turns"``, …) over the team."""
        return sum(getattr(robot, counter) for robot in self.robots)

    @property
    def efficiency(self) -> float:
        """Deliveries per 1000 robot-steps: what one robot achieves per unit of its time."""
        return 1000.0 * self.delivered / (self.steps * self.n_robots) if self.steps else 0.0

    def metrics(self) -> dict[str, float]:
        """The scalar results of the episode, one name per figure (tables, stats, CSV)."""
        figures: dict[str, float] = {
            "completed": float(self.completed),
            "steps": float(self.steps),
            "delivered": float(self.delivered),
            "delivered_share": self.delivered / self.n_targets,
            "efficiency": self.efficiency,
            "deliveries_a": float(self.total("deliveries_a")),
            "deliveries_b": float(self.total("deliveries_b")),
        }
        for counter in COUNTERS:
            if counter not in ("deliveries_a", "deliveries_b"):
                figures[counter] = float(self.total(counter))
        return figures | interference.figures(self)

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
            "robots": [
                robot.__dict__ | {"behaviours": dict(robot.behaviours)} for robot in self.robots
            ],
            "wall_time_s": self.wall_time_s,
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
            robots=tuple(RobotRecord(**robot) for robot in data["robots"]),
            wall_time_s=float(data.get("wall_time_s", 0.0)),
        )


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
            ``robot_id → spec`` (see :mod:`experiments.team`).
        seed: Episode seed (non-negative int).
    """
    record, env = simulate(world, team, seed)
    env.close()
    return record


def make_policies(env: Any, specs: Sequence[PolicySpec], seed: int, infos: Mapping) -> dict:
    """``robot_id → policy``, each built from its spec and reset with its own generator
    (``policy_rng(seed, index)``) and its robot's a-priori knowledge (reset ``infos``)."""
    import agents

    policies = {}
    for index, (robot_id, spec) in enumerate(zip(env.possible_agents, specs, strict=True)):
        params = {k: v for k, v in spec.items() if k != "policy"}
        policy = agents.make(spec["policy"], **params)
        policy.reset(
            robot_id,
            env.observation_space(robot_id),
            env.action_space(robot_id),
            policy_rng(seed, index),
            dict(infos[robot_id]),
        )
        policies[robot_id] = policy
    return policies


def simulate(world: Any, team: Any, seed: int) -> tuple[EpisodeRecord, Any]:
    """Like :func:`run_episode`, but also return the env, left in its final state
    (for snapshots of the pheromone fields). The caller closes it."""
    import stigmergy

    started = time.perf_counter()
    config = resolve_world(world)
    specs = canonical_team(team, config.n_robots)
    env = stigmergy.parallel_env(config=config)
    observations, infos = env.reset(seed=seed)
    robot_ids = list(env.possible_agents)
    policies = make_policies(env, specs, seed, infos)
    privileged = {rid for rid, policy in policies.items() if getattr(policy, "privileged", False)}
    behaviours: dict[str, dict[str, int]] = {rid: {} for rid in robot_ids}
    delivered = dict.fromkeys(robot_ids, (0, 0))
    deliveries: list[tuple[int, int, int]] = []
    last_infos = {rid: dict(infos[rid]) for rid in robot_ids}
    completed = truncated = False
    steps = 0
    while env.agents and not (completed or truncated):
        state = env.state() if privileged else None
        actions = {}
        for robot_id in env.agents:
            policy = policies[robot_id]
            if robot_id in privileged:
                actions[robot_id] = policy.act(observations[robot_id], state)
            else:
                actions[robot_id] = policy.act(observations[robot_id])
            label = str(getattr(policy, "behaviour", ""))
            behaviours[robot_id][label] = behaviours[robot_id].get(label, 0) + 1
        observations, _, terminations, truncations, infos = env.step(actions)
        steps += 1
        for index, robot_id in enumerate(robot_ids):
            if robot_id not in infos:
                continue
            info = infos[robot_id]
            last_infos[robot_id] = dict(info)
            now = (int(info["deliveries_a"]), int(info["deliveries_b"]))
            before = delivered[robot_id]
            deliveries.extend((steps, index, 1) for _ in range(now[0] - before[0]))
            deliveries.extend((steps, index, 2) for _ in range(now[1] - before[1]))
            delivered[robot_id] = now
        completed = any(terminations.values())
        truncated = not completed and any(truncations.values())
    # The last behaviours, for the status panel of a picture of the final state.
    env.annotate({rid: str(getattr(policies[rid], "behaviour", "")) for rid in robot_ids})
    robots = tuple(
        RobotRecord(
            robot_id=robot_id,
            policy=spec,
            **{counter: int(last_infos[robot_id].get(counter, 0)) for counter in COUNTERS},
            behaviours=dict(sorted(behaviours[robot_id].items())),
        )
        for robot_id, spec in zip(robot_ids, specs, strict=True)
    )
    config_dict = config.to_dict()
    record = EpisodeRecord(
        key=episode_key(config_dict, specs, seed),
        config=config_dict,
        team=specs,
        seed=int(seed),
        completed=completed,
        truncated=truncated,
        steps=steps,
        n_targets=config.n_targets,
        deliveries=tuple(deliveries),
        robots=robots,
        wall_time_s=time.perf_counter() - started,
    )
    return record, env
