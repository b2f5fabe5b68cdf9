"""Driving a compiled twin beside the per-robot policies it stands for, step by step.

Shared by the tests of the compiled policies (importable as ``compiled_twins``: pytest
puts this folder on ``sys.path``). :func:`compare` runs one seeded episode with the
Python policies while the batch decides on the same observations, and fails at the
first step where any robot's action or behaviour label differs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

import stigmergy
from experiments.seeds import policy_rng
from stigmergy.config import ForagingConfig
from stigmergy.constants import decode_action
from stigmergy.knowledge import Knowledge
from stigmergy.sensor_table import SENSORS


@dataclass
class Comparison:
    """What one compared episode met: its length, every label, the batch and the Python
    policies (to read what they counted)."""

    steps: int = 0
    labels: set[str] = field(default_factory=set)
    batch: Any = None
    policies: list[Any] = field(default_factory=list)
    #: (motion, label) pairs the robots chose, and the deposit levels they sent.
    decisions: set[tuple[int, str]] = field(default_factory=set)
    deposit_levels: set[int] = field(default_factory=set)


def compare(
    world: str,
    config: dict,
    n_robots: int,
    seed: int,
    params: dict,
    policy_class: type,
    batch_class: type,
    describe: Callable[[Any], str],
) -> Comparison:
    """Drive one episode of ``config`` (named ``world``) with ``policy_class(**params)``
    robots, ``batch_class(**params)`` deciding alongside; fail at the first step where
    any robot's action or label differs (``describe(policy)``: its state, for the
    message), or where the generators end in different states."""
    world_config = ForagingConfig.from_mapping({**config, "n_robots": n_robots})
    env = stigmergy.parallel_env(config=world_config)
    observations, infos = env.reset(seed=seed)
    ids = env.possible_agents
    knowledge = [Knowledge.from_mapping(infos[rid]) for rid in ids]
    space, actions_space = env.observation_space(ids[0]), env.action_space(ids[0])
    policies = []
    for index, robot_id in enumerate(ids):
        policy = policy_class(**params)
        policy.reset(robot_id, space, actions_space, policy_rng(seed, index), knowledge[index])
        policies.append(policy)
    batch = batch_class(**params)
    batch.reset(ids, space, actions_space, [policy_rng(seed, i) for i in range(n_robots)],
                knowledge)  # fmt: skip
    result = Comparison(batch=batch, policies=policies)
    while env.agents:
        result.steps += 1
        stacked = {
            s.name: np.stack([observations[rid][s.name] for rid in ids]) for s in SENSORS
        }
        compiled = batch.act_batch(stacked).tolist()
        for index, (policy, robot_id) in enumerate(zip(policies, ids, strict=True)):
            action = policy.act(observations[robot_id])
            label = batch.behaviours[batch.behaviour_codes[index]]
            if (action, policy.behaviour) != (compiled[index], label):
                pytest.fail(
                    f"{world} world, seed {seed}, {n_robots} robots, {params}: step "
                    f"{result.steps}, {robot_id}: Python {action} {policy.behaviour!r}, "
                    f"compiled {compiled[index]} {label!r}; Python state {describe(policy)}"
                )
            result.labels.add(label)
            result.decisions.add((policy.last_motion, label))
            result.deposit_levels.add(decode_action(action)[1])
        actions = dict(zip(ids, compiled, strict=True))  # deposit levels included
        observations, _, terminations, truncations, _ = env.step(actions)
        if any(terminations.values()) or any(truncations.values()):
            break
    batch.sync_generators()
    for index, policy in enumerate(policies):
        assert batch.rngs[index].bit_generator.state == policy.rng.bit_generator.state, (
            f"robot_{index}: the compiled policy drew a different number of random values"
        )
    env.close()
    return result
