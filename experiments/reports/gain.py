"""Where a declared comparison's gain changes across a grid, in words.

A sweep that declares one comparison at every cell (``[[compare]] policy = "pheromone"
against = "no_pheromone"``) gives a gain per cell; whether that gain depends on each swept
field is a question about the per-seed log-ratios, not about the steps: the gain's
design analysis fits ``log(ratio) ~ A + B + A:B + seed`` (see
:func:`experiments.analysis.design.analyse_gain`) and says, term by term, whether it does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from experiments.analysis import design
from experiments.analysis.tables import Results
from experiments.reports.markdown import cell
from experiments.studies.declared import DeclaredComparison
from experiments.studies.spec import coordinate_text

#: The level below which a term is said to matter.
ALPHA = 0.05
#: Fewest cells a comparison must be made at for its gain to be analysed across them.
MIN_CELLS = 3


def gain_pairs(results: Results, comparison: DeclaredComparison) -> pd.DataFrame:
    """Per cell and seed, the log-ratio of the metric of the compared point to its
    control's, with the cell's ``coord.<dim>`` columns."""
    study, frame = results.study, results.episodes
    metric = study.metric
    labels = {p.label: p for p in study.points}
    rows = []
    for family, label, against in study.declared_pairs():
        point = labels[label]
        if family != comparison.family or point.coords[comparison.dim] != comparison.value:
            continue
        if labels[against].coords[comparison.dim] != comparison.against:
            continue
        mine = frame[frame["label"] == label].set_index("seed")[metric]
        theirs = frame[frame["label"] == against].set_index("seed")[metric]
        both = mine.index.intersection(theirs.index)
        ratio = mine[both].to_numpy(dtype=float) / theirs[both].to_numpy(dtype=float)
        for seed, value in zip(both, ratio, strict=True):
            if value > 0 and np.isfinite(value):
                rows.append(
                    {f"coord.{k}": v for k, v in point.coords.items()}
                    | {"seed": seed, "log_ratio": float(np.log(value))}
                )
    return pd.DataFrame(rows)


def gain_analyses(
    results: Results,
) -> list[tuple[DeclaredComparison, design.DesignAnalysis, pd.DataFrame]]:
    """The gain analysis of each declared comparison made at :data:`MIN_CELLS` or more
    cells that differ in some swept field."""
    study = results.study
    found = []
    for comparison in study.comparisons:
        pairs = gain_pairs(results, comparison)
        if pairs.empty:
            continue
        factors = [
            d for d in study.dims
            if d != comparison.dim and pairs[f"coord.{d}"].map(repr).nunique() > 1
        ]  # fmt: skip
        cells = pairs[[f"coord.{d}" for d in factors]].map(repr).drop_duplicates()
        if len(cells) < MIN_CELLS:
            continue  # two cells: their two comparisons already say it
        analysis = design.analyse_gain(
            pairs, factors, f"log({study.metric} ratio)"
        )
        if analysis is not None:
            found.append((comparison, analysis, pairs))
    return found


def gain_text(results: Results) -> str:
    """One sentence per gain analysis saying, for each swept field and interaction,
    whether the gain depends on it ("" when the study has none)."""
    sentences = []
    for comparison, analysis, pairs in gain_analyses(results):
        terms = analysis.table[~analysis.table["term"].isin(("seed (block)", "residual"))]
        residual = analysis.table.set_index("term").loc["residual", "df"]
        said = []
        for row in terms.to_dict("records"):
            statistic = (
                f"F({row['df']:.0f}, {residual:.0f}) = {cell(row['F'])}, p "
                + ("< 1e-300" if row["p"] < 1e-300 else f"= {cell(row['p'])}")
            )
            name = row["term"]
            if design.INTERACTION in name:
                name = "the interaction " + name
            verdict = "depends on" if row["p"] < ALPHA else "does not detectably depend on"
            said.append(f"{verdict} {name} ({statistic}{_levels(pairs, row)})")
        what = (
            f"{comparison.dim} {coordinate_text(comparison.value)} against "
            f"{coordinate_text(comparison.against)}"
        )
        sentences.append(
            f"The gain of {what} (the per-seed ratio of {results.study.metric}) "
            + "; ".join(said)
            + f": OLS on the log-ratios of {analysis.n} seed-matched pairs"
            + (", the seed as a block" if analysis.blocked else "")
            + f", type II ANOVA, a term said to matter at p < {ALPHA}."
        )
    return "\n\n".join(sentences)


def _levels(pairs: pd.DataFrame, row: dict) -> str:
    """For a main effect that matters: the ratio (geometric mean over its pairs) at each
    level of the factor, in the order swept."""
    if row["p"] >= ALPHA or design.INTERACTION in row["term"]:
        return ""
    column = f"coord.{row['term']}"
    by_level = pairs.groupby(column, sort=False)["log_ratio"].mean()
    return "; ratio " + ", ".join(
        f"{cell(float(np.exp(value)))} at {coordinate_text(level)}"
        for level, value in by_level.items()
    )


def invariant_text(results: Results) -> str:
    """What the spec's ``[invariant]`` control means for the study ("" without one)."""
    held = results.study.invariant
    if held is None:
        return ""
    points = [p for p in results.study.points if held.holds(p.coords)]
    fields = ", ".join(f"`{f}`" for f in held.fields)
    ran = results.episodes[results.episodes["label"].isin({p.label for p in points})]
    distinct = ran["key"].nunique() if len(ran) else 0
    return (
        f"The control `{held.dim} = {coordinate_text(held.value)}` keeps {fields} at the "
        f"world's value, which its episodes do not depend on: its {len(points)} cells "
        f"share {distinct} episodes (one per seed), and every cell is compared with them."
    )


def comparison_rows(
    declared: pd.DataFrame, comparison: DeclaredComparison, labels: dict
) -> pd.DataFrame:
    """The rows of the declared table that are ``comparison``'s: its family, its value
    against its ``against`` (two comparisons may share a value)."""
    mine = [
        family == comparison.family
        and labels[label].coords[comparison.dim] == comparison.value
        and labels[baseline].coords[comparison.dim] == comparison.against
        for family, label, baseline in zip(
            declared["family"], declared["label"], declared["baseline"], strict=True
        )
    ]
    return declared[mine]


def gain_figures(results: Results, folder: Path) -> list[Path]:
    """For each gain analysis: the gain (Hodges–Lehmann ratio of the declared comparison,
    with the 95 % CI the test inverts) against the swept field of most levels, one line
    per level of the next field; below 1 the compared configuration needs less."""
    from matplotlib.figure import Figure

    from experiments.analysis import tables
    from experiments.reports.plots import _save, place_legend

    study = results.study
    declared = tables.declared_table(results)
    written = []
    for comparison, analysis, _ in gain_analyses(results):
        levels = {
            f: list(dict.fromkeys(p.coords[f] for p in study.points)) for f in analysis.factors
        }
        x, *rest = sorted(analysis.factors, key=lambda f: -len(levels[f]))
        trace = rest[0] if rest else None
        labels = {p.label: p for p in study.points}
        rows = comparison_rows(declared, comparison, labels)
        figure = Figure(figsize=(max(5.5, 0.9 * len(levels[x]) + 3), 4.5))
        ax = figure.subplots()
        traces = levels[trace] if trace else [None]
        for index, level in enumerate(traces):
            chosen = [
                row for row in rows.itertuples(index=False)
                if trace is None or labels[row.label].coords[trace] == level
            ]  # fmt: skip
            positions, centres, lows, highs = [], [], [], []
            for row in chosen:
                place = levels[x].index(labels[row.label].coords[x])
                positions.append(place + 0.05 * (index - (len(traces) - 1) / 2))
                centres.append(float(row.ratio))
                lows.append(float(row.ratio) - float(row.ratio_ci_low))
                highs.append(float(row.ratio_ci_high) - float(row.ratio))
            ax.errorbar(positions, centres, yerr=[lows, highs], marker="o", capsize=3,
                        label=None if trace is None else f"{trace}={level}")  # fmt: skip
        ax.axhline(1.0, color="grey", linewidth=0.8, linestyle="--")
        ax.set_xticks(range(len(levels[x])), [coordinate_text(v) for v in levels[x]])
        ax.set_xlabel(x)
        what = f"{coordinate_text(comparison.value)} / {coordinate_text(comparison.against)}"
        ax.set_ylabel(f"ratio of {study.metric} (Hodges–Lehmann, 95 % CI)")
        ax.set_title(f"{study.name}: {what}\nper-seed ratio against {x}", fontsize=10)
        ax.grid(alpha=0.3)
        place_legend(ax)
        name = (
            f"gain_{comparison.dim}-{coordinate_text(comparison.value)}"
            f"-vs-{coordinate_text(comparison.against)}_{x}.png"
        )
        written.append(_save(figure, folder / "figures" / name))
    return written
