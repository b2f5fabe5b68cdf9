"""A compiled policy (:mod:`agents.compiled_policy`) as the built-in robots use it: its team
step inside other compiled code, its robots' generators, its cache, and every preset of
the built-ins compiled."""

from __future__ import annotations

import gc
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

import agents
import stigmergy
from agents.compiled_policy import compiled_sources
from agents.reactive import ReactivePolicy
from agents.rules.compiler import rule
from agents.stigmergic import StigmergicPolicy
from stigmergy import draws
from stigmergy.sensor_table import SENSORS

from .conftest import reset_alone

ROOT = Path(__file__).resolve().parents[2]
PLAIN = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
             max_cycles=600)  # fmt: skip


@njit
def _steps_in_compiled_code(act, state, readings, actions, codes):
    act(state, readings, actions, codes)


@pytest.mark.parametrize("policy_class", [ReactivePolicy, StigmergicPolicy])
def test_the_team_step_runs_inside_another_compiled_function(policy_class):
    env = stigmergy.parallel_env(**PLAIN, n_robots=4)
    observations, infos = env.reset(seed=3)
    ids = env.possible_agents
    knowledge = [env.knowledge] * len(ids)
    space, action_space = env.observation_space(ids[0]), env.action_space(ids[0])
    by_python, by_kernel = policy_class(), policy_class()
    for policy in (by_python, by_kernel):
        rngs = [
            np.random.default_rng(np.random.SeedSequence(3, spawn_key=(1, i))) for i in range(4)
        ]
        policy.reset(ids, space, action_space, rngs, knowledge)
    act, state = by_kernel.kernel()
    actions, codes = np.zeros(4, dtype=np.int64), np.zeros(4, dtype=np.int64)
    labels = set()
    for _ in range(60):
        stacked = {s.name: np.stack([observations[rid][s.name] for rid in ids]) for s in SENSORS}
        expected = by_python.act_batch(stacked)
        _steps_in_compiled_code(act, state, tuple(stacked[s.name] for s in SENSORS), actions, codes)
        assert actions.tolist() == expected.tolist()
        assert codes.tolist() == by_python.behaviour_codes.tolist()
        labels |= set(by_python.labels())
        observations, *_ = env.step(dict(zip(ids, expected.tolist(), strict=True)))
    env.close()
    assert len(labels) >= 2  # the robots did more than one thing


class _Counting(StigmergicPolicy):
    refcounting = True  # its team step counts references, as a user's policy's does


def test_a_counting_team_step_keeps_its_memory_views_counted():
    """A policy whose step counts references (the default) gets its memory as views it
    counts: hundreds of steps with the collector running leave the store intact and the
    decisions those of the uncounted step."""
    env = stigmergy.parallel_env(**PLAIN, n_robots=4)
    observations, infos = env.reset(seed=5)
    ids = env.possible_agents
    counted, uncounted = _Counting(), StigmergicPolicy()
    for policy in (counted, uncounted):
        rngs = [
            np.random.default_rng(np.random.SeedSequence(5, spawn_key=(1, i))) for i in range(4)
        ]
        policy.reset(ids, env.observation_space(ids[0]), env.action_space(ids[0]), rngs,
                     [env.knowledge] * len(ids))  # fmt: skip
    for _ in range(300):
        stacked = {s.name: np.stack([observations[rid][s.name] for rid in ids]) for s in SENSORS}
        actions = uncounted.act_batch(stacked)
        assert counted.act_batch(stacked).tolist() == actions.tolist()
        gc.collect()
        np.zeros((64, 64)).sum()  # the allocator reuses what a wrong count freed
        if not env.agents:
            break
        observations, *_ = env.step(dict(zip(ids, actions.tolist(), strict=True)))
    env.close()
    assert [sys.getrefcount(part) for part in counted.state[3]] == [
        sys.getrefcount(part) for part in uncounted.state[3]
    ]


def test_a_rule_that_returns_an_array_is_refused_as_it_compiles():
    # (numba itself refuses a bare array returned without counting; not one in a tuple)
    @rule
    def rows(grid):
        return grid[0], grid[1]

    @njit
    def caller(grid):
        top, bottom = rows(grid)
        return top.sum() + bottom.sum()

    with pytest.raises(Exception, match="rule .*rows returns UniTuple\\(array\\(int64"):
        caller(np.zeros((2, 2), dtype=np.int64))

    @rule(inline=True)
    def inlined_rows(grid):
        return grid[0], grid[1]

    @njit
    def inlined_caller(grid):
        top, bottom = inlined_rows(grid)
        return top.sum() + bottom.sum()

    assert inlined_caller(np.ones((2, 2), dtype=np.int64)) == 4


def test_the_rules_draw_what_each_robots_generator_draws():
    """The rules draw from copies of the robots' generators (stigmergy.draws), exactly
    what numpy would draw; sync_generators hands the generators back where they are."""
    policy = reset_alone(ReactivePolicy(), seed=42, n_robots=2)
    numpy_rngs = [np.random.default_rng(np.random.SeedSequence(42, spawn_key=(1, i)))
                  for i in range(2)]  # fmt: skip
    order = np.random.default_rng(7)
    for choice, i in zip(order.integers(0, 3, size=2000).tolist(),
                         order.integers(0, 2, size=2000).tolist(), strict=True):  # fmt: skip
        rows, numpy_rng = policy.rng_states[i], numpy_rngs[i]
        if choice == 0:
            assert draws.uniform(rows) == numpy_rng.random()
        elif choice == 1:
            assert draws.integers(rows, 1, 4) == numpy_rng.integers(1, 4)
        else:
            assert draws.integers(rows, -3, 1000) == numpy_rng.integers(-3, 1000)
    policy.sync_generators()
    for rng, numpy_rng in zip(policy.rngs, numpy_rngs, strict=True):
        assert rng.bit_generator.state == numpy_rng.bit_generator.state


def test_a_generator_other_than_pcg64_is_refused():
    env = stigmergy.parallel_env()
    _, infos = env.reset(seed=0)
    with pytest.raises(ValueError, match="MT19937"):
        ReactivePolicy().reset(
            ["robot_0"], env.observation_space("robot_0"), env.action_space("robot_0"),
            [np.random.Generator(np.random.MT19937(0))], [env.knowledge],
        )  # fmt: skip


def test_every_control_and_variant_is_compiled_with_its_parameters():
    presets = {**agents.CONTROLS, **agents.VARIANTS}
    for name, (base, values, _) in presets.items():
        batch = agents.batched(name)
        assert type(batch) is agents.resolve(base), name
        assert {key: batch.values[key] for key in values} == values, name
        # The per-robot policy of the name is the same compiled robot, for one robot.
        single = agents.make(name)
        assert type(single.batch) is type(batch) and single.batch.values == batch.values
    assert agents.batched("stigmergic", diagonal=True).values["diagonal"] is True
    tuned = agents.batched({"policy": "no_recruitment", "lap": False})
    assert (tuned.values["recruit"], tuned.values["lap"]) == (False, False)


@pytest.mark.parametrize("policy_class", [ReactivePolicy, StigmergicPolicy])
def test_the_team_step_is_cached_under_every_file_of_its_rules(policy_class):
    """The cached team step is named after the sources it compiles: a rule edited
    anywhere must recompile it."""
    hashed = {Path(path) for path in compiled_sources(policy_class)}
    rules = {ROOT / "agents" / "rules" / name for name in (
        "memory.py", "navigation.py", "reactive.py", "sweep.py", "thermal.py")}  # fmt: skip
    assert rules <= hashed
    assert ROOT / "stigmergy" / "draws.py" in hashed
    if policy_class is StigmergicPolicy:
        assert ROOT / "agents" / "rules" / "stigmergic.py" in hashed


def test_the_team_step_is_cached_under_the_constants_it_freezes():
    """The rules compile in the constants they import (labels, motions): the files those
    come from key the cached team step too, and nothing else does."""
    hashed = {Path(path) for path in compiled_sources(StigmergicPolicy)}
    assert ROOT / "agents" / "rules" / "state.py" in hashed
    assert ROOT / "stigmergy" / "constants.py" in hashed
    elsewhere = {ROOT / "stigmergy" / "env.py", ROOT / "experiments" / "reports" / "plots.py"}
    assert not hashed & elsewhere


_DECISIONS = """
import json, sys
import numpy as np
import stigmergy
from agents.stigmergic import StigmergicPolicy
from experiments.episodes.seeds import policy_rng

env = stigmergy.parallel_env(n_robots=2, max_cycles=250, layout="clustered")
observations, infos = env.reset(seed=3)
ids = env.possible_agents
policy = StigmergicPolicy()
policy.reset(ids, env.observation_space(ids[0]), env.action_space(ids[0]),
             [policy_rng(3, i) for i in range(2)], [env.knowledge] * len(ids))
decisions = []
while env.agents:
    batch = {k: np.stack([observations[r][k] for r in ids]) for k in observations[ids[0]]}
    actions = policy.act_batch(batch)
    decisions.append(actions.tolist() + policy.behaviour_codes.tolist())
    observations, *_ = env.step(dict(zip(ids, actions.tolist())))
print(json.dumps(decisions))
"""


def test_the_rules_run_as_plain_python_with_the_compiled_decisions():
    """Under NUMBA_DISABLE_JIT=1 (a debugger's view) the same definition runs as Python and
    decides exactly as compiled, draws included."""
    import json
    import os
    import subprocess
    import sys

    def decisions(**environment):
        result = subprocess.run(
            [sys.executable, "-c", _DECISIONS], capture_output=True, text=True, timeout=600,
            env=dict(os.environ, **environment),
        )  # fmt: skip
        assert result.returncode == 0, result.stderr[-2000:]
        return json.loads(result.stdout)

    compiled, python = decisions(), decisions(NUMBA_DISABLE_JIT="1")
    assert len(compiled) == 250 and python == compiled
    assert len({tuple(step) for step in compiled}) > 10  # the robots did many things
