"""The headline of a report, its verdict words, and each comparison shown once, on a small
real stored study and on synthetic episodes whose answers are known."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from experiment_helpers import TINY_WORLD

from experiments.analysis import tables, verdicts
from experiments.analysis.tables import Results
from experiments.reports import report
from experiments.reports.headline import headline_text
from experiments.reports.markdown import cell
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore

POLICIES = ("reactive", "memory_only", "stigmergic")
SIZES = (1, 4, 10)


def synthetic() -> Results:
    """Three policies × three team sizes on ten seeds: memory_only 40 % faster than reactive
    everywhere; stigmergic twice as fast as memory_only with one robot, as fast at 4 (to
    within ±1 %) and anywhere from 0.5 to 2 × at 10 robots."""
    table = {
        "name": "synthetic", "replicates": 10, "root_seed": 3, "metric": "steps",
        "baseline": {"policy": "reactive"}, "team": "reactive",
        "world": {"width": 16, "height": 16},
        "grid": {"policy": list(POLICIES), "n_robots": list(SIZES)},
    }  # fmt: skip
    study = build_study(table)
    rng = np.random.default_rng(5)
    worlds = rng.uniform(0.8, 1.25, 10)
    scale = {1: 4000.0, 4: 1500.0, 10: 900.0}
    rows = []
    for point in study.points:
        policy, size = point.coords["policy"], point.coords["n_robots"]
        for replicate in range(10):
            base = scale[size] * worlds[replicate] * (1 + 0.01 * rng.standard_normal())
            memory = 0.6 * base
            if policy == "reactive":
                steps = base
            elif policy == "memory_only":
                steps = memory
            elif size == 1:
                steps = 0.5 * memory
            elif size == 4:
                steps = memory * (1 + 0.005 * (1 if replicate % 2 else -1))
            else:
                steps = memory * (2.0 if replicate % 2 else 0.5)
            rows.append({"label": point.label, "coord.policy": policy, "coord.n_robots": size,
                         "seed": 1000 + replicate,
                         "replicate": replicate, "steps": float(steps), "truncated": False,
                         "completed": True, "n_robots": size, "efficiency": 1.0,
                         "moves": 1.0, "turns": 1.0})  # fmt: skip
    return Results(study, pd.DataFrame(rows), {}, 0)


def test_the_headline_answers_with_the_numbers_of_the_tables():
    results = synthetic()
    text = headline_text(results)
    assert text.startswith("**In short**")
    families = {f.name: f for f in tables.comparison_families(results)}
    pairwise = families["policy against policy"].table.set_index("label")
    one = pairwise.loc["policy=stigmergic, n_robots=1"]
    four = pairwise.loc["policy=stigmergic, n_robots=4"]
    ten = pairwise.loc["policy=stigmergic, n_robots=10"]
    assert (one.verdict, four.verdict, ten.verdict) == (
        "faster",
        verdicts.NO_DIFFERENCE,
        verdicts.INCONCLUSIVE,
    )
    pheromone = next(line for line in text.splitlines() if line.startswith("- Pheromone"))
    assert (
        f"faster at 1 robot (ratio {cell(one.ratio)} (95 % CI {cell(one.ratio_ci_low)}–"
        f"{cell(one.ratio_ci_high)}), Holm p {cell(one.p_holm)})" in pheromone
    )
    assert "no detectable difference at 4 robots" in pheromone
    assert "inconclusive at 10 robots" in pheromone
    assert "(family `policy against policy`)" in pheromone
    # The fastest sizes are the team-size analysis's, with its family named.
    for analysis in report.team_size_analyses(results):
        line = next(line for line in text.splitlines() if line.startswith(f"- `{analysis.series}`"))
        assert f"family `team sizes of {analysis.series}`" in line
        assert analysis.fastest == 10 and f"{analysis.fastest} robots need" in line
        row = analysis.against_fastest.set_index("size").loc[1]
        assert f"{cell(float(row['ratio']))} × as fast" in line
    # Nothing typed: the world's name is no subject, "reversal" is said in words.
    assert "all:" not in text and "no reversal" not in text


def test_an_inconclusive_comparison_is_never_called_no_difference():
    assert verdicts.verdict(0.95, 0.6, 1.5, 0.9) == verdicts.INCONCLUSIVE
    assert verdicts.verdict(1.0, 0.97, 1.04, 0.9) == verdicts.NO_DIFFERENCE
    assert verdicts.verdict(0.8, 0.7, 0.9, 0.01) == "faster"
    assert verdicts.verdict(1.3, 1.2, 1.4, 0.01, metric="efficiency") == "higher"
    results = synthetic()
    whole = "\n\n".join(
        [headline_text(results), *report.own_comparisons_text(results),
         report.density_report.reversal_text(report.density_report.pheromone_table(results))]
    )  # fmt: skip
    assert not re.search(r"\bno difference\b", whole)
    # Each row's verdict is the shared function's, in the tables and in the headline.
    for family in tables.comparison_families(results):
        for row in family.table.itertuples(index=False):
            assert row.verdict == verdicts.row_verdict(row)


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A real stored study: three policies (memory_only is reactive's control) × 1 and 2
    robots, three seeds, and its report."""
    folder = tmp_path_factory.mktemp("headline")
    world = TINY_WORLD | {"width": 8, "height": 8, "max_cycles": 600}
    table = {
        "name": "tiny-policies", "replicates": 3, "root_seed": 9,
        "baseline": {"policy": "reactive"}, "team": "reactive", "world": world,
        "grid": {"policy": list(POLICIES), "n_robots": [1, 2, 3]},
    }  # fmt: skip
    with ResultStore(folder) as store:
        run_study(build_study(table), store, workers=1, progress=False)
    results = tables.load(folder)
    path = report.write_report(results, folder / "report", snapshot=False)
    return results, path.read_text(encoding="utf-8")


def comparison_rows(markdown: str) -> list[tuple[str, str, str]]:
    """(configuration, baseline, p (Holm)) of every row of every comparison table."""
    rows, header = [], None
    for line in markdown.splitlines():
        if line.startswith("| configuration | baseline |"):
            header = [cell.strip() for cell in line.strip("|").split("|")]
        elif header and line.startswith("| ") and not line.startswith("|---"):
            cells = [cell.strip() for cell in line.strip("|").split("|")]
            if len(cells) == len(header):
                row = dict(zip(header, cells, strict=True))
                rows.append((row["configuration"], row["baseline"], row["p (Holm)"]))
        elif not line.startswith("|"):
            header = None
    return rows


def test_every_comparison_appears_once_with_its_family(stored):
    results, text = stored
    rows = comparison_rows(text)
    pairs = [frozenset(row[:2]) for row in rows]
    assert len(pairs) == len(set(pairs)) and len(pairs) >= 6
    # memory_only against reactive is both a baseline comparison and a control's: once.
    control = frozenset(("policy=memory_only, n_robots=1", "policy=reactive, n_robots=1"))
    assert pairs.count(control) == 1
    assert "family `against the baseline`" in text
    # The pheromone's comparison is in the policy family; the density section names it and
    # does not test it again.
    density = text.split("## Density")[1]
    assert "`policy against policy`" in density and "p (Holm)" not in density.split(
        "Interference against density")[0]  # fmt: skip
    # The team-size tables hold each pair of sizes once.
    for analysis in report.team_size_analyses(results):
        shown = analysis.steps[~analysis.steps["with_fastest"]]
        sizes = {frozenset((analysis.fastest, int(n))) for n in analysis.against_fastest["size"]}
        assert not sizes & {frozenset((int(r.size), int(r.next))) for r in shown.itertuples()}


def test_the_report_opens_with_the_headline_and_agrees_with_its_tables(stored):
    results, text = stored
    title, description_or_headline = text.split("\n\n")[:2]
    assert title == "# tiny-policies"
    assert description_or_headline.startswith("**In short**")
    assert text.index("**In short**") < text.index("## Results")
    assert headline_text(results) in text
    assert not re.search(r"\bno difference\b", text)
    for family in tables.comparison_families(results):
        for row in family.table.itertuples(index=False):
            if row.verdict == verdicts.INCONCLUSIVE:
                line = next(
                    line for line in text.splitlines()
                    if line.startswith(f"| {row.label} | {row.baseline} |")
                )  # fmt: skip
                assert "inconclusive" in line


def test_many_series_sharing_their_fastest_sizes_are_told_in_one_line():
    from experiments.reports.headline import LISTED, team_size_groups

    analyses = report.team_size_analyses(synthetic())
    many = [analyses[i % len(analyses)] for i in range(LISTED + 2)]
    lines = team_size_groups(many, "steps")
    keys = {(a.not_slower, a.fastest, a.slows_after is not None) for a in analyses}
    assert len(lines) == len(keys) < len(many)
    for line in lines:
        members = [a for a in analyses if f"`{a.series}`" in line]
        assert members
        shares = [1 / float(a.against_fastest.set_index("size").loc[1, "ratio"]) for a in members]
        low, high = cell(min(shares)), cell(max(shares))
        assert f"need {low if low == high else f'{low}–{high}'} × the steps of 1 robot" in line
