"""The factorial analysis against sums of squares computed by hand on balanced designs."""

import itertools

import numpy as np
import pandas as pd
import pytest

from experiments.analysis import design


def balanced(effect, replicates=4, seed=0, noise=0.05):
    """Episodes of a 2×3 grid: log steps = effect(a, b) + a seed's world + noise."""
    rng = np.random.default_rng(seed)
    worlds = rng.normal(0.0, 0.3, replicates)
    rows = []
    for a, b in itertools.product([0, 1], [0.0, 0.1, 0.2]):
        for replicate in range(replicates):
            value = effect(a, b) + worlds[replicate] + rng.normal(0.0, noise)
            rows.append({"coord.a": a, "coord.b": b, "seed": 100 + replicate,
                         "steps": float(np.exp(6 + value))})  # fmt: skip
    return pd.DataFrame(rows)


def test_sums_of_squares_of_a_balanced_design_by_hand():
    frame = balanced(lambda a, b: 0.4 * a + b + (0.5 * a if b == 0.2 else 0.0))
    analysis = design.analyse(frame, ["a", "b"])
    assert analysis.response == "log(steps)" and analysis.blocked and analysis.n == 24
    y = np.log(frame["steps"])
    grand = y.mean()
    by_a = y.groupby(frame["coord.a"]).mean()
    by_b = y.groupby(frame["coord.b"]).mean()
    by_seed = y.groupby(frame["seed"]).mean()
    cells = y.groupby([frame["coord.a"], frame["coord.b"]]).mean()
    ss_a = 12 * ((by_a - grand) ** 2).sum()  # 12 episodes at each level of a
    ss_b = 8 * ((by_b - grand) ** 2).sum()
    ss_seed = 6 * ((by_seed - grand) ** 2).sum()
    interaction = [
        cells[(a, b)] - by_a[a] - by_b[b] + grand for a, b in itertools.product([0, 1], by_b.index)
    ]
    ss_ab = 4 * (np.array(interaction) ** 2).sum()
    assert analysis.term("a")["sum_sq"] == pytest.approx(ss_a)
    assert analysis.term("b")["sum_sq"] == pytest.approx(ss_b)
    assert analysis.term("a", "b")["sum_sq"] == pytest.approx(ss_ab)
    assert analysis.term("seed (block)")["sum_sq"] == pytest.approx(ss_seed)
    assert analysis.term("a", "b")["df"] == 2 and analysis.term("residual")["df"] == 15
    assert analysis.table["share"].sum() == pytest.approx(1.0)


def test_an_interaction_is_found_only_where_there_is_one():
    crossed = design.analyse(balanced(lambda a, b: 0.5 * a if b == 0.2 else 0.0), ["a", "b"])
    additive = design.analyse(balanced(lambda a, b: 0.5 * a + b), ["a", "b"])
    assert crossed.term("a", "b")["p"] < 1e-6
    assert additive.term("a", "b")["p"] > 0.01
    assert additive.term("a")["p"] < 1e-4 and additive.term("b")["p"] < 1e-4


def test_points_on_different_seeds_are_not_blocked():
    frame = balanced(lambda a, b: a)
    frame.loc[frame["coord.a"] == 1, "seed"] += 50
    assert not design.analyse(frame, ["a", "b"]).blocked


def test_one_factor_is_not_a_design():
    assert design.analyse(balanced(lambda a, b: a), ["a"]) is None
    assert design.swept_factors(("a", "b"), [{"a": 1, "b": 2}, {"a": 1, "b": 3}]) == ("b",)


def test_a_factor_left_with_one_level_is_not_analysed():
    # Every episode of a = 1 failed and was left out: a has no contrast left.
    frame = balanced(lambda a, b: a + b)
    assert design.analyse(frame[frame["coord.a"] == 0], ["a", "b"]) is None
    assert design.analyse(frame, ["a", "b"]) is not None
