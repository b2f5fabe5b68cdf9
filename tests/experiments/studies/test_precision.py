"""Replicates chosen by precision: the stopping rule on synthetic metrics, the spec's table,
and a real study that stops, reports where, and resumes without re-running."""

import numpy as np
import pytest
from experiment_helpers import TINY_WORLD

from experiments.analysis.tables import load
from experiments.studies import precision
from experiments.studies.spec import Precision, build_study
from experiments.studies.store import ResultStore

RULE = Precision(precision=0.05, min=10, max=200, batch=10)


def synthetic(sd: float, size: int = 200, seed: int = 0) -> np.ndarray:
    """A metric of median 1000 and the given spread, one value per replicate seed."""
    return 1000.0 + sd * np.random.default_rng(seed).standard_normal(size)


def run_rounds(values: dict[str, np.ndarray], rule: Precision = RULE):
    """Drive the rule with synthetic values: round k reads each point's first n values."""
    study = build_study(
        {"name": "synthetic", "replicates": rule.__dict__, "world": {"width": 10, "height": 10,
         "n_type_a": 1, "n_type_b": 0, "n_obstacles": 0, "goal_length": 2},
         "team": "random", "grid": {"n_robots": list(range(1, len(values) + 1))}}
    )  # fmt: skip
    labels = [point.label for point in study.points]
    by_label = dict(zip(labels, values.values(), strict=True))
    rounds = []

    def run_round(view):
        rounds.append({label: view.replicates_of(label) for label in labels})
        return None

    def values_of(view):
        return {label: by_label[label][: view.replicates_of(label)] for label in labels}

    view, _ = precision.replicate_until_precise(study, run_round, values_of)
    return {label: view.replicates_of(label) for label in labels}, rounds, by_label


def test_the_rule_stops_each_point_where_its_spread_allows():
    # Normal values: the median's CI half-width is about 1.96 · 1.2533 · sd / √n, so a spread
    # of 40 needs n ≈ (1.96 · 1.2533 · 40 / 50)² ≈ 3.9: the first batch; a spread of 200
    # needs ≈ 96; a spread of 2000 would need ≈ 9700 and stops at max.
    counts, rounds, values = run_rounds(
        {"tight": synthetic(40.0), "loose": synthetic(200.0, seed=1), "wild": synthetic(2000.0)}
    )
    tight, loose, wild = counts.values()
    assert tight == 10
    assert 70 <= loose <= 130 and loose % 10 == 0
    assert wild == 200
    # The stopping point is the first count, in steps of a batch, whose CI is within ±5 %.
    loose_label = list(counts)[1]
    for n in range(10, loose, 10):
        assert not precision.point_precision("p", values[loose_label][:n], RULE).reached
    assert precision.point_precision("p", values[loose_label][:loose], RULE).reached
    assert not precision.point_precision("p", values[list(counts)[2]], RULE).reached
    # Rounds add a batch only to the points still open.
    assert rounds[0] == dict.fromkeys(counts, 10)
    assert rounds[1] == dict(zip(counts, (10, 20, 20), strict=True))
    assert len(rounds) == 20  # 10, 20, …, 200 for the wild point


def test_next_counts_by_hand():
    rule = Precision(precision=0.1, min=2, max=5, batch=2)
    reached = precision.PointPrecision("a", 2, 10.0, 9.5, 10.5, True)
    open_ = precision.PointPrecision("b", 4, 10.0, 5.0, 15.0, False)
    assert precision.next_counts({"a": 2, "b": 4}, {"a": reached, "b": open_}, rule) == {
        "a": 2,
        "b": 5,  # capped at max
    }


def test_median_interval_is_seeded_and_brackets_the_median():
    x = synthetic(100.0, size=50)
    first, second = precision.median_interval(x), precision.median_interval(x)
    assert first == second
    median, low, high = first
    assert median == np.median(x) and low < median < high


def test_a_replicates_table_is_validated_and_an_int_still_works():
    base = {"name": "s", "world": {"n_robots": 1}, "team": "random"}
    fixed = build_study(base | {"replicates": 7})
    assert fixed.precision is None and len(fixed.trials()) == 7
    rule = build_study(base | {"replicates": {"precision": 0.05, "min": 4, "max": 40}})
    assert rule.precision == Precision(0.05, 4, 40, 10) and rule.replicates == 40
    assert len(rule.trials()) == 4  # the first round
    with pytest.raises(ValueError, match="unknown replicates key 'batches'"):
        build_study(base | {"replicates": {"precision": 0.05, "batches": 3}})
    with pytest.raises(ValueError, match="precision=1.5: must be a fraction"):
        build_study(base | {"replicates": {"precision": 1.5}})
    with pytest.raises(ValueError, match="min=9, max=5"):
        build_study(base | {"replicates": {"precision": 0.1, "min": 9, "max": 5}})


def test_a_precision_study_stops_reports_and_resumes(tmp_path):
    table = {
        "name": "precise",
        "root_seed": 5,
        "replicates": {"precision": 0.25, "min": 3, "max": 9, "batch": 3},
        "world": TINY_WORLD | {"max_cycles": 600},
        "team": "random",
        "grid": {"n_robots": [1, 2]},
    }
    study = build_study(table)
    with ResultStore(tmp_path) as store:
        view, summary = precision.run_replicated(study, store, workers=1, progress=False)
    counts = {p.label: view.replicates_of(p.label) for p in study.points}
    assert summary.ran == sum(counts.values()) and not summary.failures
    results = load(tmp_path)
    assert results.missing == 0
    stored = results.episodes.groupby("label").size().to_dict()
    assert stored == counts  # each point has exactly the seeds the rule gave it
    for status in precision.precision_status(results.study, results.episodes):
        assert status.seeds == counts[status.label]
        assert status.reached or status.seeds == 9
        assert status.reached == (status.half_width <= 0.25)
    with ResultStore(tmp_path) as store:  # resumed: the same decisions, nothing re-run
        again, second = precision.run_replicated(build_study(table), store, workers=1,
                                                 progress=False)  # fmt: skip
    assert second.ran == 0 and second.skipped == sum(counts.values())
    assert {p.label: again.replicates_of(p.label) for p in study.points} == counts
