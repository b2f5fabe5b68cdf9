"""The reproduction of the paper's figures: its spec, the fit's seeds and the report's table
beside the published figures."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from experiment_helpers import tiny_study_table

from experiments.analysis import tables
from experiments.reports import report
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study, load_study
from experiments.studies.store import ResultStore

REPO = Path(__file__).resolve().parents[3]
SPECS = REPO / "experiments" / "specs"
FIDELITY_DOC = REPO / "docs" / "fidelity.md"


def _fit_module():
    spec = importlib.util.spec_from_file_location(
        "fit_reproduction", REPO / "benchmarks" / "fit_reproduction.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["reproduction.toml", "paper_single_robot.toml"])
def test_the_paper_specs_load_with_the_published_figures(name):
    study = load_study(SPECS / name)
    assert study.reference == {"moves": 3041.0, "turns": 1232.0}
    assert all(point.config["n_robots"] == 1 for point in study.points)


def test_the_reproduction_reports_both_readings_over_at_least_40_seeds():
    study = load_study(SPECS / "reproduction.toml")
    assert study.replicates >= 40
    described, fitted = study.point("as-described"), study.point("fitted")
    assert described.team[0] == {"policy": "paper_faithful"}
    assert fitted.team[0]["policy"] == "paper_faithful"
    # As described: the paper's world as the project reads it, nothing fitted.
    assert (described.config["width"], described.config["height"]) == (50, 50)


def _fitted_settings(study) -> dict:
    """Settings of the fitted variant that differ from the as-described one."""
    described, fitted = study.point("as-described"), study.point("fitted")
    world = {k: v for k, v in fitted.config.items() if described.config[k] != v}
    team = {k: v for k, v in fitted.team[0].items() if k != "policy"}
    return world | team


def test_every_fitted_value_is_named_as_an_assumption_in_the_spec_and_the_doc():
    study = load_study(SPECS / "reproduction.toml")
    settings = _fitted_settings(study)
    assert {"heat_radius", "lane_spacing"} <= set(settings)
    comments = "\n".join(
        line for line in (SPECS / "reproduction.toml").read_text().splitlines() if "#" in line
    )
    doc = FIDELITY_DOC.read_text(encoding="utf-8")
    for key, value in settings.items():
        assert re.search(rf"assum\w*[^\n]*\b{key} = {value}\b", comments), key
        assert f"`{key} = {value}`" in doc, key


def test_the_fit_runs_on_seeds_disjoint_from_the_reported_ones():
    fit = _fit_module()
    reported = set(load_study(SPECS / "reproduction.toml").seeds())
    table = fit.fit_table("fit", 40, fit.HEAT_RADII, fit.LANE_SPACINGS)
    assert not set(build_study(table).seeds()) & reported
    # Every point of the grid is the paper-faithful robot on a world of the grid.
    study = build_study(table)
    assert {p.team[0]["policy"] for p in study.points} == {"paper_faithful"}
    assert len(study.points) == len(fit.ARENAS) * len(fit.HEAT_RADII) * len(fit.LANE_SPACINGS)


def test_the_fit_scores_a_point_by_its_worse_miss():
    fit = _fit_module()
    assert fit.score(3041, 1232) == 0
    assert fit.score(3041 * 1.2, 1232 * 0.95) == pytest.approx(0.2)
    assert fit.score(3041 * 0.99, 1232 * 1.3) == pytest.approx(0.3)


def test_the_report_shows_each_published_figure_with_a_ci_and_the_difference(tmp_path):
    study = build_study(tiny_study_table(reference={"moves": 10.0}))
    with ResultStore(tmp_path) as store:
        run_study(study, store, workers=1, progress=False)
    results = tables.load(tmp_path)
    text = report._reference_text(results)
    header, _, *rows = text.splitlines()
    assert "95 % CI of the mean" in header and "difference" in header
    for point, row in zip(study.points, rows, strict=True):
        moves = results.episodes[results.episodes["label"] == point.label]["moves"]
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert cells[0] == point.label and cells[2] == str(len(moves))
        assert cells[-1] == f"{moves.mean() / 10 - 1:+.1%}"
        low, high = (float(v) for v in cells[4].split("–"))
        assert low <= moves.mean() <= high
