"""Rank tests computed from their exact null distributions, and the effects that go with them.

**The signed-rank test.** Of paired differences ``d``, zeros are dropped (Wilcoxon's
convention) and the rest ranked by ``|d|``, tied magnitudes sharing their mean rank
(midranks). Under the null hypothesis — the differences are symmetric about 0 — every one
of the ``2^n`` assignments of signs to those ranks is equally likely, *given the ranks
observed*: that conditional distribution of ``T+`` (the sum of the ranks of positive
differences) is the exact null, ties included. Midranks are multiples of ½, so doubled
they are integers and the distribution is found by dynamic programming over integer sums
(:func:`sign_flip_null`) in ``O(n · Σ ranks)`` steps. The two-sided p is the probability
of a ``T+`` at least as far from its mean ``Σ ranks / 2`` as the one observed. Above
:data:`EXACT_LIMIT` nonzero differences, the normal approximation with the tie correction
of its variance stands in (no continuity correction).

**The effect that goes with it.** The Hodges–Lehmann estimate of the differences' centre is
the median of their Walsh averages ``(d_i + d_j) / 2, i ≤ j``; its interval is the set of
shifts θ the signed-rank test of ``d − θ`` would not reject, which are the Walsh averages'
order statistics at the test's critical values (:func:`hodges_lehmann_interval`).

**The rank-sum test's effect.** For two unpaired samples the Hodges–Lehmann shift is the
median of every difference ``x_i − y_j``, and its interval the order statistics of those
differences at the Mann–Whitney critical values (:func:`shift_interval`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from scipy import stats

#: Nonzero differences up to which the signed-rank null is computed exactly: at 400 the
#: distribution has 160,401 doubled sums and takes some 0.1 s; there the normal
#: approximation is already within about 1e-3 of it.
EXACT_LIMIT = 400
#: Samples of up to this many values together get the exact Mann–Whitney null.
EXACT_RANK_SUM_LIMIT = 200


def sign_flip_null(weights: Sequence[int] | np.ndarray) -> np.ndarray:
    """The distribution of the sum of a random subset of ``weights``, each weight in or out
    with probability ½: ``P[s]`` for ``s = 0 … Σ weights``.

    Args:
        weights: Non-negative integers (doubled midranks, or the ranks ``1 … n``).
    """
    weights = np.sort(np.asarray(weights, dtype=np.int64))
    total = int(weights.sum())
    probability = np.zeros(total + 1)
    probability[0] = 1.0
    reach = 0
    for weight in weights:
        before = probability[: reach + 1].copy()
        probability[: reach + 1] *= 0.5
        probability[weight : weight + reach + 1] += 0.5 * before
        reach += int(weight)
    return probability


def doubled_midranks(magnitudes: np.ndarray) -> np.ndarray:
    """Twice the midranks of ``magnitudes``: integers, ties sharing the mean of their ranks."""
    return np.rint(2 * stats.rankdata(magnitudes)).astype(np.int64)


def signed_rank(differences: Sequence[float]) -> tuple[float, float, str]:
    """Two-sided signed-rank test of ``differences`` against a centre of 0.

    Returns:
        ``(W, p, method)``: ``W`` is the smaller of the two signed-rank sums (midranks),
        ``p`` the two-sided p-value, ``method`` ``"exact"`` (conditional on the midranks,
        up to :data:`EXACT_LIMIT` nonzero differences) or ``"normal"`` (tie-corrected).
        No nonzero difference gives ``(0, 1, "identical")``; no difference, NaNs.
    """
    d = np.asarray(differences, dtype=float)
    if d.size == 0:
        return float("nan"), float("nan"), "none"
    d = d[d != 0]
    if d.size == 0:
        return 0.0, 1.0, "identical"
    doubled = doubled_midranks(np.abs(d))
    total = int(doubled.sum())
    positive = int(doubled[d > 0].sum())
    statistic = min(positive, total - positive) / 2
    if d.size <= EXACT_LIMIT:
        null = sign_flip_null(doubled)
        sums = np.arange(total + 1)
        # |2 s − total| ≥ |2 t − total|: every quantity an integer, no rounding in the test.
        extreme = np.abs(2 * sums - total) >= abs(2 * positive - total)
        return statistic, min(1.0, float(null[extreme].sum())), "exact"
    _, counts = np.unique(doubled, return_counts=True)
    n = d.size
    variance = n * (n + 1) * (2 * n + 1) / 24 - float(np.sum(counts**3 - counts)) / 48
    z = (positive / 2 - n * (n + 1) / 4) / math.sqrt(variance)
    return statistic, min(1.0, float(2 * stats.norm.sf(abs(z)))), "normal"


@lru_cache(maxsize=64)
def _untied_null(n: int) -> np.ndarray:
    return sign_flip_null(np.arange(1, n + 1))


def signed_rank_critical(n: int, confidence: float = 0.95) -> int:
    """The largest ``c`` with ``P(T+ ≤ c) < (1 − confidence) / 2`` under the untied null of
    ``n`` differences: a two-sided p below ``1 − confidence`` exactly when ``T+ ≤ c`` or
    ``T+ ≥ M − c`` (exact up to :data:`EXACT_LIMIT`, normal above); −1 when even
    ``T+ = 0`` is likelier than that (too few differences for any bound)."""
    tail = (1 - confidence) / 2
    if n <= EXACT_LIMIT:
        return int(np.searchsorted(np.cumsum(_untied_null(n)), tail, side="left")) - 1
    mean, sd = n * (n + 1) / 4, math.sqrt(n * (n + 1) * (2 * n + 1) / 24)
    return _normal_critical(mean, sd, tail)


def walsh_averages(differences: np.ndarray) -> np.ndarray:
    """Every ``(d_i + d_j) / 2`` for ``i ≤ j``, sorted: ``n (n + 1) / 2`` values."""
    d = np.asarray(differences, dtype=float)
    rows, columns = np.triu_indices(d.size)
    return np.sort((d[rows] + d[columns]) / 2)


def hodges_lehmann(differences: Sequence[float]) -> float:
    """The median of the Walsh averages of ``differences``: the centre the signed-rank test
    is a test of (NaN for no difference)."""
    d = np.asarray(differences, dtype=float)
    return float(np.median(walsh_averages(d))) if d.size else float("nan")


def hodges_lehmann_interval(
    differences: Sequence[float], confidence: float = 0.95
) -> tuple[float, float]:
    """The distribution-free interval of :func:`hodges_lehmann`: the Walsh averages of rank
    ``c + 1`` and ``M − c`` (of ``M = n (n + 1) / 2``), ``c`` from
    :func:`signed_rank_critical`, i.e. every shift θ at which the signed-rank test of
    ``d − θ`` is not significant.

    Every pair counts, zero differences included (at any θ but 0 they are not zero), and
    the critical value is that of ``n`` untied ranks: the null at every θ where no two
    ``|d − θ|`` tie. Its coverage is exact for continuous data; tied differences tie Walsh
    averages, and the closed interval keeps a tie at its bound in. ``(−inf, inf)`` when
    ``n`` is too small for any bound at this confidence (five pairs or fewer at 95 %).
    """
    d = np.asarray(differences, dtype=float)
    if d.size == 0:
        return float("nan"), float("nan")
    c = signed_rank_critical(d.size, confidence)
    if c < 0:
        return -math.inf, math.inf
    walsh = walsh_averages(d)
    return float(walsh[c]), float(walsh[walsh.size - 1 - c])


@lru_cache(maxsize=64)
def _rank_sum_null(n: int, m: int) -> np.ndarray:
    """``P[u]`` of the Mann–Whitney U of a sample of ``n`` against one of ``m``, untied:
    the share of the ``C(n + m, n)`` rank subsets whose rank sum is ``u + n (n + 1) / 2``."""
    # ways[k, s]: subsets of k of the ranks seen so far with U-sum s (rank − position).
    ways = np.zeros((n + 1, n * m + 1))
    ways[0, 0] = 1.0
    for item in range(n + m):
        for k in range(min(n, item + 1), 0, -1):
            shift = item - (k - 1)  # the item's rank less its place among the chosen
            if shift <= n * m:
                ways[k, shift:] += ways[k - 1, : n * m + 1 - shift]
    return ways[n] / math.comb(n + m, n)


def rank_sum_critical(n: int, m: int, confidence: float = 0.95) -> int:
    """The largest ``c`` with ``P(U ≤ c) < (1 − confidence) / 2`` under the untied null
    (exact up to :data:`EXACT_RANK_SUM_LIMIT` values together, normal above); −1 when no
    bound is possible."""
    tail = (1 - confidence) / 2
    if n + m <= EXACT_RANK_SUM_LIMIT:
        return int(np.searchsorted(np.cumsum(_rank_sum_null(n, m)), tail, side="left")) - 1
    mean, sd = n * m / 2, math.sqrt(n * m * (n + m + 1) / 12)
    return _normal_critical(mean, sd, tail)


def _normal_critical(mean: float, sd: float, tail: float) -> int:
    """The largest integer ``c`` whose normal tail ``Φ((c − mean) / sd)`` is below ``tail``
    (no continuity correction, as in the tests' normal approximation)."""
    return max(-1, math.ceil(mean + stats.norm.ppf(tail) * sd) - 1)


def shift(x: Sequence[float], y: Sequence[float]) -> float:
    """The two-sample Hodges–Lehmann shift: the median of every ``x_i − y_j``."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan")
    return float(np.median(np.subtract.outer(a, b)))


def shift_interval(
    x: Sequence[float], y: Sequence[float], confidence: float = 0.95
) -> tuple[float, float]:
    """The distribution-free interval of :func:`shift`: the differences ``x_i − y_j`` of
    rank ``c + 1`` and ``n m − c``, ``c`` from :func:`rank_sum_critical` — every shift θ
    at which the Mann–Whitney test of ``x − θ`` against ``y`` is not significant (the
    untied null; ties as in :func:`hodges_lehmann_interval`)."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan")
    c = rank_sum_critical(a.size, b.size, confidence)
    if c < 0:
        return -math.inf, math.inf
    differences = np.sort(np.subtract.outer(a, b).ravel())
    return float(differences[c]), float(differences[differences.size - 1 - c])
