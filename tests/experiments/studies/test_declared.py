"""Comparisons declared in a spec: validated with one-line errors, stored with the study,
and the report's Holm families."""

import numpy as np
import pandas as pd
import pytest
from experiment_helpers import WANDER, tiny_study_table

from experiments.analysis import stats
from experiments.analysis.tables import Results, declared_table, load
from experiments.reports.report import declared_text, results_text
from experiments.studies.declared import DeclaredComparison
from experiments.studies.execute import run_study
from experiments.studies.spec import Study, build_study
from experiments.studies.store import ResultStore

SITTER = "experiment_helpers:Sitter"
GRID = {"policy": [WANDER, "random", SITTER], "n_robots": [1, 2]}


def study_with(compare) -> Study:
    return build_study(tiny_study_table(grid=GRID, baseline=None, compare=compare))


def test_declared_comparisons_pair_every_point_of_the_value_with_its_match():
    study = study_with([
        {"policy": WANDER, "against": "random", "family": "wander"},
        {"policy": SITTER, "against": "random"},
    ])  # fmt: skip
    assert study.comparisons == (
        DeclaredComparison("policy", WANDER, "random", "wander"),
        DeclaredComparison("policy", SITTER, "random", "main"),
    )
    pairs = study.declared_pairs()
    assert [(family, label) for family, label, _ in pairs] == [
        ("wander", f"policy={WANDER}, n_robots=1"),
        ("wander", f"policy={WANDER}, n_robots=2"),
        ("main", f"policy={SITTER}, n_robots=1"),
        ("main", f"policy={SITTER}, n_robots=2"),
    ]
    assert [against for *_, against in pairs] == [
        f"policy=random, n_robots={n}" for n in (1, 2, 1, 2)
    ]


def test_declared_comparisons_are_stored_with_the_study_and_leave_other_ids_alone():
    study = study_with([{"policy": WANDER, "against": "random", "family": "wander"}])
    again = Study.from_dict(study.to_dict())
    assert again.comparisons == study.comparisons and again.study_id == study.study_id
    plain = build_study(tiny_study_table(grid=GRID, baseline=None))
    assert "comparisons" not in plain.to_dict() and plain.study_id != study.study_id


@pytest.mark.parametrize(
    ("compare", "message"),
    [
        ({"policy": WANDER}, "compare must be an array of tables"),
        ([], "compare must be an array of tables"),
        ([{"polcy": WANDER, "against": "random"}], "#1: give one swept dimension"),
        ([{"policy": WANDER, "n_robots": 1, "against": "random"}], "got 'policy', 'n_robots'"),
        ([{"policy": WANDER}], "#1: needs 'against'"),
        ([{"policy": "greedy", "against": "random"}], "policy='greedy' is not one of the swept"),
        ([{"policy": WANDER, "against": "idle"}], "against='idle' is not one of the swept"),
        ([{"policy": WANDER, "against": WANDER}], "is compared against itself"),
        ([{"policy": WANDER, "against": "random", "family": ""}], "family='': must be"),
        ([{"policy": WANDER, "against": "random", "family": 3}], "family=3: must be"),
        ([{"policy": WANDER, "against": "random"},
          {"policy": WANDER, "against": "random", "family": "x"}], "#2: repeats"),
    ],
)  # fmt: skip
def test_a_bad_compare_table_is_named_in_one_line(compare, message):
    with pytest.raises(ValueError, match="compare") as error:
        study_with(compare)
    assert message in str(error.value) and "\n" not in str(error.value)


def synthetic_results(study: Study, steps: dict[str, list[float]]) -> Results:
    """A study's results from given steps per point label, seeds 0, 1, 2, …"""
    rows = [
        {"label": label, "seed": seed, "steps": value}
        for label, values in steps.items()
        for seed, value in enumerate(values)
    ]
    return Results(study, pd.DataFrame(rows), {}, 0)


def test_holm_runs_within_each_declared_family_and_the_report_lists_them():
    study = study_with([
        {"policy": WANDER, "against": "random", "family": "wander"},
        {"policy": SITTER, "against": "random", "family": "sit"},
    ])  # fmt: skip
    rng = np.random.default_rng(5)
    base = rng.uniform(100, 200, 10)
    factors = {WANDER: (0.5, 0.98), "random": (1.0, 1.0), SITTER: (1.5, 1.0)}
    steps = {
        point.label: list(base * factors[point.coords["policy"]][point.coords["n_robots"] - 1]
                          * rng.normal(1, 0.01, 10))
        for point in study.points
    }  # fmt: skip
    table = declared_table(synthetic_results(study, steps))
    assert list(table["family"]) == ["wander", "wander", "sit", "sit"]
    for _, rows in table.groupby("family"):
        assert list(rows["p_holm"]) == pytest.approx(stats.holm(list(rows["p"])))
    # Sitting is 1.5× on every seed with one robot: p = 2 / 2^10, × 2 within its family
    # (not × 4, as one family of every comparison would make it).
    sit = table[table["family"] == "sit"].set_index("label")
    assert sit.loc[f"policy={SITTER}, n_robots=1", "p_holm"] == pytest.approx(2 * 2 / 1024)
    text = declared_text(synthetic_results(study, steps))
    assert "- `wander` (2 comparisons): policy experiment_helpers:Wanderer against random" in text
    assert "- `sit` (2 comparisons)" in text and "Family `sit` on steps" in text


def test_a_report_of_declared_comparisons_prints_those_and_no_others(tmp_path):
    table = tiny_study_table(
        grid={"policy": [WANDER, "random"], "n_robots": [1, 2]},
        compare=[{"policy": WANDER, "against": "random", "family": "wander"}],
    )
    with ResultStore(tmp_path) as store:
        run_study(build_study(table), store, workers=1, progress=False)
    text = results_text(load(tmp_path))
    assert "Family `wander` on steps" in text
    # The baseline (n_robots = 1) and policy-against-policy tables are not the spec's.
    assert "Against the baseline" not in text and "Policy against policy" not in text
