"""A minimal episode loop for the policy tests (independent of ``experiments``)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import agents
import stigmergy

# Tests import the helpers of this folder (compiled_twins).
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
            infos[robot_id],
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
