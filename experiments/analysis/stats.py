"""Summary statistics and comparisons of per-episode figures.

Truncated episodes stay in: their ``steps`` is ``max_cycles``, a lower bound of their
true time that is still at least every completed episode's, so ranks — the median,
quartiles, the signed-rank and rank-sum tests and A12 — stay exact whenever fewer than
half of a sample is truncated, and ``completion_rate`` says how many were.

Two configurations run on the same replicate seeds face the same worlds, so they are
compared seed by seed (:func:`compare` pairs them): the Wilcoxon signed-rank test of the
per-seed log-ratios, exact given their midranks (:mod:`experiments.analysis.ranks`), and
as the effect the Hodges–Lehmann ratio with the interval that test inverts. Only samples
on different seeds fall back to the unpaired Mann–Whitney U test, with the two-sample
Hodges–Lehmann ratio and its rank-sum interval.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from experiments.analysis import ranks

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


#: Significance level and power of the "is n enough to detect this effect" check.
ALPHA = 0.05
POWER = 0.8


def wilcoxon_signed_rank(x: Sequence[float], y: Sequence[float]) -> tuple[float, float, str]:
    """Two-sided Wilcoxon signed-rank test of the differences ``x[i] − y[i]``
    (:func:`experiments.analysis.ranks.signed_rank`): zero differences dropped, midranks for
    tied ones, the p exact given those midranks up to
    :data:`~experiments.analysis.ranks.EXACT_LIMIT` nonzero pairs, the tie-corrected normal
    approximation above.

    Returns:
        ``(W, p, method)``: the smaller of the two signed-rank sums, the p-value and
        ``"exact"`` or ``"normal"``. Pairs that never differ give ``(0, 1, "identical")``:
        no test can tell them apart. No pair gives NaNs.
    """
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples of {a.size} and {b.size} values")
    return ranks.signed_rank(a - b)


def paired_differences(x: Sequence[float], y: Sequence[float]) -> tuple[np.ndarray, bool]:
    """What a paired comparison tests: ``(log(x[i] / y[i]), True)`` when every value is
    positive (times compare as ratios: a world twice as hard doubles both), else
    ``(x[i] − y[i], False)``."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size and np.all(a > 0) and np.all(b > 0):
        return np.log(a) - np.log(b), True
    return a - b, False


def ratio_effect(
    x: Sequence[float], y: Sequence[float], *, paired: bool, confidence: float = 0.95
) -> tuple[float, float, float]:
    """``(ratio, low, high)``: the effect of ``x`` against ``y`` as a ratio, with its
    distribution-free interval — the one the rank test inverts, so that the interval
    leaves 1 out when the test is significant (exactly so for pairs without ties; unpaired,
    the interval comes from the exact rank-sum null where :func:`mann_whitney`'s p may be
    scipy's normal approximation).

    Paired: the Hodges–Lehmann estimate of the per-pair log-ratios ``log(x[i] / y[i])``
    (the median of their Walsh averages) and its signed-rank interval, back-transformed.
    Unpaired: the two-sample Hodges–Lehmann shift of the log values (the median of every
    ``log x_i − log y_j``) and its Mann–Whitney interval, back-transformed. NaN where a
    value is not positive (no ratio), or a sample is empty.
    """
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size == 0 or b.size == 0 or np.any(a <= 0) or np.any(b <= 0):
        return float("nan"), float("nan"), float("nan")
    if paired:
        d = np.log(a) - np.log(b)
        centre, (low, high) = ranks.hodges_lehmann(d), ranks.hodges_lehmann_interval(d, confidence)
    else:
        la, lb = np.log(a), np.log(b)
        centre, (low, high) = ranks.shift(la, lb), ranks.shift_interval(la, lb, confidence)
    return float(np.exp(centre)), float(np.exp(low)), float(np.exp(high))


def _resamples(
    a: np.ndarray, b: np.ndarray, *, paired: bool, n_resamples: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Seeded bootstrap resamples of two samples, ``(n_resamples, size)`` each: the same
    indices for both when paired (pairs stay together), independent ones otherwise."""
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, a.size, size=(n_resamples, a.size))
    other = rows if paired else rng.integers(0, b.size, size=(n_resamples, b.size))
    return a[rows], b[other]


def _percentile_ci(values: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
    tail = 50 * (1 - confidence)
    with np.errstate(invalid="ignore"):
        low, high = np.nanpercentile(values, [tail, 100 - tail])
    return float(low), float(high)


def a12_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`a12` of each row pair of two ``(k, n)`` and ``(k, m)`` arrays, from the rank
    sum of the first sample among both (ties share their mean rank)."""
    n, m = a.shape[1], b.shape[1]
    ranked = stats.rankdata(np.concatenate([a, b], axis=1), axis=1)
    return (ranked[:, :n].sum(axis=1) - n * (n + 1) / 2) / (n * m)


def a12_interval(x: Sequence[float], y: Sequence[float], *, paired: bool) -> tuple[float, float]:
    """Percentile bootstrap 95 % interval of :func:`a12`, resampling pairs when ``paired``."""
    return _interval(x, y, a12, a12_rows, paired)


def _interval(
    x: Sequence[float],
    y: Sequence[float],
    point: Callable[[np.ndarray, np.ndarray], float],
    rows: Callable[[np.ndarray, np.ndarray], np.ndarray],
    paired: bool,
    n_resamples: int = 2000,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """The bootstrap interval of a two-sample statistic: ``point`` of the samples, ``rows``
    of every resample at once; the point itself for fewer than two values."""
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan")
    if min(a.size, b.size) < 2:
        value = point(a, b)
        return value, value
    ra, rb = _resamples(a, b, paired=paired, n_resamples=n_resamples, seed=seed)
    return _percentile_ci(rows(ra, rb))


def pairs_needed(x: Sequence[float], y: Sequence[float], *, paired: bool) -> float:
    """Pairs (or episodes per sample, unpaired) a two-sided test at :data:`ALPHA` needs to
    detect the effect the samples show with :data:`POWER`, by Noether's formulas.

    Paired: ``n = (z_α/2 + z_β)² / (3 (p' − ½)²)`` with ``p' = P(D_i + D_j > 0)``, estimated
    from the Walsh averages of the :func:`paired_differences` (the signed-rank test's own
    effect).
    Unpaired: ``n = (z_α/2 + z_β)² / (6 (A12 − ½)²)`` per sample. Infinite for no effect.
    """
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan")
    z = stats.norm.ppf(1 - ALPHA / 2) + stats.norm.ppf(POWER)
    if paired:
        d, _ = paired_differences(a, b)
        walsh = ranks.walsh_averages(d)
        effect = float(np.mean(walsh > 0) + 0.5 * np.mean(walsh == 0)) - 0.5
        scale = 3.0
    else:
        effect = a12(a, b) - 0.5
        scale = 6.0
    return float("inf") if effect == 0 else float(z**2 / (scale * effect**2))


@dataclass(frozen=True)
class Comparison:
    """One configuration against its baseline on one figure.

    Attributes:
        test: ``"Wilcoxon signed-rank"`` (seed-matched pairs) or ``"Mann–Whitney U"``.
        method: How the p-value was computed (``exact``, ``normal``, ``identical``, …).
        n: Pairs compared (paired), or the smaller sample's size (unpaired).
        statistic: W (paired) or U of ``x`` (unpaired).
        p: Two-sided p-value.
        ratio: The Hodges–Lehmann ratio x/y (:func:`ratio_effect`): of the per-seed
            log-ratios (paired), of the log values (unpaired); NaN without a ratio (a value
            that is not positive).
        ratio_low, ratio_high: Its distribution-free 95 % CI, the one the test inverts.
        a12, a12_low, a12_high: Vargha–Delaney A12 of x over y with its bootstrap 95 % CI.
        n_needed: Pairs (or episodes per sample) needed to detect the effect shown with
            80 % power at α = 0.05 (:func:`pairs_needed`).
        on_ratios: Whether a paired test ranked per-seed log-ratios (every value positive)
            rather than differences (:func:`paired_differences`); True unpaired, where the
            ranks of the values and of their logs are the same.
    """

    test: str
    method: str
    n: int
    statistic: float
    p: float
    ratio: float
    ratio_low: float
    ratio_high: float
    a12: float
    a12_low: float
    a12_high: float
    n_needed: float
    on_ratios: bool = True

    @property
    def paired(self) -> bool:
        return self.test == PAIRED_TEST

    @property
    def underpowered(self) -> bool:
        """Too few pairs (or episodes) to detect an effect as large as the one shown (an
        effect of exactly nothing needs no test)."""
        return bool(np.isfinite(self.n_needed) and self.n < self.n_needed)


PAIRED_TEST = "Wilcoxon signed-rank"
UNPAIRED_TEST = "Mann–Whitney U"


def compare(
    x: Sequence[float],
    y: Sequence[float],
    seeds_x: Sequence[int] | None = None,
    seeds_y: Sequence[int] | None = None,
) -> Comparison:
    """``x`` against ``y``, paired on seeds wherever the design allows.

    When the seeds of one sample are all among the other's (every point of a study, and
    points that stopped after different numbers of replicates, since replicate ``i`` has
    the same seed everywhere), the values are matched seed by seed on the common seeds
    and their :func:`paired_differences` (log-ratios of positive values) compared with the
    signed-rank test; otherwise with :func:`mann_whitney`. The effect is
    :func:`ratio_effect`, whose interval is the test's own.
    """
    a, b = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if seeds_x is not None and seeds_y is not None:
        by_seed_x = dict(zip(map(int, seeds_x), a, strict=True))
        by_seed_y = dict(zip(map(int, seeds_y), b, strict=True))
        common = [s for s in by_seed_x if s in by_seed_y]
        if common and len(common) == min(len(by_seed_x), len(by_seed_y)):
            pa = np.array([by_seed_x[s] for s in common])
            pb = np.array([by_seed_y[s] for s in common])
            return _paired(pa, pb)
    return _unpaired(a, b)


def _paired(a: np.ndarray, b: np.ndarray) -> Comparison:
    differences, on_ratios = paired_differences(a, b)
    statistic, p, method = ranks.signed_rank(differences)
    ratio, low, high = ratio_effect(a, b, paired=True)
    a_low, a_high = a12_interval(a, b, paired=True)
    needed = pairs_needed(a, b, paired=True)
    return Comparison(
        PAIRED_TEST, method, int(a.size), statistic, p, ratio, low, high,
        a12(a, b), a_low, a_high, needed, on_ratios,
    )  # fmt: skip


def _unpaired(a: np.ndarray, b: np.ndarray) -> Comparison:
    statistic, p = mann_whitney(a, b)
    ratio, low, high = ratio_effect(a, b, paired=False)
    a_low, a_high = a12_interval(a, b, paired=False)
    needed = pairs_needed(a, b, paired=False)
    # scipy's own choice: exact when a sample has fewer than 8 values and nothing ties.
    tied = np.unique(np.concatenate([a, b])).size < a.size + b.size
    method = "exact" if min(a.size, b.size) < 8 and not tied else "normal"
    return Comparison(
        UNPAIRED_TEST, method, int(min(a.size, b.size)), statistic, p, ratio, low, high,
        a12(a, b), a_low, a_high, needed,
    )  # fmt: skip
