"""The one compiled definition of the built-in robots (:mod:`agents.rules`) decides as the
Python reference it replaces (``tests/agents/reference``): whole seeded episodes are
driven by the reference robots while the compiled team decides on the same observations;
every step's action (deposit level included) and behaviour label of every robot must
agree, as must the random draws."""

from __future__ import annotations

import pytest
from compiled_twins import compare
from reference.reactive import ReactivePolicy as ReferenceReactive
from reference.stigmergic import StigmergicPolicy as ReferenceStigmergic

from agents import CONTROLS, VARIANTS
from agents.reactive import ReactivePolicy
from agents.stigmergic import StigmergicPolicy

PLAIN = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
             max_cycles=600)  # fmt: skip
CLUSTERED = dict(width=30, height=30, layout="clustered", n_type_a=12, n_type_b=4,
                 goal_length=6, max_cycles=1500)  # fmt: skip
ABLATION = dict(diffusion_rate=0.0, evaporation_rate=0.005)
WORLDS = {
    "plain": PLAIN,
    "staged": dict(PLAIN, n_type_a=2, n_obstacles=2, max_cycles=1500, collect_type_b=True,
                   n_deposit_levels=4),
    "clustered": CLUSTERED,
    "clustered, ablation physics": CLUSTERED | ABLATION,
    "paper": dict(max_cycles=2500),
}  # fmt: skip
MEMORY_ONLY = {"restart_sweep": False}
PAPER_FAITHFUL = VARIANTS["paper_faithful"][1]
REACTIVE_CASES = [
    ("plain", 1, 3, {}),
    ("plain", 4, 11, {}),
    ("plain", 16, 5, {}),
    ("staged", 1, 5, {}),
    ("staged", 4, 5, MEMORY_ONLY),
    ("clustered", 4, 7, {}),
    ("clustered", 16, 2, {"lane_spacing": 3, "heat_patience": 4}),
    ("paper", 1, 3, {}),
    ("paper", 4, 9, MEMORY_ONLY),
    ("paper", 16, 1, {"lane_spacing": 5, "heat_patience": 20, "wall_wait": 0}),
    ("paper", 16, 4, {"watchdog_repeats": 3, "waypoint_step": 3, "resource_heat": 0.8}),
    ("paper", 1, 3, PAPER_FAITHFUL),
    ("paper", 1, 8, PAPER_FAITHFUL),
    ("paper", 4, 2, PAPER_FAITHFUL),
    ("plain", 4, 6, PAPER_FAITHFUL),
    ("staged", 1, 5, PAPER_FAITHFUL),
    ("paper", 1, 4, {"diagonal": True}),
    ("paper", 1, 5, {"lap": False}),
    ("paper", 4, 6, {"approach_origin": True}),
    ("paper", 4, 7, {"hot_cell_target": False}),
]
STIGMERGIC_CONTROLS = {
    name: values for name, (base, values, _) in CONTROLS.items() if base == "stigmergic"
}
STIGMERGIC_CASES = [
    ("plain", 1, 3, {}),
    ("plain", 4, 11, {}),
    ("clustered", 4, 7, {}),
    ("clustered", 16, 2, {}),
    ("clustered, ablation physics", 16, 2, {}),
    ("clustered, ablation physics", 4, 3, {"covered_run": 1, "shared_lanes": False}),
    ("staged", 4, 5, {"travel_level": 2, "trail_level": 3}),
    ("clustered", 16, 6, {"follow_ratio": 0.9, "recruit_threshold": 0.6, "recruit_cooldown": 20}),
    ("plain", 4, 4, {"travel_level": 0, "shared_lanes": False, "restart_sweep": False}),
    *(("clustered, ablation physics", 4, 7, values) for values in STIGMERGIC_CONTROLS.values()),
    ("paper", 4, 2, PAPER_FAITHFUL),
]  # fmt: skip


def _state(policy) -> str:
    return (
        f"(row, col) = ({policy.row}, {policy.col}), heading {policy.heading}, phase "
        f"{policy.phase!r}, queue {policy._queue}, carrying {policy.carrying}, laser "
        f"{policy.laser}"
    )


@pytest.mark.parametrize(("world", "n_robots", "seed", "params"), REACTIVE_CASES)
def test_the_reactive_robot_decides_as_its_reference(world, n_robots, seed, params):
    result = compare(world, WORLDS[world], n_robots, seed, params, ReferenceReactive,
                     ReactivePolicy, _state)  # fmt: skip
    assert result.steps > 100


@pytest.mark.parametrize(("world", "n_robots", "seed", "params"), STIGMERGIC_CASES)
def test_the_stigmergic_robot_decides_as_its_reference(world, n_robots, seed, params):
    result = compare(world, WORLDS[world], n_robots, seed, params, ReferenceStigmergic,
                     StigmergicPolicy, _state)  # fmt: skip
    assert result.steps > 100
