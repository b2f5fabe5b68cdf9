"""Summary statistics and comparisons of per-episode figures.

Truncated episodes stay in: their ``steps`` is ``max_cycles``, a lower bound of their
true time that is still at least every completed episode's, so ranks — the median,
quartiles, Mann–Whitney U and A12 — stay exact whenever fewer than half of a sample is
truncated, and ``completion_rate`` says how many were.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

# scipy 1.15 renamed bootstrap's random_state to rng.
_BOOTSTRAP_RNG = "rng" if "rng" in inspect.signature(stats.bootstrap).parameters else "random_state"

#: Seed of the bootstrap resampling: the same data give the same intervals everywhere.
BOOTSTRAP_SEED = 20_260_101


@dataclass(frozen=True)
class Summary:
    """Location and spread of one figure over a configuration's episodes."""

    n: int
    median: float
    q1: float
    q3: float
    mean: float
    ci_low: float
    ci_high: float

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1


def summarise(
    values: Sequence[float],
    *,
    confidence: float = 0.95,
    n_resamples: int = 2000,
    seed: int = BOOTSTRAP_SEED,
) -> Summary:
    """Median, quartiles, mean and a bootstrap CI of the mean (BCa, seeded).

    A single value or a constant sample has a CI of zero width at its value; an empty
    one is all NaN.
    """
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return Summary(0, *(float("nan"),) * 6)
    q1, median, q3 = np.percentile(x, [25, 50, 75])
    mean = float(x.mean())
    if x.size == 1 or np.all(x == x[0]):
        low = high = mean
    else:
        result = stats.bootstrap(
            (x,),
            np.mean,
            confidence_level=confidence,
            n_resamples=n_resamples,
            method="BCa",
            **{_BOOTSTRAP_RNG: np.random.default_rng(seed)},
        )
        low, high = result.confidence_interval
    return Summary(int(x.size), float(median), float(q1), float(q3), mean, float(low), float(high))


def a12(x: Sequence[float], y: Sequence[float]) -> float:
    """Vargha–Delaney A12: P(X > Y) + ½ P(X = Y) for a random pair.

    0.5 means no difference; for ``steps`` (lower is better) A12 < 0.5 says ``x`` is
    faster than ``y``. Conventional magnitudes: |A12 − 0.5| ≥ 0.06 small, 0.14 medium,
    0.21 large.
    """
    a = np.asarray(x, dtype=float)[:, None]
    b = np.asarray(y, dtype=float)[None, :]
    if a.size == 0 or b.size == 0:
        return float("nan")
    return float(((a > b).sum() + 0.5 * (a == b).sum()) / (a.size * b.size))


def effect_magnitude(value: float) -> str:
    """Vargha and Delaney's words for an A12: negligible, small, medium, large."""
    distance = abs(value - 0.5)
    if np.isnan(distance):
        return "n/a"
    for bound, word in ((0.21, "large"), (0.14, "medium"), (0.06, "small")):
        if distance >= bound:
            return word
    return "negligible"


def mann_whitney(x: Sequence[float], y: Sequence[float]) -> tuple[float, float]:
    """Two-sided Mann–Whitney U test: ``(U of x, p-value)``; NaN when it cannot be computed
    (an empty sample, or two samples of one identical value)."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size == 0 or b.size == 0 or np.all(np.concatenate([a, b]) == a[0]):
        return float("nan"), float("nan")
    result = stats.mannwhitneyu(a, b, alternative="two-sided")
    return float(result.statistic), float(result.pvalue)


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm–Bonferroni adjusted p-values, in the input order; NaNs are left out of the
    family and stay NaN."""
    p = np.asarray(pvalues, dtype=float)
    adjusted = np.full(p.shape, np.nan)
    valid = np.flatnonzero(~np.isnan(p))
    m = valid.size
    order = valid[np.argsort(p[valid], kind="stable")]
    running = 0.0
    for rank, index in enumerate(order):
        running = max(running, (m - rank) * p[index])
        adjusted[index] = min(1.0, running)
    return adjusted.tolist()


def completion_rate(completed: Sequence[bool]) -> float:
    """Share of episodes that delivered every target; truncated ones count as failures."""
    flags = np.asarray(completed, dtype=bool)
    return float(flags.mean()) if flags.size else float("nan")
