"""The reactive robot's behaviours, each on a hand-built world, and whole episodes."""

from __future__ import annotations

import numpy as np
import pytest

import agents
import stigmergy
from agents.batch import OneRobot
from agents.reactive import ReactivePolicy
from agents.rules import memory as mem
from agents.rules import reactive as rules
from agents.rules.compiler import rule
from agents.rules.state import FIND_GOAL, FORWARD, REACTIVE_LABELS, TURN_LEFT, TURN_RIGHT
from agents.stigmergic import StigmergicPolicy
from stigmergy import draws
from stigmergy.constants import Motion, decode_action, encode_action
from stigmergy.fixtures import world_from_ascii

from .conftest import (
    LoopMonitor,
    cell,
    compiled,
    forager,
    observation,
    position,
    run,
    run_team,
    true_position,
)


@pytest.mark.parametrize("heading", [0, 2, 4, 6])
def test_wall_follower_finds_the_goal_from_every_start_heading(heading):
    config, world = world_from_ascii(
        """
        ##########
        #........#
        #........#
        #...##..A#
        #...##..A#
        #..0....A#
        #........#
        #..a....a#
        ##########
        """,
        headings={0: heading},
    )
    found = {}

    def watch(episode, _):
        robot = compiled(episode.policies["robot_0"]).robots[0]
        if robot["phase"] != FIND_GOAL and "cell" not in found:
            found["cell"] = true_position(episode.env)
            found["step"] = episode.steps

    run("reactive", config=config, world=world, max_steps=200, on_step=watch)
    assert "cell" in found, "the goal was never found"
    assert world.goal[found["cell"]] == 1
    assert found["step"] < 60


def test_avoidance_gets_round_a_4x4_obstacle_between_robot_and_goal():
    art = """
        ##############
        #............#
        #............#
        #....v.......#
        #....a.......#
        #............#
        #...####.....#
        #...####.....#
        #...####.....#
        #...####.....#
        #............#
        #....AA......#
        ##############
    """
    env, policy, seen_first = forager(art, [(11, 5), (11, 6)])
    seen, reading = [], seen_first
    for _ in range(120):
        readings, _, terminations, _, _ = env.step({"robot_0": policy.act(reading)})
        reading = readings["robot_0"]
        seen.append(policy.behaviour)
        if terminations["robot_0"]:
            break
    assert terminations["robot_0"], f"not delivered; behaviours {sorted(set(seen))}"
    assert "avoid obstacle" in seen
    assert "move to goal" in seen
    assert policy.batch.watchdog_detections.tolist() == [0]


BLIND = len(REACTIVE_LABELS)


@rule
def clumsy_decide(h, robot, params, m, sensed, rng):
    """The reactive decision, but now and then a blind forward move."""
    action, label = rules.decide(h, robot, params, m, sensed, rng)
    if draws.uniform(rng) < 0.25:
        robot.last_motion = FORWARD  # what it did, for its dead reckoning
        return FORWARD, BLIND
    return action, label


class Clumsy(ReactivePolicy):
    """A reactive robot that now and then moves forward blindly, into walls and robots."""

    name = "clumsy"
    behaviours = (*REACTIVE_LABELS, "blind forward")
    decide = clumsy_decide


def test_dead_reckoning_stays_exact_across_blocked_moves():
    config, world = world_from_ascii(
        """
        ############
        #..........#
        #.0..1.....#
        #......2...#
        #...##....A#
        #.3.##..a.A#
        #.....a.a.A#
        ############
        """,
        headings={0: 2, 1: 6, 2: 4, 3: 0},
    )
    starts = [tuple(p) for p in world.robot_pos.tolist()]
    # A policy updates its reckoning when it reads the next observation, so after
    # step k it still believes where its robot was after step k - 1.
    previous = list(starts)
    errors = []

    def check(episode, _):
        for index, robot_id in enumerate(episode.env.possible_agents):
            believed = position(episode.policies[robot_id])
            row, col = previous[index]
            if believed != (row - starts[index][0], col - starts[index][1]):
                errors.append((episode.steps, robot_id))
            previous[index] = true_position(episode.env, index)

    blind = []

    def check_and_count(episode, observations):
        check(episode, observations)
        blind.extend(p.behaviour == "blind forward" for p in episode.policies.values())

    episode = run(
        [OneRobot(Clumsy()), OneRobot(Clumsy()), OneRobot(Clumsy()), "reactive"],
        config=config,
        world=world,
        max_steps=600,
        on_step=check_and_count,
    )
    assert sum(blind) > 20
    assert episode.total("blocked_moves") > 20
    assert errors == []


def _fresh_forager():
    art = """
        ##########
        #.......a#
        #........#
        #...^....#
        #........#
        #........#
        #AAA.....#
        ##########
    """
    _, policy, _ = forager(art, [(6, 1), (6, 2), (6, 3)])
    return policy


def _motion(policy, thermal):
    return decode_action(policy.act(observation(thermal)))[0]


def test_thermal_rule_heads_for_the_hotter_column():
    policy = _fresh_forager()
    assert _motion(policy, [[0.1, 0.5, 0.1], [0.1, 0.6, 0.1], [0.1, 0.7, 0.1]]) == FORWARD
    assert policy.behaviour == "detect object: approach heat"

    # Left column hottest, its far row hotter than its near row: forward, then a 90° left.
    policy = _fresh_forager()
    left_far = [[0.6, 0.2, 0.0], [0.5, 0.2, 0.0], [0.4, 0.2, 0.0]]
    assert _motion(policy, left_far) == FORWARD
    assert policy.behaviour == "detect object: forward, then turn"
    assert [_motion(policy, left_far), _motion(policy, left_far)] == [TURN_LEFT, TURN_LEFT]

    policy = _fresh_forager()
    right_far = [[0.0, 0.2, 0.6], [0.0, 0.2, 0.5], [0.0, 0.2, 0.4]]
    assert _motion(policy, right_far) == FORWARD
    assert [_motion(policy, right_far), _motion(policy, right_far)] == [TURN_RIGHT, TURN_RIGHT]


def test_thermal_rule_turns_sharply_when_the_nearest_row_is_hottest():
    for thermal, turn in (
        ([[0.3, 0.1, 0.0], [0.5, 0.2, 0.0], [0.8, 0.3, 0.0]], TURN_LEFT),
        ([[0.0, 0.1, 0.3], [0.0, 0.2, 0.5], [0.0, 0.3, 0.8]], TURN_RIGHT),
    ):
        policy = _fresh_forager()
        assert _motion(policy, thermal) == turn  # at once, no forward move first
        assert policy.behaviour == "detect object: sharp turn"
        assert _motion(policy, thermal) == turn  # the second half of the 90° turn


def test_a_cell_hot_enough_for_a_resource_becomes_the_target():
    policy = _fresh_forager()
    # A resource on the cell one ahead and one to the left.
    assert _motion(policy, [[0.2, 0.2, 0.0], [0.5, 0.5, 0.1], [1.0, 0.8, 0.3]]) == FORWARD
    row, col = position(policy)
    assert cell(policy, "heat_target") == (row - 1, col - 1)


def test_known_type_b_heat_is_discounted():
    policy = _fresh_forager()
    row, col = position(policy)
    policy.batch.memory_view().add(mem.KNOWN_B_CELLS, row - 2, col - 1)  # two ahead, one left
    heat_of_b = [[0.8, 0.72, 0.55], [1.0, 0.8, 0.55], [0.8, 0.72, 0.55]]
    policy.act(observation(heat_of_b))
    assert cell(policy, "heat_target") is None
    assert not policy.behaviour.startswith("detect object")


def test_paper_world_is_cleared_by_one_robot():
    for seed in range(10):
        episode = run_team(ReactivePolicy(), seed=seed)
        assert episode.completed, f"seed {seed}: {episode.delivered} of 20 delivered"


def test_staged_mode_collects_type_b_after_all_of_a():
    episode = run(
        "reactive",
        seed=3,
        width=20,
        height=20,
        n_type_a=5,
        n_type_b=3,
        n_obstacles=1,
        goal_length=5,
        collect_type_b=True,
        max_cycles=6000,
    )
    assert episode.completed
    assert episode.total("deliveries_b") == 3


# A world where the column rule alone circles for ever. The last resource (row 15,
# col 11) lies under an obstacle, two cells from a type B the robot knows: with
# noise, the reading of its cell minus the heat discounted for the B can fall below
# ``resource_heat``, so no target cell is taken, and the column rule's sharp turns
# alternate on the spot (the paper's "singularity"); the heat patience only sends
# the robot round a larger loop back to the same place.
LOOP_WORLD = """
    ######################
    #....................#
    #....................#
    #....................#
    #...................A#
    #.......a.......a...A#
    #...................A#
    #...................A#
    #...a..a........a...A#
    #..b.................#
    #.####...a...........#
    #.####....####.......#
    #.####....####.......#
    #B####a...####.......#
    #B.......b####...bb..#
    #B........va.........#
    #B...................#
    #B...................#
    #....................#
    #....................#
    #....................#
    ######################
"""
LOOP_SEED = 25


def test_watchdog_gets_the_robot_out_of_a_loop_that_otherwise_persists():
    config, world = world_from_ascii(LOOP_WORLD)
    stuck_without = LoopMonitor()
    without = run(
        {"policy": "reactive", "watchdog": False},
        seed=LOOP_SEED,
        config=config,
        world=world,
        max_steps=3000,
        on_step=stuck_without,
    )
    assert not without.completed
    assert stuck_without.stuck, "without the watchdog the robot should be caught in a loop"

    stuck_with = LoopMonitor()
    with_watchdog = run(
        "reactive",
        seed=LOOP_SEED,
        config=config,
        world=world,
        max_steps=3000,
        on_step=stuck_with,
    )
    assert with_watchdog.completed
    assert stuck_with.stuck == []
    assert compiled(with_watchdog.policies["robot_0"]).watchdog_detections[0] >= 1


@pytest.mark.parametrize("policy", [ReactivePolicy, StigmergicPolicy])
@pytest.mark.parametrize("n_robots", [1, 2, 4, 8])
def test_no_robot_ends_in_a_loop(policy, n_robots):
    for seed in range(20):
        monitor = LoopMonitor()
        episode = run_team(
            policy(),
            seed=seed,
            n_robots=n_robots,
            width=16,
            height=16,
            n_type_a=6,
            n_type_b=3,
            n_obstacles=1,
            goal_length=4,
            max_cycles=4000,
            on_step=monitor,
        )
        assert episode.completed, f"seed {seed}: {episode.delivered} of 6"
        assert monitor.stuck == [], f"seed {seed}: stuck {monitor.stuck}"


#: Worlds of whole episodes: small ones with and without staging and clusters, and the
#: paper's 50 × 50 world cut short.
WORLDS = {
    "plain": dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
                  max_cycles=600),
    "staged": dict(width=20, height=20, n_type_a=2, n_type_b=2, n_obstacles=2, goal_length=4,
                   max_cycles=1500, collect_type_b=True),
    "clustered": dict(width=30, height=30, layout="clustered", n_type_a=12, n_type_b=4,
                      goal_length=6, max_cycles=1500),
    "paper": dict(max_cycles=2500),
}  # fmt: skip
MEMORY_ONLY = {"restart_sweep": False}
CROWDED = ("paper", 16, 1, {"lane_spacing": 5, "heat_patience": 20, "wall_wait": 0})
EPISODES = [
    ("plain", 1, 3, {}),
    ("plain", 4, 11, {}),
    ("plain", 16, 5, {}),
    ("staged", 1, 5, {}),
    ("staged", 4, 5, MEMORY_ONLY),
    ("clustered", 4, 7, {}),
    ("clustered", 16, 2, {"lane_spacing": 3, "heat_patience": 4}),
    ("paper", 1, 3, {}),
    ("paper", 4, 9, MEMORY_ONLY),
    CROWDED,
    ("paper", 16, 4, {"watchdog_repeats": 3, "waypoint_step": 3, "resource_heat": 0.8}),
]


def _episode(world: str, n_robots: int, seed: int, params: dict):
    return run_team(ReactivePolicy(**params), seed=seed, n_robots=n_robots, **WORLDS[world])


@pytest.mark.parametrize(("world", "n_robots", "seed", "params"), EPISODES)
def test_every_robot_team_leaves_the_walls_and_forages(world, n_robots, seed, params):
    episode = _episode(world, n_robots, seed, params)
    assert episode.steps > 100
    assert {"wander", "move to goal", "detect goal: drop"} <= episode.labels


def test_a_crowded_episode_reaches_the_rare_rules_and_the_random_draws():
    """One long crowded episode meets the watchdog, obstacle avoidance, the thermal
    rule's turns and type B."""
    episode = _episode(*CROWDED)
    assert {
        "watchdog: perturb", "avoid obstacle", "detect object: approach heat",
        "detect object: sharp turn", "detect object: forward, then turn",
        "detect avoid: leave type B", "follow walls", "find goal",
    } <= episode.labels  # fmt: skip
    policy = episode.policy
    fresh = draws.pack([np.random.default_rng(np.random.SeedSequence(1, spawn_key=(1, i)))
                        for i in range(16)])  # fmt: skip
    drew = (policy.rng_states != fresh).any(axis=1)
    assert drew.sum() >= 8, "most robots should have drawn random numbers"
    assert (policy.watchdog_detections > 0).any()
    grids = policy.state[3][0]  # (n, 2, h, w): every robot's window on its memory
    assert grids.shape[2] > 50, "the robots' memory grids grow to the arena they cover"


def test_staged_episodes_collect_type_b():
    assert "collect type B" in _episode("staged", 1, 2, {}).labels


def test_parameters_are_validated_with_their_names():
    with pytest.raises(ValueError, match="waypoint_step"):
        ReactivePolicy(waypoint_step=0)
    with pytest.raises(ValueError, match="watchdog"):
        ReactivePolicy(watchdog="yes")
    with pytest.raises(ValueError, match="restart_sweep"):
        ReactivePolicy(restart_sweep=1)
    with pytest.raises(ValueError, match="^reactive has no parameter lane_width; its parameters"):
        agents.make("reactive", lane_width=3)
    # A bad value is one line that names it, and the bound or the kind it breaks.
    for bad, message in (
        ({"lane_spacing": 0}, "lane_spacing=0: must be >= 1"),
        ({"watchdog": 1}, "watchdog=1: must be true or false"),
        ({"resource_heat": "hot"}, "resource_heat='hot': must be a number >= 0.0"),
        ({"watchdog_window": 3}, "watchdog_window=3: must be >= watchdog_repeats (4)"),
    ):
        with pytest.raises(ValueError) as error:
            ReactivePolicy(**bad)
        assert str(error.value) == message
    # The stigmergic robot's parameters are its own.
    with pytest.raises(ValueError, match="^reactive has no parameter covered_run;"):
        ReactivePolicy(covered_run=3)


def test_dead_reckoning_survives_manual_control():
    """Driven by hand for a while (``overridden``), the robot still knows where it is."""
    env = stigmergy.parallel_env()
    observations, infos = env.reset(seed=3)
    policy = agents.make("reactive")
    policy.reset("robot_0", env.observation_space("robot_0"), env.action_space("robot_0"),
                 np.random.default_rng(0), env.knowledge)  # fmt: skip
    start = env.world.state.robot_pos[0].copy()
    observations, *_ = env.step({"robot_0": policy.act(observations["robot_0"])})
    manual = [Motion.TURN_LEFT, Motion.TURN_LEFT, Motion.FORWARD, Motion.FORWARD,
              Motion.TURN_RIGHT, Motion.FORWARD]  # fmt: skip
    for motion in manual:
        action = encode_action(motion)
        policy.overridden(observations["robot_0"], action)
        observations, *_ = env.step({"robot_0": action})
    for _ in range(30):
        observations, *_ = env.step({"robot_0": policy.act(observations["robot_0"])})
    policy.act(observations["robot_0"])  # folds in the last move
    moved = env.world.state.robot_pos[0] - start
    assert position(policy) == (int(moved[0]), int(moved[1]))
