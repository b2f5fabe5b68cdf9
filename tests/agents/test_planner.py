"""The privileged planner: the deliberative upper bound, alone and in crowds."""

from __future__ import annotations

import pytest

from agents.planner import PrivilegedPlanner

from .conftest import run


def test_one_planner_clears_the_paper_world_far_faster_than_the_reactive_robot():
    planner = run("privileged_planner", seed=0)
    reactive = run("reactive", seed=0)
    assert planner.completed
    assert planner.total("moves") < reactive.total("moves") / 2


def test_a_crowd_of_planners_never_deadlocks():
    episode = run(
        "privileged_planner",
        seed=2,
        n_robots=8,
        width=12,
        height=12,
        n_type_a=10,
        n_type_b=2,
        n_obstacles=1,
        goal_length=3,
        max_cycles=3000,
    )
    assert episode.completed


def test_staged_collection():
    episode = run(
        "privileged_planner",
        seed=1,
        width=15,
        height=15,
        n_type_a=4,
        n_type_b=3,
        n_obstacles=1,
        goal_length=4,
        collect_type_b=True,
    )
    assert episode.completed
    assert episode.total("deliveries_b") == 3


def test_patience_is_validated():
    with pytest.raises(ValueError, match="patience"):
        PrivilegedPlanner(patience=-1)
