"""A minimal episode loop for the policy tests (independent of ``experiments``), and ways
to read and call the compiled robots' rules from a test."""

from __future__ import annotations

import sys
from collections import Counter, namedtuple
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numba import njit

import agents
import stigmergy
from agents.batch import OneRobot
from agents.compiled_policy import CompiledPolicy
from agents.rules import memory as mem
from agents.rules.state import FORAGE
from stigmergy.constants import N_MOTIONS
from stigmergy.fixtures import world_from_ascii
from stigmergy.sensor_table import SENSORS

# Tests import the helpers of this folder.
sys.path.insert(0, str(Path(__file__).resolve().parent))


@dataclass
class Episode:
    """What a test needs to know about one finished (or cut short) episode."""

    env: Any
    policies: dict[str, Any]
    steps: int = 0
    completed: bool = False
    infos: dict[str, dict] = field(default_factory=dict)
    delivered: int = 0

    def total(self, counter: str) -> int:
        return sum(int(info[counter]) for info in self.infos.values())


def run(
    team: Any,
    *,
    seed: int = 0,
    config: Any = None,
    world: Any = None,
    max_steps: int | None = None,
    on_step: Callable[[Episode, dict], None] | None = None,
    **world_params: Any,
) -> Episode:
    """Run ``team`` (a spec or list of specs, or policy instances) for one episode."""
    env = stigmergy.parallel_env(config=config, world=world, **world_params)
    observations, infos = env.reset(seed=seed)
    ids = list(env.possible_agents)
    if isinstance(team, Sequence) and not isinstance(team, str):
        policies = {a: agents.make(spec) for a, spec in zip(ids, team, strict=True)}
    else:
        policies = {a: agents.make(team) for a in ids}
    for index, robot_id in enumerate(ids):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1, index)))
        policies[robot_id].reset(
            robot_id,
            env.observation_space(robot_id),
            env.action_space(robot_id),
            rng,
            env.knowledge,
        )
    episode = Episode(env=env, policies=policies, infos=infos)
    limit = max_steps if max_steps is not None else env.config.max_cycles
    while env.agents and episode.steps < limit:
        state = env.state() if any(p.privileged for p in policies.values()) else None
        actions = {}
        for robot_id in env.agents:
            policy = policies[robot_id]
            if policy.privileged:
                actions[robot_id] = policy.act(observations[robot_id], state)
            else:
                actions[robot_id] = policy.act(observations[robot_id])
        observations, _, terminations, _, infos = env.step(actions)
        episode.steps += 1
        episode.infos = infos
        if on_step is not None:
            on_step(episode, observations)
        if any(terminations.values()):
            episode.completed = True
    episode.delivered = episode.total("deliveries_a") + episode.total("deliveries_b")
    return episode


class LoopMonitor:
    """Flags robots caught in a loop, from the true world state (an outside view).

    The episode is cut into chunks of ``chunk`` steps. A robot is stuck at the end
    of a chunk when it grabbed and dropped nothing during that chunk and the one
    before, and at most ``new_share`` of the ``(row, col, heading)`` states it
    passed through were new, i.e. not met in the chunk before: a loop, small or
    large, repeats its states, while a robot that sweeps or travels keeps finding
    new ones.
    """

    def __init__(self, chunk: int = 400, new_share: float = 0.1) -> None:
        self.chunk = chunk
        self.new_share = new_share
        self.stuck: list[tuple[str, int]] = []  # (robot id, step at the chunk's end)
        self._states: dict[str, set] = {}
        self._before: dict[str, set] = {}
        self._progress: dict[str, list[int]] = {}

    def __call__(self, episode: Episode, observations: dict) -> None:
        state = episode.env.world.state
        for index, robot_id in enumerate(episode.env.possible_agents):
            row, col = state.robot_pos[index]
            self._states.setdefault(robot_id, set()).add(
                (int(row), int(col), int(state.robot_heading[index]))
            )
        if episode.steps % self.chunk:
            return
        for robot_id, info in episode.infos.items():
            progress = int(info["grabs"]) + int(info["drops"])
            history = self._progress.setdefault(robot_id, [])
            history.append(progress)
            states, before = self._states[robot_id], self._before.get(robot_id)
            idle = len(history) >= 3 and history[-1] == history[-3]
            if idle and before is not None and len(states - before) <= self.new_share * len(states):
                self.stuck.append((robot_id, episode.steps))
            self._before[robot_id] = states
            self._states[robot_id] = set()


def python_blocks(document: Any) -> list[str]:
    """The ```python blocks of a Markdown file, in order."""
    import re

    return re.findall(r"```python\n(.*?)```", document.read_text(), flags=re.S)


@pytest.fixture
def module_from_doc(tmp_path, monkeypatch):
    """``write(document, marker, name)``: the document's block holding ``marker`` becomes
    the importable module ``name`` for the test."""
    import sys

    written: list[str] = []

    def write(document: Any, marker: str, name: str) -> None:
        source = next(block for block in python_blocks(document) if marker in block)
        (tmp_path / f"{name}.py").write_text(source)
        monkeypatch.syspath_prepend(str(tmp_path))
        written.append(name)

    yield write
    for name in written:
        sys.modules.pop(name, None)


# -- the compiled robots from a test ------------------------------------------------------


def compiled(policy: Any) -> CompiledPolicy:
    """The compiled policy behind ``policy`` (a per-robot :class:`OneRobot` or itself)."""
    return policy.batch if isinstance(policy, OneRobot) else policy


def one_robot(policy: CompiledPolicy) -> OneRobot:
    """``policy`` driving one robot, where a per-robot policy is expected."""
    return OneRobot(policy)


def state(policy: Any, i: int = 0) -> dict[str, Any]:
    """Robot ``i``'s record, by field (:meth:`CompiledPolicy.robot_state`)."""
    return compiled(policy).robot_state(i)


def position(policy: Any, i: int = 0) -> tuple[int, int]:
    """The dead-reckoned ``(row, col)`` offset of robot ``i`` from its start cell."""
    record = compiled(policy).robots[i]
    return int(record["row"]), int(record["col"])


def cell(policy: Any, name: str, i: int = 0) -> tuple[int, int] | None:
    """The record's optional cell ``name`` (``heat_target``, ``goal_target``): ``(row,
    col)``, or None while its ``has_`` flag is down."""
    record = compiled(policy).robots[i]
    if not record[f"has_{name}"]:
        return None
    return int(record[f"{name}_row"]), int(record[f"{name}_col"])


def bounds(policy: Any, i: int = 0) -> tuple[int, int, int, int]:
    """The arena as robot ``i``'s sweeps know it: ``(row_min, row_max, col_min, col_max)``."""
    record = compiled(policy).robots[i]
    return tuple(
        int(record[f"bound_{end}"]) for end in ("row_min", "row_max", "col_min", "col_max")
    )


#: A robot's readings as the rules take them (the team step's ``sensed``).
Sensed = namedtuple("Sensed", [s.name for s in SENSORS])


def sensed_of(observation: dict[str, Any]) -> Sensed:
    """One robot's observation as the rules read it: a reading of shape (1,) as a number."""
    values = []
    for s in SENSORS:
        value = np.asarray(observation[s.name])
        values.append(value.reshape(-1)[0] if value.shape == (1,) else value)
    return Sensed(*values)


@njit
def call(rule: Any, *args: Any) -> Any:
    """``rule(*args)`` from Python: a rule has no CPython entry of its own (calling one
    directly crashes the interpreter), and ``rule.py_func`` runs only a rule that calls
    no other rule."""
    return rule(*args)


def memory_of(policy: Any, i: int = 0) -> mem.Memory:
    """Robot ``i``'s memory as its rules see it, with room for a step."""
    policy = compiled(policy)
    store = mem.ensure_room(policy.state[3], policy.robots[i], i)
    policy.state = (*policy.state[:3], store)
    return mem.Memory(*(part[i] for part in store))


def rule_args(policy: Any, observation: dict[str, Any], i: int = 0) -> tuple:
    """``(robot, params, m, sensed, rng)``: what a decision passes its rules for robot ``i``
    of ``policy`` (reset for an episode) on the readings ``observation``; the record and
    the memory are the policy's own, so a rule called with them writes its state."""
    policy = compiled(policy)
    return (
        policy.robots[i],
        policy.params_record[0],
        memory_of(policy, i),
        sensed_of(observation),
        policy.rng_states[i],
    )


_HOOK_CALLS: dict[Any, Any] = {}


def call_hook(policy: Any, hook: Any, observation: dict[str, Any], *extra: Any, i: int = 0):
    """``hook(h, robot, params, m, sensed, rng, *extra)`` (:func:`rule_args`) with
    ``policy``'s hooks ``h``: a hook, or any rule of that signature, called from a test as
    a decision would."""
    hooks = compiled(policy).hooks
    trampoline = _HOOK_CALLS.get(hooks)
    if trampoline is None:

        @njit
        def trampoline(function, robot, params, m, sensed, rng, *extra):
            return function(hooks, robot, params, m, sensed, rng, *extra)

        _HOOK_CALLS[hooks] = trampoline
    return trampoline(hook, *rule_args(policy, observation, i), *extra)


def observation(
    thermal: Any = None,
    *,
    heading: int = 0,
    laser: int = 6,
    own: Any = None,
    others: Any = None,
    carrying: int = 0,
    odometry: Any = (0, 0),
) -> dict[str, np.ndarray]:
    """One robot's observation on bare floor: the thermal and pheromone windows (3×3,
    row 0 ahead; zeros when not given), its heading, laser reading and odometry (where
    it is, from where it started: still at its start unless given)."""

    def window(values: Any) -> np.ndarray:
        return np.asarray(np.zeros((3, 3)) if values is None else values, dtype=np.float32)

    return {
        "laser": np.array([laser]),
        "colour": np.zeros(2, dtype=np.float32),
        "thermal": window(thermal),
        "heading": np.array([heading]),
        "carrying": np.array([carrying]),
        "blocked": np.array([0]),
        "stage": np.array([0]),
        "pheromone_own": window(own),
        "pheromone_others": window(others),
        "odometry": np.asarray(odometry, dtype=np.int64),
    }


def reset_alone(policy: CompiledPolicy, seed: int = 0, **world_params: Any) -> CompiledPolicy:
    """``policy`` reset for one robot of a world of ``world_params`` (the paper's by
    default), its readings to be given by hand."""
    env = stigmergy.parallel_env(**world_params)
    env.reset(seed=seed)
    reset_team(policy, env, seed)
    env.close()
    return policy


def reset_team(policy: CompiledPolicy, env: Any, seed: int) -> None:
    """Reset ``policy`` for every robot of ``env`` (just reset), robot ``i`` with the
    generator :func:`run` gives it."""
    ids = list(env.possible_agents)
    rngs = [
        np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1, i)))
        for i in range(len(ids))
    ]
    policy.reset(
        ids,
        env.observation_space(ids[0]),
        env.action_space(ids[0]),
        rngs,
        [env.knowledge] * len(ids),
    )


def true_position(env: Any, index: int = 0) -> tuple[int, int]:
    row, col = env.world.state.robot_pos[index]
    return int(row), int(col)


def forager(
    art: str, known_goal: Sequence[tuple[int, int]], policy_class: type | None = None, **params
) -> tuple[Any, OneRobot, dict]:
    """One robot of ``policy_class(**params)`` (reactive by default) on the world ``art``,
    past its lap: it knows the goal cells ``known_goal`` (grid cells, the first one its
    goal's (0, 0)) and the arena. Returns ``(env, policy, observation)``, ``policy`` a
    per-robot :class:`OneRobot`."""
    from agents.reactive import ReactivePolicy

    config, world = world_from_ascii(art)
    env = stigmergy.parallel_env(config=config, world=world)
    observations, infos = env.reset(seed=0)
    policy = OneRobot((policy_class or ReactivePolicy)(**params))
    policy.reset(
        "robot_0",
        env.observation_space("robot_0"),
        env.action_space("robot_0"),
        np.random.default_rng(0),
        env.knowledge,
    )
    start_row, start_col = true_position(env)
    interior = np.argwhere(~world.solid) - (start_row, start_col)  # in the odometry frame
    (row_min, col_min), (row_max, col_max) = interior.min(axis=0), interior.max(axis=0)
    record = policy.batch.robots[0]
    record["phase"] = FORAGE
    record["origin_row"], record["origin_col"] = (
        known_goal[0][0] - start_row,
        known_goal[0][1] - start_col,
    )
    for prefix in ("bound", "box"):  # the arena, and the cells of its lap
        record[f"{prefix}_row_min"], record[f"{prefix}_row_max"] = row_min, row_max
        record[f"{prefix}_col_min"], record[f"{prefix}_col_max"] = col_min, col_max
    memory = policy.batch.memory_view(0)  # after the box: the view keeps it in its window
    for row, col in known_goal:
        memory.add(mem.GOAL_A_CELLS, row - start_row, col - start_col)
    return env, policy, observations["robot_0"]


# -- a compiled team over an episode ------------------------------------------------------


@dataclass
class TeamEpisode:
    """What a compiled team did over one episode: its policy (to read its state after the
    episode), how often each behaviour label was shown, the ``(motion, label)`` pairs
    chosen and the deposit levels sent."""

    policy: CompiledPolicy
    env: Any
    steps: int = 0
    completed: bool = False
    infos: dict[str, dict] = field(default_factory=dict)
    behaviours: Counter[str] = field(default_factory=Counter)
    decisions: set[tuple[int, str]] = field(default_factory=set)
    deposit_levels: set[int] = field(default_factory=set)

    @property
    def labels(self) -> set[str]:
        return set(self.behaviours)

    def total(self, counter: str) -> int:
        return sum(int(info[counter]) for info in self.infos.values())

    @property
    def delivered(self) -> int:
        return self.total("deliveries_a") + self.total("deliveries_b")


def team_step(policy: CompiledPolicy) -> Callable[[tuple, np.ndarray, np.ndarray], None]:
    """``step(readings, actions, codes)``: the policy's compiled team step (:meth:`kernel`),
    as the compiled episode loop calls it, its state handed from call to call."""
    act, state = policy.kernel()

    def step(readings: tuple, actions: np.ndarray, codes: np.ndarray) -> None:
        nonlocal state
        state = act(state, readings, actions, codes)
        policy.take_state(state)

    return step


def run_team(
    policy: CompiledPolicy,
    *,
    seed: int = 0,
    config: Any = None,
    world: Any = None,
    max_steps: int | None = None,
    on_step: Callable[[TeamEpisode, dict], None] | None = None,
    **world_params: Any,
) -> TeamEpisode:
    """Run one episode with ``policy`` deciding for the whole team, as the compiled loop
    drives it (:func:`team_step`), each robot with the generator :func:`run` gives it."""
    env = stigmergy.parallel_env(config=config, world=world, **world_params)
    observations, infos = env.reset(seed=seed)
    ids = list(env.possible_agents)
    reset_team(policy, env, seed)
    episode = TeamEpisode(policy=policy, env=env, infos=infos)
    limit = max_steps if max_steps is not None else env.config.max_cycles
    names = [s.name for s in SENSORS]
    step = team_step(policy)
    actions = np.zeros(len(ids), dtype=np.int64)
    codes = policy.behaviour_codes
    while env.agents and episode.steps < limit:
        readings = tuple(
            np.stack([observations[robot_id][name] for robot_id in ids]) for name in names
        )
        step(readings, actions, codes)
        chosen = actions.tolist()
        for action, label in zip(chosen, policy.labels(), strict=True):
            episode.behaviours[label] += 1
            episode.decisions.add((action % N_MOTIONS, label))
            episode.deposit_levels.add(action // N_MOTIONS)
        observations, _, terminations, truncations, infos = env.step(
            dict(zip(ids, chosen, strict=True))
        )
        episode.steps += 1
        episode.infos = infos
        if on_step is not None:
            on_step(episode, observations)
        if any(terminations.values()):
            episode.completed = True
    policy.sync_generators()
    return episode
