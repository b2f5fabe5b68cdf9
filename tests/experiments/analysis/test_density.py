"""The density analysis on synthetic studies whose answers are computed by hand."""

import math
import re

import matplotlib.image
import numpy as np
import pandas as pd
import pytest
from experiment_helpers import SMALL_WORLD, TINY_WORLD

from experiments.analysis import density
from experiments.analysis.tables import Results
from experiments.reports import density_report
from experiments.studies.spec import build_study
from stigmergy import ForagingConfig

SIZES = (1, 4, 10)
SEEDS = range(100, 110)


def study(layouts=("uniform",)):
    table = {
        "name": "density",
        "replicates": 10,
        "world": dict(SMALL_WORLD),
        "team": "memory_only",
        "baseline": {"policy": "memory_only"},
        "grid": {"layout": list(layouts), "policy": ["memory_only", "stigmergic"],
                 "n_robots": list(SIZES)},
    }  # fmt: skip
    return build_study(table)


def episodes(study, steps, shares=None, truncated=()):
    """One row per point and seed: ``steps[(policy, size)](seed index)``; the interference
    shares ``shares[(policy, size)](seed index)`` (0 by default); ``truncated`` lists
    ``(policy, size, seed index)`` episodes that hit the horizon."""
    rows = []
    for point in study.points:
        key = (point.coords["policy"], point.coords["n_robots"])
        for index, seed in enumerate(SEEDS):
            share = shares[key](index) if shares else 0.0
            rows.append(
                {"label": point.label, "seed": seed, "steps": float(steps[key](index)),
                 "truncated": (*key, index) in truncated, "laser_on_robot_share": share,
                 "waits_share": 0.01, "blocked_by_robot_share": 0.0,
                 "blocked_by_wall_share": 0.0, "find_goal_share": 0.1,
                 "goal_crowding": 0.5 * key[1]}
            )  # fmt: skip
    return pd.DataFrame(rows)


def world_noise(index):
    return 1000 + 37 * index  # every seed a different world


def test_free_cells_and_density_of_the_papers_world():
    paper = ForagingConfig().to_dict()
    assert density.free_cells(paper) == 50 * 50 - 2 * 4 * 4 == 2468
    assert density.robots_per_free_cell(paper | {"n_robots": 256}) == pytest.approx(256 / 2468)


def test_series_group_points_by_world_and_carry_the_density():
    series = density.density_series(study(("uniform", "clustered")))
    assert [s.name for s in series] == ["layout=uniform", "layout=clustered"]
    first = series[0]
    assert first.sizes == [1, 4, 10]
    assert first.labels["stigmergic"][4] == "layout=uniform, policy=stigmergic, n_robots=4"
    free = 20 * 20 - 16  # SMALL_WORLD: one 4×4 obstacle
    assert first.density == {1: 1 / free, 4: 4 / free, 10: 10 / free}
    assert first.resources == {1: 3, 4: 3, 10: 3}


def test_a_study_without_policies_and_sizes_has_no_series():
    table = {"team": "random", "world": dict(SMALL_WORLD), "grid": {"n_robots": [1, 2]}}
    assert density.density_series(build_study(table)) == []


def faster_then_slower(study):
    """stigmergic half the time of memory_only alone, the same with 4 (one seed in two
    faster), 1.5 times it with 10 robots, on every seed."""
    return {
        ("memory_only", 1): world_noise,
        ("stigmergic", 1): lambda i: 0.5 * world_noise(i),
        ("memory_only", 4): world_noise,
        ("stigmergic", 4): lambda i: world_noise(i) + (10 if i % 2 else -10) * (i + 1),
        ("memory_only", 10): world_noise,
        ("stigmergic", 10): lambda i: 1.5 * world_noise(i),
    }


def test_the_advantage_that_reverses():
    s = study()
    series = density.density_series(s)
    table = density.reversal_table(episodes(s, faster_then_slower(s)), series)
    rows = table.set_index("n_robots")
    assert list(rows.index) == [1, 4, 10]
    # Every seed one way: exact two-sided p = 2 / 2^10; Holm over the 3 sizes of the series.
    assert rows.loc[1, "p"] == rows.loc[10, "p"] == 2 / 1024
    assert rows.loc[1, "p_holm"] == pytest.approx(3 * 2 / 1024)
    assert rows.loc[10, "p_holm"] == pytest.approx(3 * 2 / 1024)
    assert rows.loc[1, "ratio"] == pytest.approx(0.5) and rows.loc[10, "ratio"] == pytest.approx(
        1.5
    )
    # The largest p of a Holm family is multiplied by 1.
    assert rows.loc[4, "p"] > 0.5 and rows.loc[4, "p_holm"] == rows.loc[4, "p"]
    # At 4 robots the per-seed ratios stay within a few per cent of 1: the CI rules out a
    # meaningful effect, so the shared verdict says "no detectable difference".
    assert list(rows["verdict"]) == ["faster", "no detectable difference", "slower"]
    assert rows.loc[10, "median"] == 1.5 * rows.loc[10, "median_control"]
    (answer,) = density.reversals(table)
    assert answer.faster_at == (1,) and answer.slower_at == (10,)
    assert answer.reverses_at == 10 and answer.largest == 10
    assert answer.density_at == pytest.approx(10 / 384)
    assert answer.same_at == (4,) and answer.inconclusive_at == ()
    assert answer.text == (
        "faster at 1 robot; slower at 10 robots; no detectable difference at 4 robots; "
        "the advantage reverses at 10 robots (0.026 robots per free cell): faster in a "
        "smaller team, significantly slower in this one"
    )


def test_no_reversal_up_to_the_largest_team():
    s = study()
    steps = faster_then_slower(s) | {("stigmergic", 10): world_noise}
    (answer,) = density.reversals(
        density.reversal_table(episodes(s, steps), density.density_series(s))
    )
    assert answer.reverses_at is None and answer.largest == 10
    assert answer.same_at == (4, 10)
    assert answer.text == (
        "faster at 1 robot; no detectable difference at 4 and 10 robots; no larger team is "
        "significantly slower, up to 10 robots (0.026 robots per free cell): the advantage "
        "does not reverse"
    )


def test_slower_without_an_advantage_first_is_no_reversal():
    s = study()
    steps = faster_then_slower(s) | {("stigmergic", 1): lambda i: 2 * world_noise(i)}
    (answer,) = density.reversals(
        density.reversal_table(episodes(s, steps), density.density_series(s))
    )
    assert answer.faster_at == () and answer.slower_at == (1, 10)
    assert answer.reverses_at is None
    assert answer.text == (
        "slower at 1 and 10 robots; no detectable difference at 4 robots; never significantly "
        "faster up to 10 robots"
    )


def test_each_series_is_its_own_holm_family():
    s = study(("uniform", "clustered"))
    table = density.reversal_table(episodes(s, faster_then_slower(s)), density.density_series(s))
    assert len(table) == 6
    # Holm over 3 sizes, not 6: one family per series.
    assert list(table.loc[table["n_robots"] == 1, "p_holm"]) == pytest.approx([3 * 2 / 1024] * 2)


def test_truncated_pairs_are_counted_and_keep_their_sign():
    s = study()
    steps = faster_then_slower(s) | {("stigmergic", 10): lambda i: 20000}  # the horizon
    truncated = {("stigmergic", 10, i) for i in range(10)} | {("memory_only", 10, 0)}
    table = density.reversal_table(
        episodes(s, steps, truncated=truncated), density.density_series(s)
    )
    row = table.set_index("n_robots").loc[10]
    assert row["truncated"] == 10 and row["verdict"] == "slower"


def test_interference_means_and_goal_crowding_per_robot():
    s = study()
    shares = {key: (lambda i, n=key[1]: 0.01 * n) for key in faster_then_slower(s)}
    table = density.interference_table(episodes(s, faster_then_slower(s), shares),
                                       density.density_series(s))  # fmt: skip
    row = table.set_index(["policy", "n_robots"]).loc[("stigmergic", 4)]
    assert row["laser_on_robot_share"] == pytest.approx(0.04) and row["episodes"] == 10
    assert row["goal_crowding_per_robot"] == pytest.approx(0.5)  # 0.5 n robots near, per robot
    assert row["density"] == pytest.approx(4 / 384)


def test_interference_that_grows_with_density_then_stops():
    s = study()
    # The share rises from 1 to 4 robots on every seed, then moves both ways at 10.
    shares = {
        (policy, 1): (lambda i: 0.0) for policy in ("memory_only", "stigmergic")
    } | {
        (policy, 4): (lambda i: 0.1 + 0.001 * i) for policy in ("memory_only", "stigmergic")
    } | {
        (policy, 10): (lambda i: 0.1 + 0.001 * i + (0.01 if i % 2 else -0.01) * (i + 1))
        for policy in ("memory_only", "stigmergic")
    }  # fmt: skip
    frame = episodes(s, faster_then_slower(s), shares)
    table = density.interference_steps(frame, density.density_series(s), ["laser_on_robot_share"])
    rows = table[table["policy"] == "memory_only"].set_index("size")
    assert list(rows["next"]) == [4, 10]
    assert rows.loc[1, "p"] == 2 / 1024 and rows.loc[1, "p_holm"] == pytest.approx(2 * 2 / 1024)
    assert rows.loc[1, "difference"] == pytest.approx(
        np.median([0.1 + 0.001 * i for i in range(10)])
    )
    assert list(rows["verdict"]) == ["more", "not significant"]
    assert not math.isnan(rows.loc[4, "p"]) and rows.loc[4, "p"] > 0.05


def synthetic_results(s, steps, truncated=()):
    frame = episodes(s, steps, truncated=truncated)
    frame["efficiency"] = 1000 * 3 / (frame["steps"] * frame["label"].map(
        {p.label: p.coords["n_robots"] for p in s.points}))  # fmt: skip
    return Results(s, frame, {}, 0)


def test_the_report_section_gives_the_answer_and_names_the_family_of_its_tests():
    s = study()
    results = synthetic_results(s, faster_then_slower(s))
    text = density_report.density_text(results)
    assert "robots per free cell" in text
    # One world: no world column, and the answer is a sentence of its own.
    assert "| world |" not in text and "layout=uniform" not in text
    assert "\nFaster at 1 robot; slower at 10 robots; no detectable difference at 4 robots; " \
        "the advantage reverses at 10 robots" in text  # fmt: skip
    # Each comparison's test is in the family that holds it, and only there.
    assert re.search(r"\| 10 \| 0\.026 \| 1\d{3}\.\d \| 1\d{3}\.\d \| 0 \| "
                     r"`against the baseline` \| slower \|", text)  # fmt: skip
    assert "Wilcoxon signed-rank" not in text.split("Interference against density")[0]
    assert "share of robot-steps" in text and "1 → 4" in text


def test_two_worlds_keep_the_world_column_and_name_each_answer():
    s = study(("uniform", "clustered"))
    text = density_report.density_text(synthetic_results(s, faster_then_slower(s)))
    assert "| world |" in text
    assert "- layout=uniform: faster at 1 robot; slower at 10 robots;" in text


def test_the_density_figure_has_a_panel_column_per_world(tmp_path):
    widths = []
    for layouts in (("uniform",), ("uniform", "clustered")):
        s = study(layouts)
        truncated = {("stigmergic", 10, i) for i in range(10)}  # left out of the steps panel
        path = density_report.density_plot(
            synthetic_results(s, faster_then_slower(s), truncated), tmp_path / "density.png"
        )
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        widths.append(matplotlib.image.imread(path).shape[1])
    assert widths[1] > 1.7 * widths[0]


def test_a_team_that_delivers_nothing_leaves_its_panels_empty(tmp_path):
    s = study()
    every = {(policy, size, i) for policy in ("memory_only", "stigmergic")
             for size in SIZES for i in range(10)}  # fmt: skip
    results = synthetic_results(s, {key: (lambda i: 400) for key in faster_then_slower(s)}, every)
    results.episodes["efficiency"] = 0.0
    path = density_report.density_plot(results, tmp_path / "density.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_sweep_report_has_the_density_section_and_figure(tmp_path):
    from experiments.cli import main

    spec = tmp_path / "density.toml"
    world = TINY_WORLD | {"width": 8, "height": 8, "max_cycles": 600}
    spec.write_text(
        'name = "tiny-density"\nreplicates = 2\nteam = "memory_only"\n'
        'baseline = { policy = "memory_only" }\n[world]\n'
        + "".join(f"{k} = {v}\n" for k, v in world.items())
        + '[grid]\npolicy = ["memory_only", "stigmergic"]\nn_robots = [1, 2]\n',
        encoding="utf-8",
    )
    results = tmp_path / "results"
    assert main(["sweep", str(spec), "--results", str(results), "--workers", "1",
                 "--no-snapshot"]) == 0  # fmt: skip
    report = (results / "report.md").read_text()
    assert "## Density" in report and "![density](figures/density.png)" in report
    # Two pairs cannot reach p < 0.05: no size can be significantly slower.
    assert "| stigmergic is |" in report
    # Two seeds cannot tell anything: inconclusive, never "no difference".
    assert "Inconclusive at 1 and 2 robots; never significantly faster up to 2 robots." in report
    assert "no difference" not in report
    assert (results / "figures" / "density.png").stat().st_size > 2000
