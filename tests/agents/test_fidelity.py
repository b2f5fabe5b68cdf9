"""The switches back to the paper's readings of its robot, and the paper_faithful variant
(docs/fidelity.md): each does what it says, on whole episodes seen from outside."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import agents
from agents.reactive import ReactivePolicy
from agents.rules.navigation import diagonal_direction
from agents.rules.state import CORNER, FIND_GOAL, FORAGE, FORWARD, LAP, STEP, TURN_LEFT
from stigmergy.config import ForagingConfig
from stigmergy.knowledge import Knowledge

from .conftest import bounds, cell, compiled, forager, run_team
from .test_reactive import _motion

SWITCHES = ("diagonal", "lap", "approach_origin", "hot_cell_target")
SMALL = dict(width=20, height=20, n_type_a=4, n_type_b=2, goal_length=4, max_cycles=3000)
FIDELITY_DOC = Path(__file__).resolve().parents[2] / "docs" / "fidelity.md"


def _watch(policy: ReactivePolicy, seed: int, world: dict | None = None):
    """Run one robot and, every step, record (true move, heading before, policy state)."""
    world = SMALL if world is None else world
    trace = []
    previous = {}

    def on_step(episode, _):
        state = episode.env.world.state
        position = tuple(int(v) for v in state.robot_pos[0])
        step = (position[0] - previous["pos"][0], position[1] - previous["pos"][1])
        robot = policy.robots[0]
        found = robot["phase"] != FIND_GOAL
        trace.append(
            {
                "move": step,
                "heading": previous["heading"],
                "label": policy.labels()[0],
                "phase": int(robot["phase"]),
                "heat_target": cell(policy, "heat_target"),
                "goal_target": cell(policy, "goal_target"),
                "goal_origin": (int(robot["origin_row"]), int(robot["origin_col"]))
                if found
                else None,
            }
        )
        previous["pos"], previous["heading"] = position, int(state.robot_heading[0])

    import stigmergy

    env = stigmergy.parallel_env(**world)
    env.reset(seed=seed)
    previous["pos"] = tuple(int(v) for v in env.world.state.robot_pos[0])
    previous["heading"] = int(env.world.state.robot_heading[0])
    episode = run_team(policy, seed=seed, on_step=on_step, **world)
    return episode, trace


def test_the_variant_is_the_reactive_robot_with_every_switch_set_the_papers_way():
    faithful = compiled(agents.make("paper_faithful"))
    assert type(faithful) is ReactivePolicy
    values = faithful.values
    assert (values["diagonal"], values["lap"]) == (True, False)
    assert (values["approach_origin"], values["hot_cell_target"]) == (True, False)
    assert agents.resolve("paper_faithful") is ReactivePolicy
    # Unstated settings fitted on top of the variant.
    tuned = compiled(agents.make({"policy": "paper_faithful", "lane_spacing": 17}))
    assert tuned.values["lane_spacing"] == 17
    default = ReactivePolicy().values
    assert (default["diagonal"], default["lap"]) == (False, True)
    assert (default["approach_origin"], default["hot_cell_target"]) == (False, True)


@pytest.mark.parametrize("switch", SWITCHES)
def test_switches_are_validated_with_their_names(switch):
    with pytest.raises(ValueError, match=rf"^{switch}='yes': must be true or false$"):
        ReactivePolicy(**{switch: "yes"})
    with pytest.raises(ValueError, match=rf"{switch}=1"):
        agents.make("paper_faithful", **{switch: 1})


def test_an_unknown_name_lists_the_variant():
    with pytest.raises(ValueError, match="paper_faithful"):
        agents.make("paper_faithfull")


def test_diagonal_direction_steps_closer_on_both_axes_while_it_can():
    direction = diagonal_direction.py_func
    assert direction(0, 0, -3, 5) == (1, 3)  # NE until the rows are used up
    assert direction(0, 0, 4, -2) == (5, 2)  # SW
    assert direction(0, 0, 0, -7) == (6, 7)  # W
    assert direction(2, 2, 2, 2)[1] == 0
    for heading, (d_row, d_col) in enumerate(STEP.tolist()):
        assert direction(0, 0, 3 * d_row, 3 * d_col) == (heading, 3)


def test_with_45_degree_headings_the_robot_moves_diagonally_and_reads_heat_there():
    diagonal_moves = heat_on_diagonals = 0
    for seed in (1, 2):
        _, trace = _watch(ReactivePolicy(diagonal=True), seed)
        diagonal_moves += sum(abs(t["move"][0]) == abs(t["move"][1]) == 1 for t in trace)
        heat_on_diagonals += sum(
            t["heading"] & 1 and t["label"].startswith("detect object") for t in trace
        )
        _, cardinal = _watch(ReactivePolicy(), seed)
        assert not any(abs(t["move"][0]) == abs(t["move"][1]) == 1 for t in cardinal)
    assert diagonal_moves > 10
    assert heat_on_diagonals > 0


def test_with_45_degree_headings_the_column_rule_turns_45_degrees_and_90_when_sharp():
    left_far = [[0.6, 0.2, 0.0], [0.5, 0.2, 0.0], [0.4, 0.2, 0.0]]
    _, policy, _ = forager(_ART, [(6, 1), (6, 2), (6, 3)], diagonal=True)
    assert _motion(policy, left_far) == FORWARD
    assert _motion(policy, left_far) == TURN_LEFT
    assert policy.batch.robots[0]["queue_len"] == 0  # one 45° action, the whole turn
    left_near = [[0.3, 0.1, 0.0], [0.5, 0.2, 0.0], [0.8, 0.3, 0.0]]
    _, policy, _ = forager(_ART, [(6, 1), (6, 2), (6, 3)], diagonal=True)
    assert [_motion(policy, left_near), _motion(policy, left_near)] == [TURN_LEFT, TURN_LEFT]


_ART = """
    ##########
    #.......a#
    #........#
    #...^....#
    #........#
    #........#
    #AAA.....#
    ##########
"""


def _true_bounds(seed: int, world: dict) -> tuple[int, int, int, int]:
    """The arena in the odometry frame of the robot's start cell: ``(row_min, row_max,
    col_min, col_max)``."""
    import stigmergy

    env = stigmergy.parallel_env(**world)
    env.reset(seed=seed)
    row, col = (int(v) for v in env.world.state.robot_pos[0])
    return (1 - row, world["height"] - row, 1 - col, world["width"] - col)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_without_the_lap_the_robot_never_follows_the_walls_and_knows_the_arena(seed):
    world = SMALL | {"width": 22, "height": 18}
    policy = ReactivePolicy(lap=False)
    episode, trace = _watch(policy, seed, world)
    assert episode.completed
    found = next(i for i, t in enumerate(trace) if t["goal_origin"] is not None)
    after = trace[found:]
    assert all(t["phase"] != LAP and t["label"] != "follow walls" for t in after)
    corner_steps = sum(t["phase"] == CORNER for t in after)
    assert 0 < corner_steps <= world["width"] + world["height"]
    assert policy.robots[0]["phase"] == FORAGE
    assert bounds(policy) == _true_bounds(seed, world)
    # The default robot's lap, for contrast, is a walk along every wall.
    _, lapping = _watch(ReactivePolicy(), seed, world)
    assert sum(t["phase"] == LAP for t in lapping) > world["width"] + world["height"]


def test_approaching_the_origin_heads_for_the_goals_0_0():
    approaches = 0
    for seed in (1, 2):
        _, trace = _watch(ReactivePolicy(approach_origin=True), seed)
        for t in trace:
            if t["label"] == "move to goal":
                approaches += 1
                assert t["goal_target"] == t["goal_origin"]
    assert approaches > 20
    # The default robot heads for the nearest known goal cell, not always (0, 0).
    _, trace = _watch(ReactivePolicy(), 1)
    targets = {t["goal_target"] for t in trace if t["label"] == "move to goal"}
    assert targets - {trace[-1]["goal_origin"]}


def test_the_pure_column_rule_never_sets_a_heat_target():
    for seed in (1, 2):
        _, trace = _watch(ReactivePolicy(hot_cell_target=False), seed)
        assert all(t["heat_target"] is None for t in trace)
        assert any(t["label"].startswith("detect object") for t in trace)
    _, trace = _watch(ReactivePolicy(), 1)
    assert any(t["heat_target"] is not None for t in trace)


def test_a_hot_cell_steers_the_pure_column_rule_only_through_its_column():
    # A resource one ahead and one to the left: the default robot targets the cell.
    thermal = [[0.2, 0.2, 0.0], [0.5, 0.5, 0.1], [1.0, 0.8, 0.3]]
    _, policy, _ = forager(_ART, [(6, 1), (6, 2), (6, 3)], hot_cell_target=False)
    assert _motion(policy, thermal) == TURN_LEFT  # left column, near row hotter: sharp
    assert cell(policy, "heat_target") is None
    assert policy.behaviour == "detect object: sharp turn"


def test_the_paper_faithful_robot_clears_the_paper_world():
    for seed in (0, 1):
        episode = run_team(ReactivePolicy(**agents.VARIANTS["paper_faithful"][1]), seed=seed)
        assert episode.completed, f"seed {seed}: {episode.delivered} of 20 delivered"


def test_knowledge_carries_the_arena_size():
    knowledge = Knowledge.from_config(ForagingConfig(width=31, height=17))
    assert (knowledge.arena_width, knowledge.arena_height) == (31, 17)


def _doc_switches() -> set[str]:
    """Backticked names in the first column of docs/fidelity.md's table of switches."""
    text = FIDELITY_DOC.read_text(encoding="utf-8")
    section = text.split("## Switches", 1)[1].split("\n## ", 1)[0]
    return {
        match.group(1)
        for line in section.splitlines()
        if (match := re.match(r"\|\s*`([a-z_]+)`", line))
    }


def test_the_fidelity_doc_names_every_switch_and_no_other():
    named = _doc_switches()
    parameters = {p.name for p in ReactivePolicy.params}
    assert named <= parameters, f"docs/fidelity.md names no such parameter: {named - parameters}"
    # the readings of the paper's robot (variants of the stigmergic robot, such as the
    # matched pheromone pair's, are documented with the controls in docs/policies.md)
    presets = {
        p for policy, params, _ in agents.VARIANTS.values() if policy == "reactive" for p in params
    }
    assert presets <= named, f"docs/fidelity.md lacks the switches {presets - named}"
    assert set(SWITCHES) <= named
    text = FIDELITY_DOC.read_text(encoding="utf-8")
    for variant, (policy, _, _) in agents.VARIANTS.items():
        if policy == "reactive":
            assert f"`{variant}`" in text
