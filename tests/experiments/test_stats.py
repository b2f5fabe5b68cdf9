import math

import numpy as np
import pytest

from experiments import stats


def test_a12_against_hand_counts():
    assert stats.a12([1, 2, 3], [1, 2, 3]) == 0.5
    assert stats.a12([4, 5], [1, 2]) == 1.0
    assert stats.a12([1, 2], [4, 5]) == 0.0
    # pairs of (3,4,5) with (1,3): wins 1+1+1+1+1, one tie (3,3): (5 + 0.5) / 6
    assert stats.a12([3, 4, 5], [1, 3]) == pytest.approx(5.5 / 6)
    assert math.isnan(stats.a12([], [1]))


def test_effect_magnitudes_follow_vargha_delaney():
    assert stats.effect_magnitude(0.52) == "negligible"
    assert stats.effect_magnitude(0.43) == "small"
    assert stats.effect_magnitude(0.65) == "medium"
    assert stats.effect_magnitude(0.0) == "large"


def test_holm_against_hand_computation():
    # sorted 0.01·3 = 0.03, 0.03·2 = 0.06, 0.04·1 = 0.04 raised to the running max 0.06
    assert stats.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert stats.holm([0.6, 0.7]) == [1.0, 1.0]


def test_holm_leaves_nan_out_of_the_family():
    adjusted = stats.holm([0.02, math.nan, 0.5])
    assert adjusted[0] == pytest.approx(0.04) and adjusted[2] == pytest.approx(0.5)
    assert math.isnan(adjusted[1])


def test_mann_whitney_exact_small_sample():
    # x entirely below y: U = 0, and the exact two-sided p is 2 / C(6, 3) = 0.1
    u, p = stats.mann_whitney([1, 2, 3], [4, 5, 6])
    assert u == 0.0
    assert p == pytest.approx(0.1)


def test_mann_whitney_of_identical_constants_is_nan():
    assert all(math.isnan(v) for v in stats.mann_whitney([5, 5], [5, 5, 5]))


def test_summary_quartiles_and_mean_by_hand():
    summary = stats.summarise([1, 2, 3, 4])
    assert (summary.median, summary.q1, summary.q3) == (2.5, 1.75, 3.25)
    assert summary.iqr == 1.5
    assert summary.mean == 2.5
    assert 1 <= summary.ci_low < 2.5 < summary.ci_high <= 4


def test_bootstrap_ci_is_seeded_and_close_to_the_normal_interval():
    x = np.random.default_rng(0).normal(10.0, 2.0, size=400)
    first, second = stats.summarise(x), stats.summarise(x)
    assert (first.ci_low, first.ci_high) == (second.ci_low, second.ci_high)
    half_width = 1.96 * x.std(ddof=1) / np.sqrt(x.size)
    assert first.ci_low == pytest.approx(x.mean() - half_width, abs=0.2 * half_width)
    assert first.ci_high == pytest.approx(x.mean() + half_width, abs=0.2 * half_width)


def test_degenerate_samples():
    constant = stats.summarise([7, 7, 7])
    assert (constant.ci_low, constant.ci_high) == (7.0, 7.0)
    assert stats.summarise([]).n == 0 and math.isnan(stats.summarise([]).median)


def test_completion_rate_counts_truncated_episodes():
    assert stats.completion_rate([True, False, False, True]) == 0.5
    assert math.isnan(stats.completion_rate([]))
