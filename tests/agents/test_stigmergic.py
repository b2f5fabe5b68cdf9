"""The stigmergic robot: what it lays, how it finds its way back, what it avoids."""

from __future__ import annotations

import numpy as np
import pytest

import agents
import stigmergy
from agents.base import Policy
from agents.batch import OneRobot
from agents.reactive import ReactivePolicy
from agents.rules import memory as mem
from agents.rules import stigmergic as rules
from agents.rules.compiler import rule
from agents.rules.state import FORAGE, FORWARD, NO_TRAIL, NONE, OWN_TRAIL, STAY
from agents.stigmergic import StigmergicPolicy
from stigmergy.constants import decode_action
from stigmergy.fixtures import world_from_ascii

from .conftest import (
    LoopMonitor,
    call,
    call_hook,
    compiled,
    observation,
    reset_alone,
    rule_args,
    run,
    run_team,
)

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
    levels = {"carrying": set(), "searching": set(), "turning": set(), "lap": set()}
    policy = OneRobot(StigmergicPolicy())
    original = policy.act

    def spy(observation):
        action = original(observation)
        motion, level = decode_action(action)
        robot = policy.batch.robots[0]
        if motion in (2, 3):
            levels["turning"].add(level)
        elif motion != FORWARD or robot["following"] != NO_TRAIL:
            pass  # following its trail back, the robot lays nothing
        elif observation["carrying"][0]:
            levels["carrying"].add(level)
        elif robot["phase"] == FORAGE:
            levels["searching"].add(level)
        else:
            levels["lap"].add(level)
        return action

    policy.act = spy
    run([policy], config=config, world=world, max_steps=800)
    top = config.n_deposit_levels - 1
    assert levels["carrying"] == {top}
    assert levels["searching"] == {1}
    assert levels["turning"] == {0}
    assert levels["lap"] == {0}  # no marks along the walls before foraging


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
    reactive = run_team(ReactivePolicy(), config=config, world=world)
    stigmergic = run_team(StigmergicPolicy(), config=config, world=world)
    assert reactive.completed and stigmergic.completed
    assert stigmergic.total("moves") < 0.8 * reactive.total("moves")


def sense(policy: StigmergicPolicy, *, others=None, own=None, cell=(0, 0), heading=0) -> dict:
    """Put ``policy``'s robot on ``cell`` facing ``heading`` at step 100, a goal cell known 20
    cells south; its readings: pheromone windows ``others`` and ``own`` (3×3, row 0
    ahead)."""
    robot = policy.robots[0]
    robot["row"], robot["col"] = cell
    robot["heading"], robot["steps"] = heading, 100
    policy.memory_view().add(mem.GOAL_A_CELLS, cell[0] + 20, cell[1])
    return observation(heading=heading, others=others, own=own)


def stigmergic(**params) -> StigmergicPolicy:
    """A stigmergic robot of ``params``, reset for an episode, its readings given by hand."""
    return reset_alone(StigmergicPolicy(**params))


def covered_ahead(policy: StigmergicPolicy, readings: dict) -> bool:
    """The robot's covered_ahead hook on ``readings``, as its sweep asks it."""
    return call_hook(policy, policy.hooks.covered_ahead, readings)


AHEAD = [[0, 0.6, 0], [0, 0, 0], [0, 0, 0]]


def test_a_lane_marked_by_another_robot_is_left():
    policy = stigmergic(avoid_threshold=0.5, covered_run=1)
    assert covered_ahead(policy, sense(policy, others=AHEAD))
    assert not covered_ahead(policy, sense(policy, others=[[0, 0.4, 0], [0, 0, 0], [0, 0, 0]]))


def test_a_lane_ends_after_a_run_of_marked_cells_not_at_one_crossing():
    policy = stigmergic(avoid_threshold=0.5, covered_run=3)
    # Heading north (row − 1 per step): three marked cells in a row end the lane.
    answers = [covered_ahead(policy, sense(policy, others=AHEAD, cell=(row, 4)))
               for row in (10, 9, 8)]  # fmt: skip
    assert answers == [False, False, True]
    # A marked cell, a clean one, a marked one: a path crossed the lane twice.
    answers = [covered_ahead(policy, sense(policy, others=marks, cell=(row, 4)))
               for row, marks in ((10, AHEAD), (9, None), (8, AHEAD), (7, AHEAD))]  # fmt: skip
    assert answers == [False, False, False, False]
    # Marked cells that are not consecutive along the heading do not add up.
    for cell in ((10, 4), (10, 6), (10, 8)):
        assert not covered_ahead(policy, sense(policy, others=AHEAD, cell=cell))


def test_own_marks_end_a_lane_only_with_avoid_own():
    for avoid_own, expected in ((True, True), (False, False)):
        policy = stigmergic(avoid_threshold=0.5, covered_run=1, avoid_own=avoid_own)
        assert covered_ahead(policy, sense(policy, own=AHEAD)) is expected


def _follows(policy: StigmergicPolicy, readings: dict) -> bool:
    """Whether the robot, on its own trail from the cell of a delivery, takes a step along
    it on ``readings``."""
    call(rules.start_trail, policy.robots[0], OWN_TRAIL)
    motion, _ = call(rules.follow, *rule_args(policy, readings)[:4])
    return motion != NONE


def test_without_sensing_every_window_reads_empty():
    full = np.full((3, 3), 5.0)
    blind = stigmergic(sense_pheromone=False, covered_run=1)
    readings = sense(blind, others=full, own=full)
    # Every rule that reads pheromone reads nothing: the lane, a recruiting trail, its own.
    assert not covered_ahead(blind, readings)
    assert not call(rules.trail_nearby, *rule_args(blind, readings)[:4])
    assert not _follows(blind, readings)
    sensing = stigmergic(covered_run=1)
    readings = sense(sensing, others=full, own=full)
    assert covered_ahead(sensing, readings)
    assert call(rules.trail_nearby, *rule_args(sensing, readings)[:4])
    assert _follows(sensing, readings)


class Still(Policy):
    """Stands where it is: a robot whose pheromone field the test lays by hand."""

    name = "still"

    def act(self, observation):
        self.behaviour = "still"
        return 0


def _open_world(resource: tuple[int, int], still: tuple[int, int] | None = None) -> str:
    """A 20×22 arena with the goal along the south wall, robot 0 in the south-west, one
    resource and, with ``still``, robot 1 (grid cells, walls included)."""
    grid = [["."] * 20 for _ in range(22)]
    grid[21][:6] = ["A"] * 6
    grid[19][2] = "0"
    grid[resource[0] - 1][resource[1] - 1] = "a"
    if still is not None:
        grid[still[0] - 1][still[1] - 1] = "1"
    lines = ["#" * 22] + ["#" + "".join(row) + "#" for row in grid] + ["#" * 22]
    return "\n".join(lines)


def _lay(robot: int, cells, value: float):
    """An on_step hook laying ``value`` of robot ``robot``'s pheromone on ``cells`` once."""

    def hook(episode, _):
        if episode.steps == 1:
            field = episode.env.world.state.pheromone[robot]
            for cell in cells:
                field[cell] = value
            episode.env.world.engine.live_fields[robot] = True  # or the step skips it

    return hook


def test_own_marks_along_lanes_make_the_robot_skip_them():
    # Lanes run along rows (the goal's wall is the south one); from the south corner they
    # are rows 18, 14 and 5 of the grid. Rows 18 and 14 carry the robot's own marks, as if
    # it had swept them before its last delivery; the only resource lies by row 5.
    config, world = world_from_ascii(
        _open_world(resource=(3, 10)), evaporation_rate=0.0, diffusion_rate=0.0
    )
    marked = {(row, col) for row in (14, 18) for col in range(2, 20)}
    first_grab, on_marked_lanes = {}, {}
    for avoid_own in (True, False):
        visits = [0]

        def watch(episode, observations, visits=visits):
            _lay(0, marked, 1.0)(episode, observations)
            phase = compiled(episode.policies["robot_0"]).robots[0]["phase"]
            if phase == FORAGE and not episode.total("grabs"):
                cell = tuple(int(v) for v in episode.env.world.state.robot_pos[0])
                visits[0] += cell in marked

        policy = OneRobot(StigmergicPolicy(avoid_own=avoid_own, recruit=False))
        episode = run([policy], config=config, world=world, max_steps=1500, on_step=watch)
        first_grab[avoid_own] = episode.infos["robot_0"]["grabs"]
        on_marked_lanes[avoid_own] = visits[0]
    assert first_grab == {True: 1, False: 1}  # both find the resource in the end
    assert on_marked_lanes[True] < on_marked_lanes[False] / 3, on_marked_lanes


def test_a_recruit_follows_another_robots_trail_to_its_end():
    # Robot 1 stands still; its field holds a return trail as it would have laid it from a
    # resource by (3, 16): west to column 4, then south to the goal, stronger (newer)
    # toward the goal. Robot 0 meets it sweeping and follows it out to (3, 16).
    trail = [(3, col) for col in range(16, 3, -1)] + [(row, 4) for row in range(4, 22)]
    strengths = np.linspace(2.0, 3.0, len(trail))
    config, world = world_from_ascii(
        _open_world(resource=(3, 17), still=(11, 15)), evaporation_rate=0.0, diffusion_rate=0.0
    )
    for recruit in (True, False):
        seen = {"recruited": [], "end": None}

        def watch(episode, observations, seen=seen):
            if episode.steps == 1:
                field = episode.env.world.state.pheromone[1]
                for cell, value in zip(trail, strengths, strict=True):
                    field[cell] = value
                episode.env.world.engine.live_fields[1] = True  # or the step skips it
            policy = episode.policies["robot_0"]
            cell = tuple(int(v) for v in episode.env.world.state.robot_pos[0])
            if policy.behaviour == "recruited: follow trail":
                seen["recruited"].append(cell)
            elif seen["recruited"] and seen["end"] is None:
                seen["end"] = cell

        policies = [OneRobot(StigmergicPolicy(recruit=recruit, avoid_others=False)), Still()]
        run(policies, config=config, world=world, max_steps=900, on_step=watch)
        if recruit:
            assert len(seen["recruited"]) >= 8
            assert set(seen["recruited"]) <= set(trail)  # on the trail all the way
            end = seen["end"]
            assert abs(end[0] - 3) + abs(end[1] - 16) <= 1, end  # at its far end
        else:
            assert seen["recruited"] == []


#: The ablation study's pheromone physics (experiments/specs/ablation.toml): marks that
#: do not spread and last long; the other worlds keep the default physics (diffusion on).
ABLATION = dict(diffusion_rate=0.0, evaporation_rate=0.005)
UNIFORM = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
               max_cycles=600)  # fmt: skip
CLUSTERED = dict(width=30, height=30, layout="clustered", n_type_a=12, n_type_b=4,
                 goal_length=6, max_cycles=1500)  # fmt: skip
WORLDS = {
    "uniform": UNIFORM | ABLATION,
    "clustered": CLUSTERED | ABLATION,
    "uniform, default physics": UNIFORM,
    "clustered, default physics": CLUSTERED,
    "staged": dict(UNIFORM, n_type_a=2, n_obstacles=2, max_cycles=1200, collect_type_b=True,
                   n_deposit_levels=4),
}  # fmt: skip
#: The controls that are stigmergic with one switch off, by name.
CONTROLS = {name: values for name, (base, values, _) in agents.CONTROLS.items()
            if base == "stigmergic"}  # fmt: skip
EPISODES = [
    ("uniform", 1, 3, {}),
    ("uniform", 4, 11, {}),
    ("uniform", 16, 5, {}),
    ("clustered", 1, 2, {}),
    ("clustered", 4, 7, {}),
    ("clustered", 16, 2, {}),
    ("uniform, default physics", 4, 3, {}),
    ("uniform, default physics", 16, 1, {}),
    ("clustered, default physics", 1, 5, {}),
    ("clustered, default physics", 4, 9, {}),
    ("clustered, default physics", 16, 4, {}),
    ("staged", 4, 5, {"travel_level": 2, "trail_level": 3}),
    ("clustered", 4, 3, {"covered_run": 1, "shared_lanes": False}),
    ("clustered", 16, 6, {"follow_ratio": 0.9, "recruit_threshold": 0.6, "recruit_cooldown": 20}),
    ("clustered, default physics", 16, 8,
     {"covered_run": 5, "follow_ratio": 0.2, "trail_level": 1, "recruit_cooldown": 0}),
    ("uniform", 4, 4, {"travel_level": 0, "shared_lanes": False, "restart_sweep": False}),
    *(("clustered", 4, 7, values) for values in CONTROLS.values()),
    *(("clustered, default physics", 16, 2, values) for values in CONTROLS.values()),
]  # fmt: skip


@pytest.mark.parametrize(("world", "n_robots", "seed", "params"), EPISODES)
def test_every_team_forages_and_lays_its_trail_and_travel_marks(world, n_robots, seed, params):
    episode = run_team(StigmergicPolicy(**params), seed=seed, n_robots=n_robots, **WORLDS[world])
    assert episode.steps > 100 and {"wander", "move to goal"} <= episode.labels
    assert "detect goal: drop" in episode.labels
    # The actions carried deposits: the trail's level (and the travel marks' unless off).
    top = episode.env.config.n_deposit_levels - 1
    trail, travel = params.get("trail_level", top), params.get("travel_level", 1)
    assert {trail, travel} <= episode.deposit_levels


@rule
def counting_covered_ahead(h, robot, params, m, sensed, rng) -> bool:
    """covered_ahead, counting the lanes it ends."""
    covered = rules.covered_ahead(h, robot, params, m, sensed, rng)
    if covered:
        robot.covered_lanes += 1
    return covered


@rule
def counting_explore(h, robot, params, m, sensed, rng):
    """explore, counting the trails that end (not those given up for a robot in the way)."""
    following, trail_run = robot.following, robot.trail_run
    motion, label = rules.explore(h, robot, params, m, sensed, rng)
    on_a_trail = following != NO_TRAIL or robot.trail_run != trail_run
    if on_a_trail and robot.following == NO_TRAIL and robot.trail_waited <= rules.TRAIL_WAIT:
        robot.trail_ends += 1
    return motion, label


class Counting(StigmergicPolicy):
    """The stigmergic robot, counting the rare events of its rules."""

    name = "counting"
    robot = StigmergicPolicy.robot + (("covered_lanes", np.int64), ("trail_ends", np.int64))
    hooks = StigmergicPolicy.hooks.replace(
        covered_ahead=counting_covered_ahead, explore=counting_explore
    )


# numba passes the probe's longer record to rules compiled for the stigmergic robot's (its
# fields a prefix of the probe's, by reference) and says so: an experimental feature.
@pytest.mark.filterwarnings("ignore::numba.NumbaExperimentalFeatureWarning")
def test_crowded_episodes_reach_the_pheromone_rules():
    """Crowded clustered episodes follow their own trails and others', look round at
    the end, give a trail up for a robot in the way, and finish lanes at marked ground."""
    labels, decisions, covered_lanes, trail_ends = set(), set(), 0, 0
    for world, seed in (("clustered", 2), ("clustered, default physics", 4)):
        episode = run_team(Counting(), seed=seed, n_robots=16, **WORLDS[world])
        labels |= episode.labels
        decisions |= episode.decisions
        covered_lanes += int(episode.policy.robots["covered_lanes"].sum())
        trail_ends += int(episode.policy.robots["trail_ends"].sum())
    assert {"follow trail", "recruited: follow trail", "look around"} <= labels
    assert covered_lanes > 0 and trail_ends > 0
    trail_labels = ("follow trail", "recruited: follow trail")
    assert any((STAY, label) in decisions for label in trail_labels), "no trail wait"


@pytest.mark.filterwarnings("ignore::numba.NumbaExperimentalFeatureWarning")
def test_the_counting_probe_decides_as_the_stigmergic_robot():
    """The probe's counters change nothing of what the robots do."""
    world = WORLDS["clustered, default physics"]
    probe = run_team(Counting(), seed=4, n_robots=16, **world)
    plain = run_team(StigmergicPolicy(), seed=4, n_robots=16, **world)
    assert probe.behaviours == plain.behaviours and probe.steps == plain.steps


def test_parameters_are_validated_with_their_names():
    with pytest.raises(ValueError, match="follow_ratio"):
        StigmergicPolicy(follow_ratio=2.0)
    with pytest.raises(ValueError, match="travel_level"):
        StigmergicPolicy(travel_level=-1)
    with pytest.raises(ValueError, match="^stigmergic has no parameter trail_strength; its"):
        agents.make("stigmergic", trail_strength=3)
    config, world = world_from_ascii(CLUSTER_WORLD)
    with pytest.raises(ValueError, match="trail_level=9"):
        run({"policy": "stigmergic", "trail_level": 9}, config=config, world=world, max_steps=1)
    # A bad value is one line that names it, and the bound or the kind it breaks.
    for bad, message in (
        ({"covered_run": 0}, "covered_run=0: must be >= 1"),
        ({"follow_ratio": 1.5}, "follow_ratio=1.5: must be in [0.0, 1.0]"),
        ({"recruit": 1}, "recruit=1: must be true or false"),
        ({"lane_spacing": 0}, "lane_spacing=0: must be >= 1"),
    ):
        with pytest.raises(ValueError) as error:
            StigmergicPolicy(**bad)
        assert str(error.value) == message


def _reset_error(world: dict, params: dict, *, per_robot: bool) -> str:
    """The error that resetting a stigmergic robot of ``params`` in ``world`` raises, as a
    team of one or as a per-robot policy."""
    env = stigmergy.parallel_env(**world, n_robots=1)
    _, infos = env.reset(seed=0)
    spaces = (env.observation_space("robot_0"), env.action_space("robot_0"))
    env.close()
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError) as error:
        if per_robot:
            agents.make("stigmergic", **params).reset("robot_0", *spaces, rng, env.knowledge)
        else:
            StigmergicPolicy(**params).reset(["robot_0"], *spaces, [rng], [env.knowledge])
    return str(error.value)


@pytest.mark.parametrize("per_robot", [False, True])
def test_what_the_world_does_not_offer_is_refused(per_robot):
    few_levels = _reset_error({**UNIFORM, "n_deposit_levels": 2}, {"trail_level": 3},
                              per_robot=per_robot)  # fmt: skip
    assert few_levels == "trail_level=3: the world has deposit levels 0…1 (n_deposit_levels)"
    # The rules read the cells next to the robot, which a window of one cell lacks.
    no_neighbours = _reset_error({**UNIFORM, "pheromone_radius": 0}, {}, per_robot=per_robot)
    assert "pheromone_radius=0" in no_neighbours and "\n" not in no_neighbours


def test_a_team_shares_the_work_without_loops():
    monitor = LoopMonitor()
    episode = run_team(
        StigmergicPolicy(),
        seed=1,
        n_robots=4,
        layout="clustered",
        on_step=monitor,
    )
    assert episode.completed
    assert monitor.stuck == []


def test_the_stigmergic_robot_is_the_reactive_one_with_its_hooks_replaced():
    from agents.planner import PrivilegedPlanner
    from agents.rules import reactive as reactive_rules

    # It changes the reactive robot's hooks, parameters and labels, never its decision.
    assert StigmergicPolicy.decide is ReactivePolicy.decide
    assert StigmergicPolicy.robot == ReactivePolicy.robot
    assert StigmergicPolicy.params[: len(ReactivePolicy.params)] == ReactivePolicy.params
    reactive_labels = ReactivePolicy.behaviours
    assert StigmergicPolicy.behaviours[: len(reactive_labels)] == reactive_labels
    names = ReactivePolicy.hooks.names
    assert StigmergicPolicy.hooks.names == names
    ours, theirs = StigmergicPolicy.hooks, ReactivePolicy.hooks
    assert all(getattr(ours, name) is not getattr(theirs, name) for name in names)
    # Each hook is documented, with its contract, where the rules that call it are.
    section = reactive_rules.__doc__.split("## Hooks", 1)[1]
    for hook in ReactivePolicy.hooks.names:
        assert f"``{hook}``" in section, hook
    # The planner, a per-robot policy, overrides only public methods of its base.
    overridden = {
        name
        for name, value in vars(PrivilegedPlanner).items()
        if callable(value) and hasattr(Policy, name) and not name.startswith("__")
    }
    assert overridden and all(not name.startswith("_") for name in overridden), overridden
