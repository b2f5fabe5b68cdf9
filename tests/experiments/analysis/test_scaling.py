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
    assert analysis.fastest == 4 and analysis.not_slower == (4,) and analysis.seeds == 10
    # Every other size is slower than 4 on every seed: p = 2 / 2^10, × 4 by Holm over the
    # series' four distinct pairs (1, 2 and 8 against 4; the doubling 1 → 2).
    against = analysis.against_fastest.set_index("size")
    assert list(against.index) == [1, 2, 8] and against["slower"].all()
    assert list(against["p_holm"]) == pytest.approx([4 * 2 / 1024] * 3)
    assert analysis.family_size == 4
    # 8 robots are slower than 4 on every seed; the doubling 4 → 8 is the comparison of 8
    # with the fastest, one test with one adjusted p in both tables.
    last = analysis.steps.set_index("size").loc[4]
    assert last["p"] == 2 / 1024 and last["p_holm"] == pytest.approx(4 * 2 / 1024)
    assert last["with_fastest"] and last["p_holm"] == against.loc[8, "p_holm"]
    assert last["ratio"] == pytest.approx(1.4, rel=0.05)
    assert analysis.slows_after == 4


def test_no_slowdown_when_every_doubling_helps():
    frame = episodes({1: 1000, 2: 600, 4: 500, 8: 450}, noise=0.01)
    analysis = scaling.analyse_team_sizes(frame, LABELS, "steps", "reactive")
    assert analysis.fastest == 8 and analysis.slows_after is None


def test_the_fastest_sizes_are_those_not_detectably_slower_than_the_best():
    frame = episodes({1: 1000, 2: 500, 4: 500, 8: 900}, noise=0.1, seeds=20)
    analysis = scaling.analyse_team_sizes(frame, LABELS, "steps", "reactive")
    assert analysis.fastest in (2, 4) and analysis.not_slower == (2, 4)
    against = analysis.against_fastest.set_index("size")
    other = 6 - analysis.fastest  # 2 ↔ 4
    assert not against.loc[other, "slower"] and against.loc[other, "p_holm"] >= stats.ALPHA
    assert against.loc[1, "slower"] and against.loc[8, "slower"]
    # The comparisons are the paired test against the fastest size, Holm over the series'
    # distinct pairs: those three and the doublings not next to the fastest size.
    table = scaling.seed_table(frame, LABELS, "steps")
    p = [stats.compare(table[s], table[analysis.fastest], table.index, table.index).p
         for s in against.index]  # fmt: skip
    own = analysis.steps.loc[~analysis.steps["with_fastest"], "p"].tolist()
    assert list(against["p_holm"]) == pytest.approx(stats.holm(p + own)[:3])


def test_a_size_slower_in_the_median_only_stays_among_the_fastest():
    # 8 robots: 2 % slower than 4, within noise of 10 %; 1 and 2 clearly slower.
    frame = episodes({1: 1000, 2: 700, 4: 500, 8: 510}, noise=0.1, seeds=10)
    analysis = scaling.analyse_team_sizes(frame, LABELS, "steps", "reactive")
    assert analysis.fastest in (4, 8) and analysis.not_slower == (4, 8)


def test_sizes_text_joins_consecutive_sizes():
    sizes = [1, 4, 16, 32, 64, 128]
    assert scaling.sizes_text((32,), sizes) == "32"
    assert scaling.sizes_text((16, 32, 64), sizes) == "16–64"
    assert scaling.sizes_text((4, 32, 64), sizes) == "4, 32–64"


def test_seeds_missing_from_a_size_are_left_out_of_every_size():
    frame = episodes({1: 1000, 2: 600, 4: 500}, noise=0.01)
    frame = frame[~((frame["label"] == "n=4") & (frame["seed"] >= 105))]
    table = scaling.seed_table(frame, {1: "n=1", 2: "n=2", 4: "n=4"}, "steps")
    assert list(table.index) == [100, 101, 102, 103, 104] and list(table.columns) == [1, 2, 4]
    assert stats.compare(table[2], table[1], table.index, table.index).paired
