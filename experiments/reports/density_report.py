"""The density section of a report and its figure: the worlds' densities, stigmergic against
memory_only at every team size (where the pheromone's advantage reverses) and the
interference shares against density (:mod:`experiments.analysis.density`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter

from experiments.analysis import density, tables
from experiments.analysis.tables import Results
from experiments.episodes import interference
from experiments.reports.markdown import markdown_table, percent
from experiments.studies.precision import median_interval

#: Share columns of the interference table, with their headings.
SHARE_HEADINGS = {name: what for name, (_, what) in interference.SHARES.items()}


def _table(frame: pd.DataFrame, columns) -> str:
    """:func:`markdown_table`, without the world column when there is one world only."""
    if "series" in frame and frame["series"].nunique() <= 1:
        columns = [column for column in columns if column[0] != "series"]
    return markdown_table(frame, columns)


def density_text(results: Results) -> str:
    """The density section: empty for a study that does not sweep team size and policy."""
    series = density.density_series(results.study)
    if not series or results.episodes.empty:
        return ""
    parts = [worlds_text(series)]
    table = pheromone_table(results)
    if not table.empty:
        parts.append(reversal_text(table))
    shares = density.interference_table(results.episodes, series)
    for name in SHARE_HEADINGS:
        shares[name] = [percent(v) for v in shares[name]]
    columns = [("series", "world"), ("policy", "policy"), ("n_robots", "robots"),
               ("density", "robots per free cell")]  # fmt: skip
    columns += list(SHARE_HEADINGS.items())
    columns.append(("goal_crowding_per_robot", "near a goal, per robot and step"))
    parts.append(
        "Interference against density: shares of the team's robot-steps (means over the "
        "episodes), and the robots within two cells of a goal per step over the team size.\n\n"
        + _table(shares, columns)
    )
    steps = density.interference_steps(results.episodes, series)
    if not steps.empty:
        parts.append(interference_steps_text(steps))
    return "\n\n".join(parts)


def worlds_text(series: list[density.Series]) -> str:
    rows = [
        {
            "series": one.name,
            "n_robots": size,
            "density": f"{one.density[size]:.3g}",
            "resources": one.resources[size],
        }  # fmt: skip
        for one in series
        for size in one.sizes
    ]
    intro = (
        "Density is robots per free cell: the team over the arena's cells less its "
        "obstacles (goal cells count; resources are picked up)."
    )
    columns = (("series", "world"), ("n_robots", "robots"), ("density", "robots per free cell"),
               ("resources", "type-A resources"))  # fmt: skip
    return intro + "\n\n" + _table(pd.DataFrame(rows), columns)


def pheromone_table(results: Results) -> pd.DataFrame:
    """:func:`experiments.analysis.density.reversal_table` of a study, with each pair's
    adjusted p taken from the report's family that holds it
    (:func:`experiments.analysis.tables.comparison_families`): one adjusted p per
    comparison in the whole report. Empty when no family holds the pairs."""
    series = density.density_series(results.study)
    if not series or results.episodes.empty:
        return pd.DataFrame()
    found = tables.family_rows(tables.comparison_families(results))
    adjusted = {pair: (family.name, float(row.p_holm)) for pair, (family, row) in found.items()}
    return density.reversal_table(results.episodes, series, results.study.metric, adjusted=adjusted)


def reversal_text(table: pd.DataFrame) -> str:
    """Where the pheromone team is faster and slower than its control, per world: the
    verdicts of comparisons shown (with their tests) in the family named, the density and
    truncated pairs of each, and the answer."""
    shown = table.copy()
    shown["density"] = [f"{d:.3g}" for d in shown["density"]]
    shown["family"] = [f"`{family}`" for family in shown["family"]]
    worlds = list(dict.fromkeys(shown["series"]))
    intro = (
        f"The pheromone's advantage: `{density.TREATMENT}` against `{density.CONTROL}` (the "
        "same robot remembering its sweep, without pheromone) at every team size, on "
        "seed-matched pairs. Each comparison — ratio, CI, test and Holm p — is shown once, in "
        "the family named (under Results); here are its verdict, the density and the pairs "
        "with a truncated episode (they enter at the horizon, a lower bound of the time). "
        "The advantage *reverses* where the pheromone team, significantly faster in a smaller "
        "team, is significantly slower in a larger one."
    )
    columns = (
        ("series", "world"), ("n_robots", "robots"), ("density", "robots per free cell"),
        ("median", f"{density.TREATMENT} median"), ("median_control", f"{density.CONTROL} median"),
        ("truncated", "truncated pairs"), ("family", "family"),
        ("verdict", f"{density.TREATMENT} is"),
    )  # fmt: skip
    answers = [
        f"- {answer.series}: {answer.text}."
        if len(worlds) > 1
        else f"{answer.text[0].upper()}{answer.text[1:]}."
        for answer in density.reversals(table)
    ]
    return "\n\n".join([intro, _table(shown, columns), "\n".join(answers)])


def interference_steps_text(steps: pd.DataFrame) -> str:
    """Each tested share, size step by size step: the Hodges–Lehmann per-seed change and its
    Holm p."""
    rows, headings = [], {}
    for (series, policy, share), group in steps.groupby(["series", "policy", "share"], sort=False):
        row = {"series": series, "policy": policy, "share": SHARE_HEADINGS.get(share, share)}
        for step in group.itertuples(index=False):
            column = f"{step.size} → {step.next}"
            headings[column] = column
            arrow = {"more": " ↑", "less": " ↓"}.get(step.verdict, "")
            row[column] = f"{100 * step.difference:+.2g} pp ({step.p_holm:.2g}){arrow}"
        rows.append(row)
    intro = (
        "Does interference grow with density? Each share at each team size against the next "
        "smaller team, on seed-matched pairs: the Hodges–Lehmann estimate of the per-seed "
        "change in percentage points (Holm p over the steps of a share; Wilcoxon signed-rank "
        "of the per-seed differences); ↑/↓ a significant rise/fall."
    )
    columns = [("series", "world"), ("policy", "policy"), ("share", "share of robot-steps")]
    return intro + "\n\n" + _table(pd.DataFrame(rows), columns + list(headings.items()))


def density_plot(results: Results, path: Path) -> Path:
    """Steps and deliveries per 1000 robot-steps against team size, log–log, one panel per
    world, one line per policy (median, 95 % bootstrap CI of the median), robots per free
    cell on the top axis; the size from which stigmergic is significantly slower than
    memory_only after an advantage marked with a dashed line, the sizes where it is
    significantly faster with stars and slower with triangles. Sizes with a truncated
    episode are left out of the steps panels."""
    from experiments.reports.plots import _save

    series = density.density_series(results.study)
    frame = results.episodes
    reversal = pheromone_table(results)
    answers = {answer.series: answer for answer in density.reversals(reversal)}
    figure = Figure(figsize=(4.2 * max(len(series), 1), 7), layout="constrained")
    axes = np.atleast_2d(figure.subplots(2, max(len(series), 1), squeeze=False))
    for column, one in enumerate(series):
        for row, metric in enumerate(("steps", "efficiency")):
            ax = axes[row, column]
            drawn = [
                _draw_policy(ax, frame, labels, metric, policy, f"C{index % 10}")
                for index, (policy, labels) in enumerate(one.labels.items())
            ]
            _axes(ax, one, metric, row == 0, logarithmic=any(drawn))
            answer = answers.get(one.name)
            if answer is not None:
                _mark_reversal(ax, answer, row == 0)
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(f"{results.study.name}: team size and density")
    return _save(figure, path)


def _draw_policy(ax, frame, labels, metric, policy, colour) -> bool:
    """One policy's line; whether it has a point (a median of zero, a team that delivered
    nothing, has no place on a log axis)."""
    sizes, medians, lows, highs = [], [], [], []
    for size in sorted(labels):
        rows = frame[frame["label"] == labels[size]]
        if rows.empty or (metric == "steps" and rows["truncated"].astype(bool).any()):
            continue
        median, low, high = median_interval(rows[metric].to_numpy(dtype=float))
        if not median > 0:
            continue
        sizes.append(size)
        medians.append(median)
        lows.append(median - low)
        highs.append(high - median)
    ax.errorbar(sizes, medians, yerr=[lows, highs], marker="o", ms=4, capsize=3, color=colour,
                label=policy)  # fmt: skip
    return bool(sizes)


def _axes(ax, one: density.Series, metric: str, top: bool, logarithmic: bool) -> None:
    ax.set_xscale("log", base=2)
    if logarithmic:  # an empty panel (nothing completed, nothing delivered) stays linear
        ax.set_yscale("log")
        # Ticks at 1, 2 and 5 of each decade, as plain numbers: a span of one decade or
        # less would otherwise show a single tick.
        ax.get_yaxis().set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.get_yaxis().set_major_formatter("{x:g}")
        ax.get_yaxis().set_minor_formatter(NullFormatter())
    ax.set_xticks(one.sizes)
    ax.get_xaxis().set_major_formatter("{x:.0f}")
    ax.grid(alpha=0.3, which="both")
    ax.set_xlabel("robots in the team")
    title = (
        "steps to deliver every target" if metric == "steps" else "deliveries / 1000 robot-steps"
    )
    ax.set_ylabel(f"{title} (median, 95 % CI)", fontsize=8)
    if top:
        ax.set_title(one.name, fontsize=10)
        free = {size / value for size, value in one.density.items()}
        if len(free) == 1:  # one arena for every size: density is a rescaled axis
            cells = free.pop()
            upper = ax.secondary_xaxis("top", functions=(lambda n: n / cells, lambda d: d * cells))
            upper.set_xticks([one.density[size] for size in one.sizes])
            upper.get_xaxis().set_major_formatter("{x:.2g}")
            upper.get_xaxis().set_minor_formatter(NullFormatter())
            upper.set_xlabel("robots per free cell", fontsize=8)
            upper.tick_params(labelsize=7)


def _mark_reversal(ax, answer: density.Reversal, top: bool) -> None:
    """The size at which the treatment's advantage reverses (a dashed line), and the sizes
    at which it is faster (stars) or slower (triangles), along the steps panel's foot."""
    where = ax.get_xaxis_transform()
    if top and answer.faster_at:
        ax.plot(answer.faster_at, [0.06] * len(answer.faster_at), "*", color="0.2", ms=9,
                transform=where, label=f"{density.TREATMENT} faster")  # fmt: skip
    if top and answer.slower_at:
        ax.plot(answer.slower_at, [0.06] * len(answer.slower_at), "v", color="0.2", ms=6,
                transform=where, label=f"{density.TREATMENT} slower")  # fmt: skip
    if answer.reverses_at is not None:
        ax.axvline(answer.reverses_at, color="0.3", linestyle="--", linewidth=1)
        if top:
            words = "advantage \nreverses "
            ax.text(answer.reverses_at, 0.97, words, transform=ax.get_xaxis_transform(),
                    fontsize=7, va="top", ha="right")  # fmt: skip
    elif top:
        words = "no reversal" if answer.faster_at else "no advantage"
        ax.text(0.02, 0.12, f"{words} up to {answer.largest} robots",
                transform=ax.transAxes, fontsize=7)  # fmt: skip
