"""Tables from stored results agree with the statistics computed by hand on the episodes."""

import numpy as np
import pytest
from experiment_helpers import TINY_WORLD, WANDER, tiny_study_table

from experiments.analysis import ranks, stats
from experiments.analysis.tables import (
    comparison_table,
    deliveries_frame,
    export,
    load,
    long_frame,
    summary_table,
)
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore
from stigmergy.counters import COUNTERS


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("results")
    table = tiny_study_table(
        replicates=6, world=TINY_WORLD | {"max_cycles": 1500}, grid={"n_robots": [1, 2, 3]}
    )
    with ResultStore(folder) as store:
        run_study(build_study(table), store, workers=1, progress=False)
    return load(folder)


def test_episode_rows_carry_coordinates_seeds_and_figures(results):
    frame = results.episodes
    assert len(frame) == 18 and results.missing == 0
    assert list(frame["coord.n_robots"]) == [1] * 6 + [2] * 6 + [3] * 6
    for row in frame.to_dict("records"):
        record = results.records[row["key"]]
        assert row["seed"] == record.seed and row["steps"] == record.steps
        assert row["n_robots"] == row["coord.n_robots"] == record.n_robots


def test_summary_matches_statistics_of_each_configuration(results):
    frame, summary = results.episodes, summary_table(results)
    for row in summary.to_dict("records"):
        episodes = frame[frame["label"] == row["label"]]
        expected = stats.summarise(episodes["steps"])
        assert row["episodes"] == 6
        assert row["steps_median"] == np.median(episodes["steps"]) == expected.median
        assert row["steps_iqr"] == expected.iqr
        assert (row["steps_ci_low"], row["steps_ci_high"]) == (expected.ci_low, expected.ci_high)
        assert row["completion_rate"] == episodes["completed"].mean()


def test_comparison_pairs_the_shared_seeds(results):
    frame, table = results.episodes, comparison_table(results)
    assert list(table["label"]) == ["n_robots=2", "n_robots=3"]
    assert set(table["baseline"]) == {"n_robots=1"}
    baseline = frame[frame["label"] == "n_robots=1"].set_index("seed")["steps"]
    for row in table.to_dict("records"):
        mine = frame[frame["label"] == row["label"]].set_index("seed")["steps"]
        # Every point runs on the study's replicate seeds: the paired test, seed by seed.
        assert row["test"] == stats.PAIRED_TEST and row["n"] == 6
        pairs = baseline.loc[mine.index]
        # Steps are positive: the test ranks the per-seed log-ratios.
        log_ratios = np.log(mine.to_numpy() / pairs.to_numpy())
        assert (row["statistic"], row["p"]) == pytest.approx(ranks.signed_rank(log_ratios)[:2])
        effect = stats.ratio_effect(mine.to_numpy(), pairs.to_numpy(), paired=True)
        assert (row["ratio"], row["ratio_ci_low"], row["ratio_ci_high"]) == effect
        assert row["ratio_ci_low"] <= row["ratio"] <= row["ratio_ci_high"]
        assert row["a12"] == stats.a12(mine, baseline)
    assert list(table["p_holm"]) == pytest.approx(stats.holm(list(table["p"])), nan_ok=True)


def test_long_form_has_one_row_per_episode_robot_and_figure(results):
    long = long_frame(results)
    figures = len(next(iter(results.records.values())).metrics())
    robots = sum(r.n_robots for r in results.records.values())
    per_robot = len(COUNTERS) + 1  # every counter, and deliveries of either type
    assert len(long) == 18 * figures + robots * per_robot
    turns = long[(long.robot == "robot_1") & (long.metric == "turns")]
    for row in turns.to_dict("records"):
        assert row["value"] == results.records[row["key"]].robots[1].turns


def test_deliveries_and_exports(results, tmp_path):
    deliveries = deliveries_frame(results)
    assert len(deliveries) == sum(r.delivered for r in results.records.values())
    written = {path.name for path in export(results, tmp_path)}
    assert {"episodes.csv", "records_long.csv", "summary.csv", "comparison.csv"} <= written
    assert "episodes.parquet" in written  # pyarrow is a test dependency


def test_each_control_is_compared_with_the_policy_it_ablates(tmp_path):
    from experiments.analysis.tables import control_table

    table = tiny_study_table(
        world=TINY_WORLD | {"width": 8, "height": 8, "max_cycles": 600},
        baseline={"policy": "memory_only"},
        grid={
            "policy": ["memory_only", "reactive", "stigmergic", "no_recruitment", WANDER],
            "n_robots": [2],
        },
    )
    with ResultStore(tmp_path) as store:
        run_study(build_study(table), store, workers=1, progress=False)
    results = load(tmp_path)
    controls = control_table(results)
    pairs = list(zip(controls["label"], controls["baseline"], strict=True))
    # A policy that is no control (the wanderer) and the policies ablated are left out.
    assert pairs == [
        ("policy=memory_only, n_robots=2", "policy=reactive, n_robots=2"),
        ("policy=no_recruitment, n_robots=2", "policy=stigmergic, n_robots=2"),
    ]
    assert set(controls["test"]) == {stats.PAIRED_TEST}
    assert list(controls["p_holm"]) == stats.holm(list(controls["p"]))
    assert "controls.csv" in {p.name for p in export(results, tmp_path / "tables")}
