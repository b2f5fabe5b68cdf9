import json

import pytest
from experiment_helpers import (
    SMALL_WORLD,
    TINY_WORLD,
    WANDER,
    FirstDrawPolicy,
    StateReadingPolicy,
)

from experiments.episodes.episode import EpisodeRecord, episode_key, run_episode
from experiments.episodes.seeds import policy_rng
from stigmergy import ForagingConfig


@pytest.fixture(scope="module")
def tiny_records():
    return [run_episode(TINY_WORLD | {"n_robots": 2}, WANDER, seed) for seed in range(8)]


def test_same_inputs_give_equal_records():
    first = run_episode(SMALL_WORLD | {"n_robots": 3}, WANDER, 5)
    second = run_episode(ForagingConfig(**SMALL_WORLD, n_robots=3), {"policy": WANDER}, 5)
    assert first == second
    assert first.to_dict() | {"wall_time_s": 0} == second.to_dict() | {"wall_time_s": 0}


def test_another_seed_gives_another_episode():
    first = run_episode(SMALL_WORLD, WANDER, 1)
    second = run_episode(SMALL_WORLD, WANDER, 2)
    assert first.key != second.key
    assert first.robots != second.robots


def test_record_holds_every_parameter_seed_and_team():
    record = run_episode(SMALL_WORLD | {"n_robots": 2}, WANDER, 3)
    assert record.config == ForagingConfig(**SMALL_WORLD, n_robots=2).to_dict()
    assert record.seed == 3
    assert record.team == ({"policy": WANDER}, {"policy": WANDER})
    assert record.key == episode_key(record.config, record.team, 3)
    assert [r.robot_id for r in record.robots] == ["robot_0", "robot_1"]


def test_truncated_and_completed_episodes_are_told_apart(tiny_records):
    outcomes = {record.completed for record in tiny_records}
    assert outcomes == {True, False}, "the tiny world should finish some episodes, not all"
    for record in tiny_records:
        assert record.completed != record.truncated
        if record.completed:
            assert record.delivered == record.n_targets == 1
            assert record.steps == record.deliveries[-1][0] < TINY_WORLD["max_cycles"]
        else:
            assert record.steps == TINY_WORLD["max_cycles"]
            assert record.delivered < record.n_targets


def test_deliveries_agree_with_the_robots_counters(tiny_records):
    for record in tiny_records:
        for index, robot in enumerate(record.robots):
            mine = [d for d in record.deliveries if d[1] == index]
            assert robot.deliveries_a == sum(1 for d in mine if d[2] == 1)
            assert robot.deliveries_b == sum(1 for d in mine if d[2] == 2)
        steps = [d[0] for d in record.deliveries]
        assert steps == sorted(steps) and all(1 <= s <= record.steps for s in steps)
        assert record.total("moves") == sum(r.moves for r in record.robots)
        assert sum(sum(r.behaviours.values()) for r in record.robots) == 2 * record.steps


def test_record_round_trips_through_json(tiny_records):
    for record in tiny_records:
        again = EpisodeRecord.from_dict(json.loads(json.dumps(record.to_dict())))
        assert again == record
        assert again.wall_time_s == record.wall_time_s


def test_wall_time_is_not_part_of_equality(tiny_records):
    record = tiny_records[0]
    slower = EpisodeRecord.from_dict(record.to_dict() | {"wall_time_s": 99.0})
    assert slower == record
    assert record.wall_time_s > 0


def test_metrics_are_consistent(tiny_records):
    for record in tiny_records:
        figures = record.metrics()
        assert figures["completed"] == float(record.completed)
        assert figures["delivered_share"] == record.delivered / record.n_targets
        assert figures["efficiency"] == pytest.approx(
            1000 * record.delivered / (record.steps * record.n_robots)
        )


def test_policies_get_the_documented_generators():
    FirstDrawPolicy.draws.clear()
    team = ["experiment_helpers:FirstDrawPolicy"] * 3
    run_episode(TINY_WORLD | {"n_robots": 3, "max_cycles": 2}, team, 17)
    assert FirstDrawPolicy.draws == [float(policy_rng(17, i).random()) for i in range(3)]


def test_privileged_policies_get_the_world_state():
    StateReadingPolicy.seen.clear()
    record = run_episode(TINY_WORLD | {"n_robots": 2, "max_cycles": 5}, StateReadingPolicy, 0)
    assert record.team[0]["policy"] == "experiment_helpers:StateReadingPolicy"
    # both robots see both robots in the state's robot channel, every step
    assert StateReadingPolicy.seen == [2] * 10


def test_a_team_of_the_wrong_size_fails_before_running():
    with pytest.raises(ValueError, match="2 policies for 3 robots"):
        run_episode(TINY_WORLD | {"n_robots": 3}, [WANDER, WANDER], 0)


def test_the_record_and_the_report_name_the_path_each_episode_took(tmp_path):
    from experiments.episodes.episode import simulate
    from experiments.reports.report import paths_text

    compiled, _ = simulate(TINY_WORLD | {"n_robots": 2}, "reactive", 1)
    alone, _ = simulate(TINY_WORLD | {"n_robots": 2}, "privileged_planner", 1)
    assert (compiled.path, compiled.path_note) == ("compiled", "")
    assert alone.path == "per_robot" and "'privileged_planner' has no batched" in alone.path_note
    assert alone.to_dict()["path"] == "per_robot"
    assert type(alone).from_dict(alone.to_dict()).path_note == alone.path_note

    class Stored:  # the two records as a study's results hold them
        records = {"a": compiled, "b": alone}

    text = paths_text(Stored)
    assert "1 in the compiled loop; 1 one robot at a time" in text
    assert "'privileged_planner' has no batched or compiled form" in text
