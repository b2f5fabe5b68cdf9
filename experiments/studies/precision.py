"""Replicates chosen by precision: add seeds to a point until its median is known well enough.

A study whose ``replicates`` is ``{ precision = 0.05, min = 10, max = 200, batch = 10 }``
runs ``min`` seeds of every point, then, round after round, ``batch`` more seeds of each
point whose bootstrap 95 % CI of the median (of the study's metric) reaches further than
± ``precision`` · median from it, until every point is within its precision or has ``max``
seeds. Each point's seeds are the study's replicate seeds ``0 … k-1``, so points that
stop at different counts still share their first seeds and stay paired. The rule reads
only stored results, so a run that is interrupted takes the same decisions again when it
is restarted and continues where it stopped.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from experiments.analysis.stats import BOOTSTRAP_SEED
from experiments.studies.spec import Precision, Study


@dataclass(frozen=True)
class PointPrecision:
    """Where one point of a precision study stands.

    Attributes:
        label: The point.
        seeds: Episodes it has.
        median: Median of the metric over them.
        ci_low, ci_high: Bootstrap 95 % CI of that median.
        reached: The CI lies within ± precision of the median.
    """

    label: str
    seeds: int
    median: float
    ci_low: float
    ci_high: float
    reached: bool

    @property
    def half_width(self) -> float:
        """The CI's larger distance from the median, as a fraction of the median."""
        return max(self.median - self.ci_low, self.ci_high - self.median) / abs(self.median)


def median_interval(
    values: Sequence[float], *, n_resamples: int = 2000, seed: int = BOOTSTRAP_SEED
) -> tuple[float, float, float]:
    """``(median, low, high)``: the median and its seeded percentile bootstrap 95 % CI."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return (float("nan"),) * 3
    median = float(np.median(x))
    if x.size == 1:
        return median, median, median
    rng = np.random.default_rng(seed)
    resampled = np.median(x[rng.integers(0, x.size, size=(n_resamples, x.size))], axis=1)
    low, high = np.percentile(resampled, [2.5, 97.5])
    return median, float(low), float(high)


def point_precision(label: str, values: Sequence[float], rule: Precision) -> PointPrecision:
    """Whether the median of ``values`` is known within the rule's precision."""
    median, low, high = median_interval(values)
    reached = bool(
        len(values) > 1 and max(median - low, high - median) <= rule.precision * abs(median)
    )
    return PointPrecision(label, len(values), median, low, high, reached)


def next_counts(
    counts: Mapping[str, int], status: Mapping[str, PointPrecision], rule: Precision
) -> dict[str, int]:
    """Seeds of each point for the next round: ``batch`` more for a point that is neither
    within its precision nor at ``max``."""
    return {
        label: count if status[label].reached else min(rule.max, count + rule.batch)
        for label, count in counts.items()
    }


def precision_status(study: Study, episodes: Any) -> list[PointPrecision]:
    """Every point's standing under the study's rule, from a frame of its stored episodes."""
    assert study.precision is not None
    rows = []
    for point in study.points:
        values = (
            episodes.loc[episodes["label"] == point.label, study.metric].to_numpy(dtype=float)
            if not episodes.empty
            else np.array([])
        )
        rows.append(point_precision(point.label, values, study.precision))
    return rows


def replicate_until_precise(
    study: Study,
    run_round: Callable[[Study], Any],
    values_of: Callable[[Study], Mapping[str, Sequence[float]]],
) -> tuple[Study, list[Any]]:
    """Run rounds of the precision rule until no point needs more seeds.

    Args:
        study: A study with a precision rule.
        run_round: Runs the episodes of a study (one round's view of it) and returns a
            summary; a summary with ``failures``, ``interrupted`` or ``stopped`` ends the
            rounds.
        values_of: The stored metric values of each point of a round's view.

    Returns:
        The last round's view of the study (its ``progress`` says where each point
        stopped) and every round's summary.
    """
    rule = study.precision
    assert rule is not None
    counts = {point.label: min(rule.min, rule.max) for point in study.points}
    summaries = []
    while True:
        view = dataclasses.replace(study, progress=dict(counts))
        summary = run_round(view)
        summaries.append(summary)
        if any(getattr(summary, name, None) for name in ("failures", "interrupted", "stopped")):
            return view, summaries
        values = values_of(view)
        status = {label: point_precision(label, values[label], rule) for label in counts}
        following = next_counts(counts, status, rule)
        if following == counts:
            return view, summaries
        counts = following


def run_replicated(study: Study, store: Any, **options: Any) -> tuple[Study, Any]:
    """Run a study's episodes: all of them, or round by round under its precision rule.

    Args:
        study: The study.
        store: The :class:`~experiments.studies.store.ResultStore` the episodes go to.
        **options: Passed to :func:`experiments.studies.execute.run_study`.

    Returns:
        The study as run (under a precision rule, its last round's view) and one
        :class:`~experiments.studies.execute.RunSummary` for the whole run.
    """
    from experiments.studies.execute import RunSummary, run_study

    if study.precision is None:
        return study, run_study(study, store, **options)

    def values_of(view: Study) -> dict[str, list[float]]:
        trials = view.trials()
        records = store.records(trial.key for trial in trials)
        values: dict[str, list[float]] = {point.label: [] for point in view.points}
        for trial in trials:
            if trial.key in records:
                values[trial.label].append(records[trial.key].metrics()[view.metric])
        return values

    view, summaries = replicate_until_precise(
        study, lambda view: run_study(view, store, **options), values_of
    )
    ran = sum(summary.ran for summary in summaries)
    by_others = sum(summary.by_others for summary in summaries)
    total = summaries[-1].total
    merged = RunSummary(
        total=total,
        skipped=total - ran - by_others - summaries[-1].missing,
        ran=ran,
        by_others=by_others,
        failures=[failure for summary in summaries for failure in summary.failures],
        interrupted=any(summary.interrupted for summary in summaries),
        stopped=next((summary.stopped for summary in summaries if summary.stopped), ""),
    )
    return view, merged


def replication_text(study: Study) -> str:
    """How many seeds a study runs: ``"10"``, or ``"10–200 (±5 % precision)"``."""
    rule = study.precision
    if rule is None:
        return str(study.replicates)
    return f"{rule.min}–{rule.max} (until ±{rule.precision:.0%} precision)"
