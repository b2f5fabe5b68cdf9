"""The signed-rank test held to a brute-force enumeration of every sign pattern, and the
Hodges–Lehmann intervals held to the tests they invert."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from experiments.analysis import ranks

#: Samples up to which the brute force enumerates every one of the 2^n sign patterns.
BRUTE_FORCE_LIMIT = 20


def subset_sums(values: np.ndarray) -> np.ndarray:
    """The sum of every subset of ``values`` (2^k of them), from the bits of 0 … 2^k − 1."""
    bits = (np.arange(2**values.size)[:, None] >> np.arange(values.size)) & 1
    return bits @ values


def brute_force_p(differences) -> float:
    """Two-sided p of the signed-rank test by enumerating all 2^n sign flips of the nonzero
    differences' midranks: the share of patterns whose positive-rank sum lies at least as
    far from its mean as the observed one. Midranks are multiples of ½, so every sum is
    exact in floating point. The sums of the two halves' subsets are added in an outer sum,
    which lists the 2^n patterns without a 2^n × n matrix."""
    d = np.asarray(differences, dtype=float)
    d = d[d != 0]
    midranks = stats.rankdata(np.abs(d))
    half = d.size // 2
    totals = np.add.outer(subset_sums(midranks[:half]), subset_sums(midranks[half:])).ravel()
    centre = midranks.sum() / 2
    observed = midranks[d > 0].sum()
    return float(np.mean(np.abs(totals - centre) >= abs(observed - centre)))


# Few distinct magnitudes and a zero: ties and dropped pairs in almost every sample.
tied_samples = st.lists(st.integers(-4, 4), min_size=1, max_size=BRUTE_FORCE_LIMIT).filter(
    lambda d: any(d)
)


@settings(max_examples=300, deadline=None)
@given(tied_samples)
def test_signed_rank_p_is_the_brute_force_p_on_tied_samples(differences):
    _, p, method = ranks.signed_rank(differences)
    assert method == "exact"
    assert abs(p - brute_force_p(differences)) <= 1e-12


@settings(max_examples=30, deadline=None)
@given(st.lists(st.sampled_from([-3, -2, -1, 1, 2, 3, 5, 8]), min_size=18, max_size=20))
def test_signed_rank_p_is_the_brute_force_p_at_the_largest_sizes(differences):
    assert abs(ranks.signed_rank(differences)[1] - brute_force_p(differences)) <= 1e-12


def test_signed_rank_hand_cases_with_ties():
    # Midranks 1, 2.5, 2.5, 4; T+ = 9 of 10, 4 from the mean 5. Patterns as far out: sums
    # 10 and 9 ({2.5, 2.5, 4}) above, 0 and 1 below: p = 4 / 16.
    assert ranks.signed_rank([-1, 2, 2, 3]) == (1.0, 0.25, "exact")
    # All tied and all positive: T+ = 3 · 2 = 6, only all-plus and all-minus as far: 2 / 8.
    assert ranks.signed_rank([5, 5, 5]) == (0.0, 0.25, "exact")
    # The zero is dropped before ranking: the same as [-1, 2, 2, 3].
    assert ranks.signed_rank([0, -1, 2, 0, 2, 3])[1] == 0.25
    # T+ at its mean: every pattern is as far, p = 1.
    assert ranks.signed_rank([1, -1, 2, -2])[1] == 1.0
    assert ranks.signed_rank([0, 0]) == (0.0, 1.0, "identical")
    assert all(math.isnan(v) for v in ranks.signed_rank([])[:2])


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(1, 10**6), min_size=1, max_size=40, unique=True), st.randoms())
def test_signed_rank_p_is_scipys_exact_p_without_ties(magnitudes, random):
    differences = [m if random.random() < 0.5 else -m for m in magnitudes]
    expected = stats.wilcoxon(differences, method="exact").pvalue
    assert abs(ranks.signed_rank(differences)[1] - expected) <= 1e-12


def test_above_the_exact_limit_the_normal_approximation_with_tie_correction():
    rng = np.random.default_rng(4)
    differences = rng.integers(-30, 31, ranks.EXACT_LIMIT + 60)  # ties and zeros
    assert np.count_nonzero(differences) > ranks.EXACT_LIMIT
    statistic, p, method = ranks.signed_rank(differences)
    expected = stats.wilcoxon(differences, method="approx")
    assert method == "normal"
    assert statistic == expected.statistic
    assert p == pytest.approx(expected.pvalue, rel=1e-9)


def test_the_null_distribution_sums_to_one_and_is_symmetric():
    null = ranks.sign_flip_null(ranks.doubled_midranks(np.array([1, 2, 2, 3, 3, 3, 7.0])))
    assert null.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_array_equal(null, null[::-1])


def test_critical_values_of_the_published_table():
    # Two-sided 0.05: no bound with 5 pairs, then 0, 2, 8 (10 pairs), 137 (30 pairs).
    assert [ranks.signed_rank_critical(n) for n in (5, 6, 8, 10, 30)] == [-1, 0, 3, 8, 137]
    # The normal approximation just above the limit follows on from the exact value.
    exact = ranks.signed_rank_critical(ranks.EXACT_LIMIT)
    above = ranks.signed_rank_critical(ranks.EXACT_LIMIT + 1)
    assert 0 < above - exact < 2 * (ranks.EXACT_LIMIT + 1)
    # Mann–Whitney, two-sided 0.05: U ≤ 5 for 5 against 7, ≤ 23 for 10 against 10.
    assert [ranks.rank_sum_critical(*nm) for nm in ((3, 3), (5, 7), (10, 10))] == [-1, 5, 23]


def test_hodges_lehmann_is_the_median_of_walsh_averages():
    # Walsh averages of 1, 2, 9: 1, 1.5, 2, 5, 5.5, 9.
    np.testing.assert_array_equal(ranks.walsh_averages(np.array([1, 2, 9])), [1, 1.5, 2, 5, 5.5, 9])
    assert ranks.hodges_lehmann([1, 2, 9]) == 3.5
    assert ranks.hodges_lehmann_interval([1, 2, 9, 4, 5]) == (-math.inf, math.inf)
    # Six pairs: c = 0, the interval is the smallest and largest Walsh average.
    assert ranks.hodges_lehmann_interval([1, 2, 3, 4, 5, 6]) == (1.0, 6.0)


def midpoints(values: np.ndarray) -> np.ndarray:
    """Points strictly between consecutive distinct values: shifts at which no difference
    is zero and no two tie."""
    distinct = np.unique(values)
    return (distinct[1:] + distinct[:-1]) / 2


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-(10**4), 10**4), min_size=6, max_size=18, unique=True))
def test_the_interval_is_every_shift_the_signed_rank_test_keeps(values):
    d = np.asarray(values, dtype=float) / 100
    low, high = ranks.hodges_lehmann_interval(d)
    assert low <= ranks.hodges_lehmann(d) <= high
    for theta in midpoints(ranks.walsh_averages(d)):
        significant = ranks.signed_rank(d - theta)[1] < 0.05
        assert significant == (not low <= theta <= high)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.integers(0, 10**4), min_size=4, max_size=9, unique=True),
    st.lists(st.integers(0, 10**4), min_size=4, max_size=9, unique=True),
)
def test_the_shift_interval_is_every_shift_the_rank_sum_test_keeps(xs, ys):
    x, y = np.asarray(xs, dtype=float) + 0.25, np.asarray(ys, dtype=float)  # never x = y
    low, high = ranks.shift_interval(x, y)
    assert low <= ranks.shift(x, y) <= high
    for theta in midpoints(np.subtract.outer(x, y).ravel()):
        p = stats.mannwhitneyu(x - theta, y, method="exact").pvalue
        assert (p < 0.05) == (not low <= theta <= high)


def test_the_rank_sum_null_counts_every_subset():
    # 3 of 6 ranks: U = rank sum − 6, each of the C(6, 3) = 20 subsets once.
    counts = np.zeros(10)
    for chosen in itertools.combinations(range(1, 7), 3):
        counts[sum(chosen) - 6] += 1
    np.testing.assert_allclose(ranks._rank_sum_null(3, 3), counts / 20, atol=1e-15)
