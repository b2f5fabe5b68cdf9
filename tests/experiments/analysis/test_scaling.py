"""The team-size analysis on synthetic studies whose answers are known."""

import numpy as np
import pandas as pd
import pytest

from experiments.analysis import scaling, stats


def episodes(base: dict[int, float], noise: float, seeds: int = 10) -> pd.DataFrame:
    """Steps = base[size] × a world factor of the seed × noise: every size on every seed."""
    rng = np.random.default_rng(3)
    worlds = rng.uniform(0.8, 1.25, seeds)
    rows = [
        {"label": f"n={size}", "seed": 100 + s,
         "steps": mean * worlds[s] * (1 + noise * rng.standard_normal())}
        for size, mean in base.items()
        for s in range(seeds)
    ]  # fmt: skip
    return pd.DataFrame(rows)


LABELS = {1: "n=1", 2: "n=2", 4: "n=4", 8: "n=8"}


def test_a_clear_optimum_and_the_slowdown_after_it():
    frame = episodes({1: 1000, 2: 600, 4: 500, 8: 700}, noise=0.01)
    analysis = scaling.analyse_team_sizes(frame, LABELS, "steps", "reactive")
    assert (analysis.fastest, analysis.fastest_low, analysis.fastest_high) == (4, 4, 4)
    assert analysis.fastest_share == 1.0 and analysis.seeds == 10
    # 8 robots are slower than 4 on every seed: p = 2 / 2^10, × 3 doublings by Holm.
    last = analysis.steps.set_index("size").loc[4]
    assert last["p"] == 2 / 1024 and last["p_holm"] == pytest.approx(3 * 2 / 1024)
    assert last["ratio"] == pytest.approx(1.4, rel=0.05)
    assert analysis.slows_after == 4


def test_no_slowdown_when_every_doubling_helps():
    frame = episodes({1: 1000, 2: 600, 4: 500, 8: 450}, noise=0.01)
    analysis = scaling.analyse_team_sizes(frame, LABELS, "steps", "reactive")
    assert analysis.fastest == 8 and analysis.slows_after is None


def test_the_ci_of_the_fastest_size_spans_sizes_that_cannot_be_told_apart():
    frame = episodes({1: 1000, 2: 500, 4: 500, 8: 900}, noise=0.1, seeds=20)
    analysis = scaling.analyse_team_sizes(frame, LABELS, "steps", "reactive")
    assert analysis.fastest in (2, 4)
    assert (analysis.fastest_low, analysis.fastest_high) == (2, 4)
    assert 0.2 < analysis.fastest_share < 0.9
    # The bootstrap is seeded: the same data give the same interval.
    assert scaling.fastest_size(scaling.seed_table(frame, LABELS, "steps")) == (
        analysis.fastest, analysis.fastest_low, analysis.fastest_high, analysis.fastest_share,
    )  # fmt: skip


def test_seeds_missing_from_a_size_are_left_out_of_every_size():
    frame = episodes({1: 1000, 2: 600, 4: 500}, noise=0.01)
    frame = frame[~((frame["label"] == "n=4") & (frame["seed"] >= 105))]
    table = scaling.seed_table(frame, {1: "n=1", 2: "n=2", 4: "n=4"}, "steps")
    assert list(table.index) == [100, 101, 102, 103, 104] and list(table.columns) == [1, 2, 4]
    assert stats.compare(table[2], table[1], table.index, table.index).paired
