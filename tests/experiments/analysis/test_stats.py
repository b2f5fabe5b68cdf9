import math

import numpy as np
import pytest

from experiments.analysis import stats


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


def test_signed_rank_exact_against_hand_enumeration():
    # Differences 1…6 all positive: W = 0; of the 2^6 sign patterns one has W- = 0 on each
    # side, so the exact two-sided p is 2 / 64.
    assert stats.wilcoxon_signed_rank([1, 2, 3, 4, 5, 6], [0] * 6) == (0.0, 2 / 64, "exact")
    # Differences 1, -2, 3, 4, 5, 6: W- = 2 (rank 2); the sign patterns with a rank sum of
    # at most 2 are {}, {1}, {2}: p = 2 · 3 / 64.
    x, y = [11, 8, 13, 14, 15, 16], [10] * 6
    assert stats.wilcoxon_signed_rank(x, y) == (2.0, 6 / 64, "exact")


def test_signed_rank_drops_zero_differences_and_knows_identical_samples():
    # The zero pair is dropped: differences 1…5, W = 0, p = 2 / 32.
    assert stats.wilcoxon_signed_rank([1, 2, 3, 4, 5, 9], [0, 0, 0, 0, 0, 9])[1] == 2 / 32
    assert stats.wilcoxon_signed_rank([3, 4], [3, 4]) == (0.0, 1.0, "identical")


def test_compare_pairs_by_seed_whatever_the_order():
    # The same six pairs as above, listed in other orders: seeds match them up.
    x, y = [11, 8, 13, 14, 15, 16], [10] * 6
    y_by_seed = dict(zip([5, 4, 3, 2, 1, 0], [10, 10, 10, 10, 10, 10], strict=True))
    result = stats.compare(x, list(y_by_seed.values()), range(6), list(y_by_seed))
    assert result.test == stats.PAIRED_TEST and result.paired and result.n == 6
    assert result.p == 6 / 64 and result.on_ratios
    # Per-seed ratios 1.1, 0.8, 1.3, 1.4, 1.5, 1.6. A Walsh average of two log-ratios is the
    # log of their geometric mean, so the Hodges–Lehmann ratio is the median of the 21
    # geometric means sqrt(r_i r_j), i <= j; with six pairs the 95 % interval runs from the
    # smallest to the largest of them (c = 0): 0.8 to 1.6.
    r = [1.1, 0.8, 1.3, 1.4, 1.5, 1.6]
    means = [math.sqrt(r[i] * r[j]) for i in range(6) for j in range(i, 6)]
    assert result.ratio == pytest.approx(np.median(means), rel=1e-12)
    assert (result.ratio_low, result.ratio_high) == pytest.approx((0.8, 1.6), rel=1e-12)
    assert result.a12_low <= result.a12 == stats.a12(x, y) <= result.a12_high


def test_compare_pairs_the_common_seeds_of_a_shorter_sample():
    # Replicate seeds are prefixes: a point that stopped earlier pairs on its own seeds.
    result = stats.compare([2, 3, 4], [1, 1, 1, 9, 9], [4, 5, 6], [4, 5, 6, 7, 8])
    assert result.paired and result.n == 3 and result.p == 2 / 8


def test_compare_falls_back_to_mann_whitney_on_different_seeds():
    result = stats.compare([1, 2, 3], [4, 5, 6], [0, 1, 2], [3, 4, 5])
    assert result.test == stats.UNPAIRED_TEST and not result.paired
    assert (result.statistic, result.p) == stats.mann_whitney([1, 2, 3], [4, 5, 6])
    # The median of the nine ratios x_i / y_j (the two-sample Hodges–Lehmann ratio): 2 / 5.
    assert result.ratio == pytest.approx(2 / 5, rel=1e-12)


def test_pairs_needed_follows_noethers_formula():
    # Differences all positive: p' = 1, so n = (1.96 + 0.8416)² / (3 · 0.25) ≈ 10.47.
    z = 1.959964 + 0.841621
    assert stats.pairs_needed([2, 3, 4], [1, 1, 1], paired=True) == pytest.approx(
        z**2 / 0.75, rel=1e-5
    )
    assert math.isinf(stats.pairs_needed([1, 2], [1, 2], paired=True))
    # Eleven positive pairs are enough for an effect this clear (n ≈ 10.5); three are not.
    few = stats.compare([2, 3, 4], [1, 1, 1], range(3), range(3))
    many = stats.compare(list(range(2, 13)), [1] * 11, range(11), range(11))
    assert few.underpowered and not many.underpowered


def test_a12_of_rows_matches_the_pairwise_count():
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 5, (6, 7)).astype(float), rng.integers(0, 5, (6, 4)).astype(float)
    assert stats.a12_rows(a, b) == pytest.approx(
        [stats.a12(x, y) for x, y in zip(a, b, strict=True)]
    )


def test_the_ratio_interval_leaves_1_out_exactly_when_the_test_is_significant():
    rng = np.random.default_rng(2)
    outcomes = set()
    for _ in range(40):
        worlds = rng.uniform(500, 2000, 12)
        x, y = worlds * rng.normal(1.0, 0.05, 12), worlds * rng.normal(1.04, 0.05, 12)
        result = stats.compare(x, y, range(12), range(12))
        assert result.ratio_low <= result.ratio <= result.ratio_high
        assert (result.p < stats.ALPHA) == (not result.ratio_low <= 1 <= result.ratio_high)
        outcomes.add(result.p < stats.ALPHA)
    assert outcomes == {True, False}  # both sides of the boundary were met


def test_pairs_hold_the_ratio_more_tightly_than_unpaired_samples():
    x = np.random.default_rng(2).normal(100, 10, 30)
    y = x * np.random.default_rng(3).normal(1.1, 0.05, 30)
    _, low, high = stats.ratio_effect(x, y, paired=True)
    _, unpaired_low, unpaired_high = stats.ratio_effect(x, y, paired=False)
    assert low < 1 / 1.1 < high
    assert high - low < 0.5 * (unpaired_high - unpaired_low)
    first = stats.a12_interval(x, y, paired=True)
    assert first == stats.a12_interval(x, y, paired=True)  # seeded
    assert first[0] < stats.a12(x, y) < first[1]


def test_a_paired_comparison_of_values_that_are_not_positive_ranks_differences():
    result = stats.compare([0, 2, 3, 5], [1, 0, 1, 1], range(4), range(4))
    assert not result.on_ratios and math.isnan(result.ratio)
    assert result.p == stats.wilcoxon_signed_rank([0, 2, 3, 5], [1, 0, 1, 1])[1]
