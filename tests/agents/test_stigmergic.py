"""The stigmergic robot: what it lays, how it finds its way back, what it avoids."""

from __future__ import annotations

import numpy as np
import pytest

import agents
from agents.odometry import FORWARD
from agents.stigmergic import StigmergicPolicy
from stigmergy.constants import decode_action
from stigmergy.fixtures import world_from_ascii

from .conftest import LoopMonitor, run

CLUSTER_WORLD = """
    ####################
    #..................#
    #..................#
    #.............aa...#
    #.............aa...#
    #..................#
    #..................#
    #..................#
    #..................#
    #..................#
    #..................#
    #..................#
    #>.................#
    #AAAAA.............#
    ####################
"""


def test_deposits_travel_marks_searching_and_a_strong_trail_carrying():
    config, world = world_from_ascii(CLUSTER_WORLD)
    levels = {"carrying": set(), "searching": set(), "turning": set()}
    policy = StigmergicPolicy()
    original = policy.act

    def spy(observation):
        action = original(observation)
        motion, level = decode_action(action)
        if motion in (2, 3):
            levels["turning"].add(level)
        elif motion != FORWARD or policy._following:
            pass  # following its trail back, the robot lays nothing
        elif observation["carrying"][0]:
            levels["carrying"].add(level)
        else:
            levels["searching"].add(level)
        return action

    policy.act = spy
    run([policy], config=config, world=world, max_steps=800)
    top = config.n_deposit_levels - 1
    assert levels["carrying"] == {top}
    assert levels["searching"] == {1}
    assert levels["turning"] == {0}


def test_follows_its_own_trail_back_to_the_cluster_after_a_delivery():
    config, world = world_from_ascii(CLUSTER_WORLD)
    cluster = world.resource_pos
    record = {"delivered": None, "back": None, "following": 0}

    def watch(episode, _):
        policy = episode.policies["robot_0"]
        if record["delivered"] is None and episode.total("deliveries_a") == 1:
            record["delivered"] = episode.steps
        if record["delivered"] is not None and record["back"] is None:
            record["following"] += policy.behaviour == "follow trail"
            row, col = episode.env.world.state.robot_pos[0]
            distance = np.abs(cluster - (row, col)).max(axis=1).min()
            if distance <= 1:
                record["back"] = episode.steps

    run("stigmergic", config=config, world=world, max_steps=1500, on_step=watch)
    assert record["delivered"] is not None
    assert record["back"] is not None, "never came back to the cluster"
    assert record["following"] >= 10
    # The way back is about as long as the way there (~14 cells), not a sweep.
    assert record["back"] - record["delivered"] < 40


def _far_cluster_world() -> str:
    """A 28×28 arena: the goal in the south-west, a patch of 9 resources far north-east."""
    rows = ["#" * 30]
    for row in range(1, 29):
        cells = ["."] * 28
        if row == 28:
            cells[:6] = ["A"] * 6
        if 3 <= row <= 5:
            cells[21:24] = ["a"] * 3
        if row == 27:
            cells[0] = ">"
        rows.append("#" + "".join(cells) + "#")
    rows.append("#" * 30)
    return "\n".join(rows)


def test_a_far_cluster_costs_fewer_moves_than_for_the_reactive_robot():
    config, world = world_from_ascii(_far_cluster_world())
    reactive = run("reactive", config=config, world=world)
    stigmergic = run("stigmergic", config=config, world=world)
    assert reactive.completed and stigmergic.completed
    assert stigmergic.total("moves") < 0.8 * reactive.total("moves")


def test_a_lane_marked_by_another_robot_is_left():
    policy = StigmergicPolicy(avoid_threshold=0.5)
    policy.observation = {
        "pheromone_others": np.array([[0, 0.6, 0], [0, 0, 0], [0, 0, 0]], dtype=np.float32),
        "pheromone_own": np.zeros((3, 3), dtype=np.float32),
    }
    assert policy.covered_ahead()
    policy.observation["pheromone_others"][0, 1] = 0.4
    assert not policy.covered_ahead()


def test_parameters_are_validated_with_their_names():
    with pytest.raises(ValueError, match="follow_ratio"):
        StigmergicPolicy(follow_ratio=2.0)
    with pytest.raises(ValueError, match="travel_level"):
        StigmergicPolicy(travel_level=-1)
    with pytest.raises(ValueError, match="bad parameters"):
        agents.make("stigmergic", trail_strength=3)
    config, world = world_from_ascii(CLUSTER_WORLD)
    with pytest.raises(ValueError, match="trail_level=9"):
        run({"policy": "stigmergic", "trail_level": 9}, config=config, world=world, max_steps=1)


def test_a_team_shares_the_work_without_loops():
    monitor = LoopMonitor()
    episode = run(
        "stigmergic",
        seed=1,
        n_robots=4,
        layout="clustered",
        on_step=monitor,
    )
    assert episode.completed
    assert monitor.stuck == []


def test_the_stigmergic_robot_overrides_only_public_hooks_of_the_reactive_one():
    from agents.base import Policy
    from agents.planner import PrivilegedPlanner
    from agents.reactive import ReactivePolicy

    for subclass, parent in ((StigmergicPolicy, ReactivePolicy), (PrivilegedPlanner, Policy)):
        overridden = {
            name
            for name, value in vars(subclass).items()
            if callable(value) and hasattr(parent, name) and not name.startswith("__")
        }
        assert overridden and all(not name.startswith("_") for name in overridden), overridden
    hooks = ("on_reset", "decide", "explore", "covered_ahead", "column_rule_allowed",
             "deposit_level", "on_grab", "on_delivery")  # fmt: skip
    for hook in hooks:
        assert f":meth:`{hook}`" in ReactivePolicy.__doc__, hook  # documented in the list
        assert getattr(ReactivePolicy, hook).__doc__, hook  # with its contract
