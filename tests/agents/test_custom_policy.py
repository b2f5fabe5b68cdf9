"""A policy written from the documented example runs in a team with the built-ins."""

from __future__ import annotations

import re

import numpy as np
import pytest

import agents
import agents.base

from .conftest import run


def _documented_example() -> type:
    """The custom-policy example of agents/base.py's docstring, executed as written."""
    doc = agents.base.__doc__
    block = doc.split("A complete custom policy::", 1)[1]
    lines = [line[4:] for line in block.splitlines() if line.startswith("    ") or not line]
    source = "\n".join(lines).strip("\n")
    namespace: dict = {}
    exec(compile(source, "agents/base.py docstring", "exec"), namespace)
    classes = [
        v for v in namespace.values() if isinstance(v, type) and issubclass(v, agents.Policy)
    ]
    custom = [c for c in classes if c is not agents.Policy]
    assert len(custom) == 1, re.sub(r"\s+", " ", source)[:200]
    return custom[0]


def test_the_documented_custom_policy_runs_in_a_mixed_team():
    custom = _documented_example()
    team = [custom, "reactive", "stigmergic", "random", "privileged_planner"]
    labels = {}

    def watch(episode, _):
        for robot_id, policy in episode.policies.items():
            labels.setdefault(robot_id, set()).add(policy.behaviour)

    episode = run(team, seed=4, n_robots=5, max_steps=400, on_step=watch)
    assert episode.steps == 400 or episode.completed
    moves = {robot_id: int(info["moves"]) for robot_id, info in episode.infos.items()}
    assert moves["robot_0"] > 0, "the custom robot never moved"
    assert labels["robot_0"] <= {"turn", "forward", "idle"}
    assert all(m > 0 for m in moves.values())


def test_make_team_takes_classes_names_tables_and_import_specs():
    custom = _documented_example()
    team = agents.make_team(
        [
            custom,
            "reactive",
            {"policy": "stigmergic", "travel_level": 2},
            "agents.reactive:ReactivePolicy",
        ],
        ["robot_0", "robot_1", "robot_2", "robot_3"],
    )
    assert isinstance(team["robot_0"], custom)
    assert team["robot_2"].travel_level == 2
    assert type(team["robot_3"]).__name__ == "ReactivePolicy"


def test_shared_action_arrays_cannot_be_modified_by_a_caller():
    episode = run("reactive", seed=0, max_steps=3)
    policy = episode.policies["robot_0"]
    action = policy._actions[1][0]
    with pytest.raises(ValueError):
        action[0] = 3
    assert np.array_equal(action, [1, 0])
