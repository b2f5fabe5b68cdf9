"""docs/batching.md's batch policy, taken from the document itself, runs as written: on
the batched path, in a mixed team, and robot by robot where a Policy is expected."""

from pathlib import Path

import numpy as np
import pytest

from experiments.episodes.episode import simulate
from experiments.episodes.session import Session

from .conftest import python_blocks

DOC = Path(__file__).resolve().parents[2] / "docs" / "batching.md"
WORLD = dict(width=16, height=16, n_type_a=3, n_type_b=1, n_obstacles=1, goal_length=4,
             max_cycles=300)  # fmt: skip


@pytest.fixture
def marker_module(module_from_doc):
    module_from_doc(DOC, "class Marker", "marker")


def test_the_documented_batch_policy_marks_turns_and_agrees_across_paths(marker_module):
    config = dict(WORLD, n_robots=3)
    batched, env = simulate(config, "marker:Marker", 4, path="batched")
    per_robot, _ = simulate(config, "marker:Marker", 4, path="per_robot")
    assert batched == per_robot  # the per-robot path runs it through OneRobot
    for robot in batched.robots:
        assert set(robot.behaviours) == {"forward", "mark", "turn"}
        assert robot.behaviours["mark"] >= robot.behaviours["forward"] // 3 - 1
    assert np.asarray(env.pheromone_fields()).sum() > 0  # the marks were laid


def test_the_documented_mixed_team_runs(marker_module, capsys):
    run = next(b for b in python_blocks(DOC) if "run_episode(" in b)
    exec(compile(run, "docs/batching.md", "exec"), {})
    behaviours = eval(capsys.readouterr().out)  # the dict the block prints
    assert set(behaviours) <= {"forward", "mark", "turn"} and sum(behaviours.values()) == 300


def test_the_play_window_drives_a_batch_policy_robot_by_robot(marker_module):
    session = Session(dict(WORLD, n_robots=2), "marker:Marker", seed=4)
    try:
        for _ in range(20):
            session.step()
        assert set(session.behaviours.values()) <= {"forward", "mark", "turn"}
    finally:
        session.close()
    record, _ = simulate(dict(WORLD, n_robots=2, max_cycles=20), "marker:Marker", 4)
    assert sum(record.robots[0].behaviours.values()) == session.steps == 20
