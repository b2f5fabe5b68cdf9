"""An episode's interference and timing figures from its counters, behaviours and deliveries."""

import math

import pytest
from experiment_helpers import SMALL_WORLD

from experiments.episodes import interference
from experiments.episodes.episode import EpisodeRecord, RobotRecord, run_episode
from stigmergy.counters import COUNTERS


def robot(index, behaviours=None, **counts):
    counters = dict.fromkeys(COUNTERS, 0) | counts
    return RobotRecord(f"robot_{index}", {"policy": "reactive"}, counters, behaviours or {})


def test_figures_by_hand():
    robots = (
        robot(0, laser_on_robot=10, waits=4, blocked_by_robot=2, blocked_by_wall=1,
              near_goal=30, behaviours={"find goal": 20, "wander": 80}),
        robot(1, laser_on_robot=30, waits=0, blocked_by_robot=6, blocked_by_wall=3,
              near_goal=50, behaviours={"find goal": 60, "wander": 40}),
    )  # fmt: skip
    record = EpisodeRecord(
        key="k", config={}, team=({"policy": "reactive"},) * 2, seed=0, completed=True,
        truncated=False, steps=100, n_targets=3,
        deliveries=((40, 0, 1), (55, 1, 1), (90, 0, 1)), robots=robots,
    )  # fmt: skip
    figures = interference.figures(record)
    # 200 robot-steps: 40 seeing a robot, 4 waiting, 8 and 4 blocked, 80 finding the goal.
    assert figures["laser_on_robot_share"] == 0.2
    assert figures["waits_share"] == 0.02
    assert (figures["blocked_by_robot_share"], figures["blocked_by_wall_share"]) == (0.04, 0.02)
    assert figures["find_goal_share"] == 0.4
    assert figures["goal_crowding"] == 0.8  # 80 robot-steps near the goal over 100 steps
    assert (figures["first_delivery"], figures["median_delivery"]) == (40, 55)
    assert figures["last_delivery"] == 90
    empty = interference.figures(record.__class__(**(record.__dict__ | {"deliveries": ()})))
    assert math.isnan(empty["first_delivery"]) and math.isnan(empty["last_delivery"])


def test_a_real_episode_has_every_figure_in_its_metrics():
    record = run_episode(SMALL_WORLD | {"n_robots": 4, "max_cycles": 600}, "reactive", 2)
    metrics = record.metrics()
    assert set(interference.FIGURES) <= set(metrics)
    assert metrics["blocked_moves"] == metrics["blocked_by_robot"] + metrics["blocked_by_wall"]
    assert 0 < metrics["find_goal_share"] < 1
    assert metrics["laser_on_robot_share"] == pytest.approx(
        record.total("laser_on_robot") / (record.steps * 4)
    )
    if record.deliveries:
        assert metrics["first_delivery"] == record.deliveries[0][0]
