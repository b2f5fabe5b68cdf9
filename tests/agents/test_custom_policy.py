"""A policy written from the documented example runs in a team with the built-ins."""

from __future__ import annotations

import re

import agents
import agents.base
import agents.planner

from .conftest import compiled, run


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
    assert compiled(team["robot_2"]).values["travel_level"] == 2
    assert type(compiled(team["robot_3"])).__name__ == "ReactivePolicy"
    # The compiled robots drive one robot each, as per-robot policies.
    assert all(isinstance(policy, agents.Policy) for policy in team.values())


def test_every_built_in_policy_acts_with_one_action_type_a_plain_int():
    import stigmergy
    from experiments.episodes.episode import make_policies, team_actions

    team = ["reactive", "stigmergic", "random", "privileged_planner"]
    env = stigmergy.parallel_env(n_robots=len(team), max_cycles=50)
    observations, _ = env.reset(seed=0)
    policies = make_policies(env, [{"policy": name} for name in team], 0)
    for _ in range(30):
        actions, _ = team_actions(env, policies, observations)
        for robot_id, action in actions.items():
            assert type(action) is int, (policies[robot_id].name, action)
            assert env.action_space(robot_id).contains(action)
        observations, *_ = env.step(actions)
