"""The bench command measures what it says and writes its table in place."""

import re

from experiments.bench.bench import TrivialParallelEnv, fitted_exponent, format_table, run_bench
from experiments.commands.bench import BEGIN, END, write_block


def test_quick_bench_measures_every_group():
    result = run_bench(quick=True, others=False)
    groups = {row.group for row in result.rows}
    assert {
        "API floor",
        "env, random actions",
        "pheromone update, compiled kernel",
        "copy of the same arrays",
        "reactive decisions, one robot at a time",
        "reactive decisions, compiled loop",
        "stand-in swarm step, dense fields",
        "stand-in swarm step, tiled fields",
    } <= groups
    assert all(row.us_per_step > 0 for row in result.rows)
    kernel = next(r for r in result.rows if r.group == "pheromone update, compiled kernel")
    error = float(re.search(r"error vs scipy ([0-9.e+-]+)", kernel.note).group(1))
    assert error < 1e-6
    table = format_table(result)
    assert table.count("\n") == len(result.rows) + 1
    assert "exponent_cells" in result.facts


def test_fitted_exponent_recovers_known_growth():
    assert abs(fitted_exponent([1, 2, 4, 8], [3, 6, 12, 24]) - 1.0) < 1e-9
    assert abs(fitted_exponent([1, 10, 100], [5, 5, 5])) < 1e-9


def test_trivial_env_keeps_the_observation_contract():
    env = TrivialParallelEnv(3, max_cycles=2)
    observations, _ = env.reset()
    assert set(observations["agent_0"]) == set(env.observation_space("agent_0").spaces)
    env.step({})
    *_, truncations, _ = env.step({})
    assert all(truncations.values()) and env.agents == []


def test_write_block_replaces_only_the_marked_table(tmp_path):
    path = tmp_path / "BENCHMARKS.md"
    path.write_text(f"# Benchmarks\n\nintro\n\n{BEGIN}\nold\n{END}\n\noutro\n")
    write_block(path, f"{BEGIN}\nnew table\n{END}")
    text = path.read_text()
    assert "new table" in text and "old" not in text
    assert text.startswith("# Benchmarks\n\nintro") and text.rstrip().endswith("outro")


def test_the_batched_path_is_measured_beside_its_floor_and_the_per_robot_path():
    from experiments.bench.bench import BenchResult, bench_swarm_step, bench_whole_episodes

    result = BenchResult()
    bench_swarm_step(result, 4, 20, 30)
    small = dict(width=16, height=16, n_type_a=3, n_type_b=1, n_obstacles=1, goal_length=4,
                 max_cycles=400)  # fmt: skip
    bench_whole_episodes(result, [2], 1, **small)
    groups = [row.group for row in result.rows]
    assert groups == [
        "batched floor: World.step + observe, random actions",
        "env + random policy, compiled path",
        "env + reactive policy, compiled path",
        "env + stigmergic policy, compiled path",
        "env + reactive policy, compiled loop, decisions unchecked",
        "env + stigmergic policy, compiled loop, decisions unchecked",
        "whole episode, reactive, per-robot PettingZoo path",
        "whole episode, reactive, compiled path",
    ]
    assert all(row.us_per_step > 0 for row in result.rows)
    assert "× the world floor" in result.rows[2].note
    assert result.rows[-1].note.endswith("records equal")
    assert "the check of every decision costs" in result.rows[4].note
    assert abs(result.facts["decision_check_cost_reactive"]) < 1  # a ratio, not a guess
    assert result.facts["whole_episode_speedup_2"] > 0
