"""The matched controls (site fidelity, the correlated random walk, the matched pheromone
pair) and the rich-find recruitment: each differs from the policy it ablates only where
its one mechanism acts."""

from __future__ import annotations

import numpy as np
import pytest

import agents
from agents.batch import OneRobot
from agents.stigmergic import StigmergicPolicy
from experiments import run_episode
from experiments.episodes.episode import simulate
from stigmergy.constants import N_MOTIONS, decode_action
from stigmergy.fixtures import world_from_ascii

from .conftest import compiled, run
from .test_stigmergic import CLUSTER_WORLD

#: One resource alone, far from the walls: after its grab no heat is left in the window.
LONE_WORLD = """
    ####################
    #..................#
    #..................#
    #..................#
    #.............a....#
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
#: Two resources apart: back at the first one's cell the robot finds no heat and looks round.
TWO_WORLD = """
    ####################
    #..................#
    #..................#
    #..................#
    #.............a....#
    #..................#
    #..................#
    #..................#
    #..................#
    #.a................#
    #..................#
    #..................#
    #>.................#
    #AAAAA.............#
    ####################
"""


def _values(spec) -> dict:
    return compiled(agents.make(spec)).values


def test_every_control_differs_from_the_policy_it_ablates_in_its_preset_alone():
    for name, (base, preset, _) in agents.CONTROLS.items():
        control, ablated = _values(name), _values(base)
        changed = {k for k in control if control[k] != ablated[k]}
        assert changed == set(preset), (name, changed)
    matched = _values("pheromone_matched")
    assert matched["restart_sweep"] is False and matched["sense_pheromone"] is True
    assert type(compiled(agents.make("site_fidelity"))).__name__ == "ReactivePolicy"
    assert type(compiled(agents.make("rich_no_recruitment"))) is StigmergicPolicy


def _trajectory(spec, world_text: str = CLUSTER_WORLD, steps: int = 1500):
    """(step, row, col, heading, action, behaviour) of one robot, and its deliveries."""
    config, world = world_from_ascii(world_text)
    rows: list[tuple] = []

    def watch(episode, _):
        state = episode.env.world.state
        policy = episode.policies["robot_0"]
        row, col = state.robot_pos[0].tolist()
        rows.append((episode.steps, row, col, int(state.robot_heading[0]), policy.behaviour))

    episode = run(spec, config=config, world=world, max_steps=steps, on_step=watch)
    return rows, episode


def _first(rows, label: str) -> int:
    return next(i for i, row in enumerate(rows) if row[4] == label)


def test_site_fidelity_is_memory_only_until_its_first_delivery_then_returns_to_the_grab():
    memory, _ = _trajectory("memory_only", TWO_WORLD)
    site, episode = _trajectory("site_fidelity", TWO_WORLD)
    first_drop = _first(site, "detect goal: drop")
    assert memory[: first_drop + 1] == site[: first_drop + 1]
    assert memory != site
    # After the drop it walks back to where it last grabbed, and looks round there.
    grabs = [i for i, row in enumerate(site[:first_drop]) if row[4] == "detect reward: grab"]
    grab_cell = site[grabs[-1]][1:3]
    back = _first(site, "return to grab site")
    assert back > first_drop
    look = next(i for i in range(back, len(site)) if site[i][4] == "look around")
    assert site[look][1:3] == grab_cell
    assert {row[4] for row in site[back:look]} == {"return to grab site"}
    assert "look around" not in {row[4] for row in memory}
    assert episode.total("deliveries_a") == 2


def test_the_correlated_walk_is_reactive_until_its_search_begins():
    sweep, _ = _trajectory("reactive", steps=600)
    walk, _ = _trajectory("correlated_walk", steps=600)
    search = _first(walk, "random walk")
    assert _first(sweep, "wander") == search
    assert sweep[:search] == walk[:search]
    assert "wander" not in {row[4] for row in walk}


def test_a_walk_of_full_persistence_turns_only_where_the_way_is_blocked():
    policy = OneRobot(compiled(agents.make({"policy": "correlated_walk", "walk_persistence": 1.0})))
    config, world = world_from_ascii(CLUSTER_WORLD)
    original = policy.act
    turns_in_the_open: list[int] = []

    def spy(observation):
        action = original(observation)
        motion, _ = decode_action(action)
        robot = policy.batch.robots[0]
        if policy.behaviour == "random walk" and motion != 1 and int(robot["queue_len"]) == 1:
            # the first 45° of a 90° turn: only with nothing free ahead
            turns_in_the_open.append(int(observation["laser"][0]))
        return action

    policy.act = spy
    walked = {"n": 0}

    def count(episode, _):
        walked["n"] += episode.policies["robot_0"].behaviour == "random walk"

    run([policy], config=config, world=world, max_steps=1500, on_step=count)
    assert walked["n"] > 100 and turns_in_the_open and set(turns_in_the_open) == {0}


def _record(team, **world):
    base = {"n_robots": 1, "layout": "clustered", "max_cycles": 4000, **world}
    return run_episode(base, team, seed=3)


def test_the_matched_pair_differs_only_in_what_it_reads():
    # Laying nothing, the robot senses an empty field either way: equal records.
    silent = {"travel_level": 0, "trail_level": 0}
    on = _record({"policy": "pheromone_matched", **silent})
    off = _record({"policy": "pheromone_matched_off", **silent})
    assert (on.steps, on.robots[0].counters, on.robots[0].behaviours) == (
        off.steps, off.robots[0].counters, off.robots[0].behaviours,
    )  # fmt: skip
    # Laying its marks, reading them changes the episode.
    assert _record("pheromone_matched").robots[0].behaviours != _record(
        "pheromone_matched_off"
    ).robots[0].behaviours


def test_rich_recruitment_switched_off_is_todays_rule():
    world = {"n_robots": 8, "layout": "clustered", "max_cycles": 3000}
    today = run_episode(world, "stigmergic", seed=5)
    neutral = run_episode(
        world, {"policy": "rich_recruitment", "trail_heat": 0.0, "dud_cooldown": 0,
                "recruit_threshold": 1.5}, seed=5,
    )  # fmt: skip
    assert [r.to_dict() | {"policy": None} for r in today.robots] == [
        r.to_dict() | {"policy": None} for r in neutral.robots
    ]
    assert sum(r.policy_counters["recruitments"] for r in today.robots) > 0


@pytest.mark.parametrize("team", ["stigmergic", "rich_recruitment"])
def test_recruitment_outcomes_are_counted_alike_on_every_path(team):
    world = {"n_robots": 6, "layout": "clustered", "max_cycles": 2500}
    records = []
    for path in ("compiled", "batched", "per_robot"):
        record, env = simulate(world, team, 2, path=path)
        env.close()
        assert record.path == path
        records.append(record)
    counted = [[r.policy_counters for r in record.robots] for record in records]
    assert counted[0] == counted[1] == counted[2]
    for robot in counted[0]:
        outcomes = robot["recruit_grabs"] + robot["recruit_nowhere"]
        # every run has one outcome, but for one still within its horizon at the end
        assert robot["recruitments"] - 1 <= outcomes <= robot["recruitments"]


def _carrying_levels(spec) -> set[int]:
    """Deposit levels sent on forward moves while carrying, after foraging began."""
    config, world = world_from_ascii(LONE_WORLD)
    policy = OneRobot(compiled(agents.make(spec)))
    original, levels = policy.act, set()

    def spy(observation):
        action = original(observation)
        motion, level = action % N_MOTIONS, action // N_MOTIONS
        robot = policy.batch.robots[0]
        if motion == 1 and observation["carrying"][0] and robot["phase"] == 3:
            levels.add(int(level))
        return action

    policy.act = spy
    episode = run([policy], config=config, world=world, max_steps=1500)
    assert episode.completed
    return levels


def test_a_find_with_no_heat_left_lays_travel_marks_home():
    assert _carrying_levels("stigmergic") == {3}
    assert _carrying_levels({"policy": "stigmergic", "trail_heat": 0.5}) == {1}


def test_records_keep_the_policy_counters_and_read_old_ones_without():
    record = _record("stigmergic")
    data = record.robots[0].to_dict()
    assert type(record.robots[0]).from_dict(data) == record.robots[0]
    del data["policy_counters"]
    assert type(record.robots[0]).from_dict(data).policy_counters == {}
    assert set(record.robots[0].policy_counters) == {
        "trails_laid", "recruitments", "recruit_grabs", "recruit_nowhere",
    }  # fmt: skip
    assert _record("memory_only").robots[0].policy_counters == {}
    assert np.isfinite(record.steps)
