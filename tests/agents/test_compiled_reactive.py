"""The compiled reactive robot (:class:`agents.compiled_reactive.ReactiveBatch`) makes the
Python reactive robot's decisions: whole seeded episodes are driven by the Python
policies while the compiled one decides on the same observations, and every step's
action and behaviour label of every robot must agree, as must the random draws."""

from __future__ import annotations

import numpy as np
import pytest
from compiled_twins import Comparison
from compiled_twins import compare as compare_twins
from numba import njit

import agents
import stigmergy
from agents import compiled_reactive
from agents.compiled import rules_digest
from agents.compiled_reactive import OBSERVATION_KEYS, ReactiveBatch, act_all
from agents.reactive import ReactivePolicy
from experiments.seeds import policy_rng
from stigmergy import draws
from stigmergy.config import ForagingConfig
from stigmergy.knowledge import Knowledge

KEYS = OBSERVATION_KEYS
WORLDS = {
    "plain": dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
                  max_cycles=600),
    "staged": dict(width=20, height=20, n_type_a=2, n_type_b=2, n_obstacles=2, goal_length=4,
                   max_cycles=1500, collect_type_b=True),
    "clustered": dict(width=30, height=30, layout="clustered", n_type_a=12, n_type_b=4,
                      goal_length=6, max_cycles=1500),
    "paper": dict(max_cycles=2500),  # the paper's 50 × 50 world, cut short
}  # fmt: skip
MEMORY_ONLY = {"restart_sweep": False}
CASES = [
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
]


def _state(policy: ReactivePolicy) -> str:
    return (
        f"(row, col) = ({policy.row}, {policy.col}), heading {policy.heading}, phase "
        f"{policy.phase!r}, queue {policy._queue}, heat target {policy.heat_target}, "
        f"carrying {policy.carrying}, laser {policy.laser}"
    )


def compare(world: str, n_robots: int, seed: int, params: dict) -> Comparison:
    """Drive one episode with the Python policies, the compiled one deciding alongside;
    fail at the first step where any robot's action or label differs."""
    return compare_twins(
        world, WORLDS[world], n_robots, seed, params, ReactivePolicy, ReactiveBatch, _state
    )


@pytest.mark.parametrize(("world", "n_robots", "seed", "params"), CASES)
def test_every_step_of_a_seeded_episode_decides_as_the_python_policy(world, n_robots, seed, params):
    result = compare(world, n_robots, seed, params)
    assert result.steps > 100
    # Every robot left the wall-following start and foraged.
    assert {"wander", "move to goal", "detect goal: drop"} <= result.labels


def test_the_compared_episodes_reach_the_rare_rules_and_the_random_draws():
    """One long crowded episode meets the watchdog, obstacle avoidance, the thermal
    rule's turns and type B: a compared episode that did not would prove little."""
    result = compare("paper", 16, 1, {"lane_spacing": 5, "heat_patience": 20, "wall_wait": 0})
    assert {
        "watchdog: perturb", "avoid obstacle", "detect object: approach heat",
        "detect object: sharp turn", "detect object: forward, then turn",
        "detect avoid: leave type B", "follow walls", "find goal",
    } <= result.labels  # fmt: skip
    fresh = draws.pack([policy_rng(1, i) for i in range(16)])
    drew = (result.batch.rng_states != fresh).any(axis=1)
    assert drew.sum() >= 8, "most robots should have drawn random numbers"
    assert (result.batch.watchdog_detections > 0).any()
    grids = result.batch.state[5][0]  # (n, 2, h, w): every robot's window on its memory
    assert grids.shape[2] > 50, "the robots' memory grids grow to the arena they cover"


def test_staged_episodes_collect_type_b_as_the_python_policy():
    result = compare("staged", 1, 2, {})
    assert "collect type B" in result.labels


def test_parameters_are_checked_as_the_python_policy_checks_them():
    for bad in ({"lane_spacing": 0}, {"watchdog": 1}, {"resource_heat": "hot"}):
        with pytest.raises(ValueError) as python_error:
            ReactivePolicy(**bad)
        with pytest.raises(ValueError) as compiled_error:
            ReactiveBatch(**bad)
        assert str(compiled_error.value) == str(python_error.value)


def test_parameters_it_does_not_compile_make_it_refuse():
    assert ReactiveBatch.supports({}) and ReactiveBatch.supports(MEMORY_ONLY)
    assert not ReactiveBatch.supports({"headings": 8})
    with pytest.raises(ValueError, match="does not implement headings"):
        ReactiveBatch(headings=8)
    # The switches to other readings of the paper: only at today's robot's values.
    assert ReactiveBatch.supports({"diagonal": False, "lap": True})
    assert not ReactiveBatch.supports({"diagonal": True})
    with pytest.raises(ValueError, match="does not implement lap=False"):
        ReactiveBatch(lap=False)
    assert agents.batched("paper_faithful") is None
    assert isinstance(agents.batched("memory_only"), ReactiveBatch)


def test_the_reactive_policies_name_their_batched_form():
    assert ReactivePolicy.batched == "agents.compiled_reactive:ReactiveBatch"


@njit
def _steps_in_compiled_code(state, observations, actions, codes):
    act_all(state, observations, actions, codes)


def test_the_kernel_runs_inside_another_compiled_function():
    config = ForagingConfig.from_mapping({**WORLDS["plain"], "n_robots": 4})
    env = stigmergy.parallel_env(config=config)
    observations, infos = env.reset(seed=3)
    ids = env.possible_agents
    knowledge = [Knowledge.from_mapping(infos[rid]) for rid in ids]
    space, action_space = env.observation_space(ids[0]), env.action_space(ids[0])
    by_python, by_kernel = ReactiveBatch(), ReactiveBatch()
    for batch in (by_python, by_kernel):
        batch.reset(ids, space, action_space, [policy_rng(3, i) for i in range(4)], knowledge)
    function, state = by_kernel.kernel()
    assert function is act_all
    actions, codes = np.zeros(4, dtype=np.int64), np.zeros(4, dtype=np.int64)
    for _ in range(60):
        stacked = {key: np.stack([observations[rid][key] for rid in ids]) for key in KEYS}
        expected = by_python.act_batch(stacked)
        _steps_in_compiled_code(state, tuple(stacked[key] for key in KEYS), actions, codes)
        assert actions.tolist() == expected.tolist()
        assert codes.tolist() == by_python.behaviour_codes.tolist()
        observations, *_ = env.step(dict(zip(ids, expected.tolist(), strict=True)))
    env.close()


def test_the_entry_point_names_the_digest_of_the_rules_it_compiles():
    """numba caches act_all by its own file only: a rule edited elsewhere must change it."""
    digest = rules_digest()
    assert compiled_reactive.RULES_DIGEST == digest, (
        f"the compiled rules changed: set RULES_DIGEST = {digest!r} in "
        "agents/compiled_reactive.py, so that numba recompiles act_all"
    )
