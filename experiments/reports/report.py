"""The Markdown report of a study, its tables in the terminal, and the figures it links.

:func:`write_report` needs only stored results; :func:`write_snapshot` re-runs one stored
episode (deterministically) to draw the pheromone fields at its end.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from experiments.analysis import design, ranks, scaling, stats, tables, verdicts
from experiments.analysis.tables import Results
from experiments.episodes.episode import simulate
from experiments.reports import density_report, gain, plots
from experiments.reports.analyses import design_analysis, team_size_analyses
from experiments.reports.headline import headline_text
from experiments.reports.markdown import cell, markdown_table, percent
from experiments.studies import precision
from experiments.studies.precision import replication_text
from experiments.studies.spec import coordinate_text
from stigmergy.counters import GOAL_CROWD_RADIUS

SUMMARY_COLUMNS = (
    ("label", "configuration"),
    ("episodes", "n"),
    ("completion_rate", "completed"),
    ("steps_median", "steps median"),
    ("steps_iqr", "IQR"),
    ("steps_mean", "mean"),
    ("steps_ci", "95 % CI"),
    ("efficiency_median", "deliveries/1000 robot-steps"),
    *((f"{counter}_mean", counter) for counter in tables.SUMMARY_COUNTERS),
)
COMPARISON_COLUMNS = (
    ("label", "configuration"),
    ("baseline", "baseline"),
    ("median", "median"),
    ("median_baseline", "baseline median"),
    ("ratio_text", "ratio (95 % CI)"),
    ("a12_text", "A12 (95 % CI)"),
    ("effect", "effect"),
    ("test_text", "test, n"),
    ("p", "p"),
    ("p_holm", "p (Holm)"),
    ("verdict_text", "verdict"),
    ("power_text", "n for 80 % power"),
)


def summary_for_display(results: Results) -> pd.DataFrame:
    table = tables.summary_table(results)
    table["completion_rate"] = [
        "–" if math.isnan(rate) else f"{100 * rate:.0f} %" for rate in table["completion_rate"]
    ]
    if "steps_ci_low" in table.columns:
        table["steps_ci"] = [
            f"{cell(lo)}–{cell(hi)}"
            for lo, hi in zip(table.steps_ci_low, table.steps_ci_high, strict=True)
        ]
    return table


def every_episode_completed(results: Results) -> bool:
    """Whether every stored episode delivered every target: then efficiency is
    ``1000 · targets / (steps · robots)``, the steps again, and is not shown apart."""
    frame = results.episodes
    return not frame.empty and bool(frame["completed"].all())


def comparison_for_display(comparison: pd.DataFrame) -> pd.DataFrame:
    """The comparison table with its intervals, tests and power as short texts."""
    table = comparison.copy()
    table["ratio_text"] = [
        _ratio_text(r, lo, hi)
        for r, lo, hi in zip(table.ratio, table.ratio_ci_low, table.ratio_ci_high, strict=True)
    ]
    table["a12_text"] = [
        f"{a:.2f} ({lo:.2f}–{hi:.2f})"
        for a, lo, hi in zip(table.a12, table.a12_ci_low, table.a12_ci_high, strict=True)
    ]
    table["test_text"] = [
        ("signed-rank" if test == stats.PAIRED_TEST else "U") + f" ({method}), {n}"
        for test, method, n in zip(table.test, table.method, table.n, strict=True)
    ]
    table["verdict_text"] = [
        verdict + (" ⚠" if verdict == verdicts.INCONCLUSIVE else "") for verdict in table.verdict
    ]
    table["power_text"] = [_needed(needed) for needed in table.n_needed]
    return table


def _needed(n: float) -> str:
    if math.isnan(n):
        return "–"
    return "∞" if math.isinf(n) else f"{math.ceil(n)}"


def comparison_text(
    comparison: pd.DataFrame,
    metric: str,
    against: str = "Against the baseline",
    family: str | None = None,
) -> str:
    """Which test was used and why, and the comparison table of one Holm family (named
    ``family``: its rows appear nowhere else in the report)."""
    paired = comparison["test"] == stats.PAIRED_TEST
    if paired.all():
        why = (
            f"{stats.PAIRED_TEST} test on seed-matched pairs: every configuration runs on the "
            "same replicate seeds, so each one meets its baseline on the same worlds and the "
            "per-seed log-ratios configuration / baseline remove the variation between worlds. "
            "The p is exact given the ranks of those log-ratios, ties included (zeros dropped, "
            f"midranks; the tie-corrected normal approximation above {ranks.EXACT_LIMIT} "
            "pairs). The ratio is the Hodges–Lehmann estimate of the per-seed ratio with the "
            "95 % interval the test inverts (it leaves 1 out when the test is significant, "
            "exactly so where no two log-ratios tie)."
        )
    elif not paired.any():
        why = (
            f"{stats.UNPAIRED_TEST} test (unpaired): the configurations ran on different "
            "seeds, so no episode has a partner. The ratio is the two-sample Hodges–Lehmann "
            "ratio (the median of every ratio of a configuration's episode to a baseline's) "
            "with its Mann–Whitney 95 % interval."
        )
    else:
        why = (
            f"{stats.PAIRED_TEST} test on seed-matched pairs where a configuration shares its "
            f'baseline\'s seeds, {stats.UNPAIRED_TEST} where it does not (column "test"); '
            "the ratio is the Hodges–Lehmann estimate that goes with each test, with the 95 % "
            "interval that test inverts."
        )
    if "on_ratios" in comparison and not comparison["on_ratios"].all():
        why += (
            " Where a configuration or its baseline has a value that is not positive, the "
            "test ranks the per-seed differences instead, and no ratio is given."
        )
    named = f" (family `{family}`: these {len(comparison)} comparisons)" if family else ""
    notes = [
        f"{against} on {metric}, two-sided. {why} p-values are Holm-adjusted within the "
        f"family{named}; A12 = P(configuration > baseline) with a bootstrap 95 % CI "
        f"(pairs resampled together). {verdicts.meaning_text()} The last column is the pairs "
        f"a test needs to detect the effect shown with {stats.POWER:.0%} power at "
        f"α = {stats.ALPHA} (Noether's approximation)."
    ]
    flagged = int((comparison["verdict"] == verdicts.INCONCLUSIVE).sum())
    if flagged:
        notes.append(
            f"⚠ {flagged} of {len(comparison)} comparisons are inconclusive, not evidence "
            "of no effect. More replicates (or `replicates = { precision = … }`) would tell."
        )
    table = markdown_table(comparison_for_display(comparison), COMPARISON_COLUMNS)
    return "\n\n".join([*notes, table])


def own_comparisons_text(results: Results) -> list[str]:
    """The report's own comparisons of a spec that declares none
    (:func:`experiments.analysis.tables.comparison_families`): against the baseline, each
    control against the policy it ablates, policy against policy — a Holm family each, and
    each pair of configurations in one family only."""
    parts = []
    for family in tables.comparison_families(results):
        if family.export == "pairwise_policies":
            parts.append(policies_text(results, family.table, family.name))
        else:
            parts.append(
                comparison_text(family.table, results.study.metric, family.title, family.name)
            )
            if family.export == "comparison":
                parts.append(_elsewhere_text(results))
    return [part for part in parts if part]


def _elsewhere_text(results: Results) -> str:
    """A sentence naming the controls whose comparison with the policy they ablate is one
    of the baseline's (so it is not repeated), or ""."""
    taken = tables.pair_set(tables.comparison_table(results))
    repeated = tables.control_table(results)
    if repeated.empty:
        return ""
    held = [
        f"{row.label} against {row.baseline}"
        for row in repeated.itertuples(index=False)
        if frozenset((row.label, row.baseline)) in taken
    ]
    if not held:
        return ""
    return (
        "These rows are also each control against the policy it ablates (shown once, "
        "here): " + "; ".join(held) + "."
    )


def declared_text(results: Results) -> str:
    """The comparisons the spec declares, family by family, Holm within each family: the
    list of families and what each holds, then one table per family."""
    study = results.study
    table = tables.declared_table(results)
    if table.empty:
        return "The spec declares comparisons, but no episode of theirs is stored yet."
    listed = []
    for family in dict.fromkeys(table["family"]):
        members = [c for c in study.comparisons if c.family == family]
        what = "; ".join(
            f"{c.dim} {coordinate_text(c.value)} against {coordinate_text(c.against)}"
            for c in members
        )
        count = int((table["family"] == family).sum())
        listed.append(f"- `{family}` ({count} comparisons): {what}")
    intro = (
        "The comparisons this study's spec declares (`[[compare]]`), and only those; Holm "
        "runs within each family:\n\n" + "\n".join(listed)
    )
    parts = [intro]
    for family in tables.comparison_families(results):
        parts.append(comparison_text(family.table, study.metric, family.title, family.name))
    return "\n\n".join(parts)


def policies_text(
    results: Results, pairwise: pd.DataFrame, family: str = "policy against policy"
) -> str:
    """The policies compared with each other (beyond the baseline), and what each control
    lacks, so that a difference can be put down to one mechanism."""
    import agents

    # A swept policy is a name or a table {policy = name, **params}.
    swept = [p.coords["policy"] for p in results.study.points if "policy" in p.coords]
    policies = {spec["policy"] if isinstance(spec, Mapping) else spec for spec in swept}
    lacks = [
        f"`{name}` = {base} with {', '.join(f'{k}={v}' for k, v in params.items())}: {what}."
        for name, (base, params, what) in agents.CONTROLS.items()
        if name in policies
    ]
    intro = "Controls in this study: " + " ".join(lacks) if lacks else ""
    table = comparison_text(pairwise, results.study.metric, "Policy against policy", family)
    return "\n\n".join(part for part in (intro, table) if part)


def team_size_text(analyses: Sequence[scaling.TeamSizeAnalysis]) -> str:
    """The fastest team sizes of each series, and where more robots slow it."""
    rows, steps = [], []
    for a in analyses:
        slows = (
            f"beyond {a.slows_after} (×{cell(_ratio_after(a))})" if a.slows_after else "not seen"
        )
        sizes = sorted([a.fastest, *a.against_fastest["size"]])
        closest = a.against_fastest[~a.against_fastest["slower"]]
        rows.append(
            {
                "series": a.series,
                "fastest": _fastest_text(a, sizes),
                "next": "–"
                if closest.empty
                else "; ".join(
                    f"{r.size}: {_ratio_text(r.ratio, r.ratio_ci_low, r.ratio_ci_high)}, "
                    f"Holm p {cell(r.p_holm)}"
                    for r in closest.itertuples(index=False)
                ),
                "slows": slows,
                "seeds": a.seeds,
                "truncated": ", ".join(map(str, a.truncated_sizes)) or "–",
            }
        )
        for row in a.steps.to_dict("records"):
            # A doubling next to the fastest size is its comparison with it: shown there.
            shown = not row["with_fastest"]
            steps.append(
                {
                    "series": a.series,
                    "step": f"{row['size']} → {row['next']}",
                    "medians": f"{cell(row['median'])} → {cell(row['median_next'])}",
                    "ratio": _ratio_text(row["ratio"], row["ratio_ci_low"], row["ratio_ci_high"])
                    if shown
                    else f"against {a.fastest}, above",
                    "p": row["p"] if shown else "",
                    "p_holm": row["p_holm"] if shown else "",
                }
            )
    families = ", ".join(f"`team sizes of {a.series}` ({a.family_size})" for a in analyses)
    intro = (
        "Team size: the fastest sizes are the size of least median steps and every size not "
        "detectably slower than it — each other size against it on seed-matched pairs "
        "(Wilcoxon signed-rank of the per-seed log-ratios), a size left out only when it is "
        "significantly slower. Each doubling is compared the same way; adding robots slows "
        "the team beyond the first size whose successor is significantly slower. The two "
        "kinds of comparison form one Holm family per policy, each pair of sizes tested once "
        "(a doubling next to the fastest size is its comparison with it, in the first table): "
        f"{families} comparisons. Ratios are Hodges–Lehmann estimates of the per-seed ratio "
        "with the 95 % interval the signed-rank test inverts."
    )
    first = markdown_table(
        pd.DataFrame(rows),
        (("series", "policy"), ("fastest", "fastest sizes"),
         ("next", "the others among them against the fastest (95 % CI)"),
         ("slows", "adding robots slows it"), ("seeds", "seeds"),
         ("truncated", "left out: sizes with truncated episodes")),
    )  # fmt: skip
    second = markdown_table(
        pd.DataFrame(steps),
        (("series", "policy"), ("step", "robots"), ("medians", "median steps"),
         ("ratio", "ratio (95 % CI)"), ("p", "p"), ("p_holm", "p (Holm)")),
    )  # fmt: skip
    return "\n\n".join([intro, first, second])


def _fastest_text(analysis: scaling.TeamSizeAnalysis, sizes: list[int]) -> str:
    """``"16–32 (not detectably slower than 32)"``, or the best alone when every other size
    is slower."""
    if len(analysis.not_slower) == 1:
        return f"{analysis.fastest} (every other size detectably slower)"
    chosen = scaling.sizes_text(analysis.not_slower, sizes)
    return f"{chosen} (not detectably slower than {analysis.fastest})"


def _ratio_text(ratio: float, low: float, high: float) -> str:
    """A ratio with its interval, ``"0.84 (0.81–0.93)"``."""
    return f"{cell(ratio)} ({cell(low)}–{cell(high)})"


def _ratio_after(analysis: scaling.TeamSizeAnalysis) -> float:
    row = analysis.steps[analysis.steps["size"] == analysis.slows_after].iloc[0]
    return float(row["ratio"])


def results_text(results: Results) -> str:
    """The summary and comparison tables, as printed by the CLI."""
    summary_columns = SUMMARY_COLUMNS
    parts = []
    if every_episode_completed(results):
        summary_columns = tuple(c for c in SUMMARY_COLUMNS if c[0] != "efficiency_median")
        parts.append(
            "Every episode completed, so deliveries per robot-step are 1000 · targets / "
            "(steps · robots), the steps again: that column is left out."
        )
    parts.append(markdown_table(summary_for_display(results), summary_columns))
    if results.study.comparisons:
        parts.append(declared_text(results))
        parts.extend(t for t in (gain.invariant_text(results), gain.gain_text(results)) if t)
    else:
        parts.extend(own_comparisons_text(results))
    sizes = team_size_analyses(results)
    if sizes:
        parts.append(team_size_text(sizes))
    if results.missing:
        parts.append(f"{results.missing} episodes of this study are not stored yet.")
    return "\n\n".join(parts)


def interference_text(results: Results) -> str:
    """How robots got in each other's way, per configuration (means over its episodes)."""
    from experiments.episodes import interference

    table = tables.interference_table(results)
    for name in interference.SHARES:
        table[name] = [percent(v) for v in table[name]]
    intro = (
        "Shares of the team's robot-steps: seeing a robot as an obstacle (the laser cut "
        "short by a robot ahead), waiting, moves refused by a robot and by a wall, finding "
        "the goal (the policy's goal search); goal crowding is the robots within "
        f"{GOAL_CROWD_RADIUS} cells of a goal cell per step; delivery times are steps. "
        "Means over each configuration's episodes."
    )
    columns = [("label", "configuration")]
    columns += [(name, what) for name, (_, what) in interference.SHARES.items()]
    columns += [(interference.CROWDING, "robots near the goal")]
    columns += [(name, name.replace("_", " ")) for name in interference.DELIVERY_TIMES]
    return intro + "\n\n" + markdown_table(table, columns)


def policy_counters_text(results: Results) -> str:
    """The robots' own counters (trails, recruitments and their outcomes), summed per
    configuration, with the share of recruitment runs that led to a grab; "" when no
    policy of the study counts anything."""
    table = tables.policy_counter_table(results)
    if table.empty:
        return ""
    names = [c for c in table.columns if c not in ("label", "episodes")]
    if {"recruitments", "recruit_grabs"} <= set(names):
        runs = table["recruitments"].where(table["recruitments"] > 0)
        table["led_to_grab"] = table["recruit_grabs"] / runs
    columns = [("label", "configuration"), ("episodes", "episodes")]
    columns += [(name, name.replace("_", " ")) for name in names]
    if "led_to_grab" in table:
        columns.append(("led_to_grab", "share of recruitments led to a grab"))
    descriptions = _policy_counter_descriptions(results)
    notes = "; ".join(f"`{name}`: {descriptions[name]}" for name in names if name in descriptions)
    intro = "Summed over every robot of every episode" + (f" ({notes})." if notes else ".")
    return intro + "\n\n" + markdown_table(table, columns)


def _policy_counter_descriptions(results: Results) -> dict[str, str]:
    """What one count of each counter is, from the swept policies' declarations."""
    import agents

    descriptions: dict[str, str] = {}
    for point in results.study.points:
        spec = point.coords.get("policy")
        name = spec.get("policy") if isinstance(spec, Mapping) else spec
        if name is None:
            continue
        try:
            declared = getattr(agents.resolve(name), "counters", ())
        except (ValueError, TypeError):
            continue  # a team that is not one named policy: no descriptions
        descriptions.update(dict(declared))
    return descriptions


def precision_text(results: Results) -> str:
    """Where each point of a precision study stopped, and why."""
    rule = results.study.precision
    rows = [
        {
            "label": status.label,
            "seeds": status.seeds,
            "median": status.median,
            "ci": f"{cell(status.ci_low)}–{cell(status.ci_high)}",
            "half_width": f"±{100 * status.half_width:.1f} %" if status.seeds else "–",
            "stopped": "precision reached"
            if status.reached
            else ("max reached" if status.seeds >= rule.max else "not finished"),
        }
        for status in precision.precision_status(results.study, results.episodes)
    ]
    intro = (
        f"Seeds were added {rule.batch} at a time from {rule.min} until the bootstrap 95 % CI "
        f"of a point's median {results.study.metric} lay within ±{rule.precision:.0%} of it, "
        f"or {rule.max} seeds."
    )
    columns = (
        ("label", "configuration"), ("seeds", "seeds"), ("median", "median"),
        ("ci", "95 % CI of the median"), ("half_width", "CI half-width"), ("stopped", "stopped"),
    )  # fmt: skip
    return intro + "\n\n" + markdown_table(pd.DataFrame(rows), columns)


def design_text(analysis: design.DesignAnalysis) -> str:
    """The model fitted, and its ANOVA table."""
    block = " and the replicate seed as a block (every point met the same worlds)"
    terms = (
        f"OLS on {analysis.response} of {analysis.n} episodes, with "
        f"{', '.join(analysis.factors)} as categorical factors, their two-way interactions"
        f"{block if analysis.blocked else ''}; type II ANOVA. A small p for an interaction "
        "says one factor's effect depends on the other's level (see the interaction plots)."
    )
    table = markdown_table(
        analysis.table,
        (("term", "term"), ("df", "df"), ("sum_sq", "sum of squares"), ("share", "share"),
         ("F", "F"), ("p", "p")),
    )  # fmt: skip
    return terms + "\n\n" + table


def write_figures(results: Results, folder: Path) -> list[Path]:
    """Every figure the study's dimensions allow; returns the files written."""
    study = results.study
    figures = folder / "figures"
    written = [plots.box_plots(results, figures / "box_plots.png")]
    written.append(plots.collection_curves(results, figures / "collection_curves.png"))
    if "n_robots" in study.dims:
        written.append(plots.scaling_plot(results, figures / "scaling.png"))
        written.append(plots.interference_plot(results, figures / "interference.png"))
    if "n_robots" in study.dims and "policy" in study.dims and not results.episodes.empty:
        written.append(density_report.density_plot(results, figures / "density.png"))
    swept = list(design.swept_factors(study.dims, [p.coords for p in study.points]))
    levels = {d: len({repr(p.coords[d]) for p in study.points}) for d in swept}
    for pair in itertools.islice(itertools.combinations(swept, 2), 3):
        # The factor of more levels along the axis, the other as lines.
        x, trace = sorted(pair, key=lambda d: -levels[d])
        written.append(
            plots.interaction_plot(results, figures / f"interaction_{x}_{trace}.png", x, trace)
        )
    numeric = [d for d in swept if all(_is_number(p.coords[d]) for p in study.points)]
    if len(numeric) >= 2:
        x, y = numeric[:2]
        others = [d for d in swept if d not in (x, y)]
        values = [list(dict.fromkeys(p.coords[d] for p in study.points)) for d in others]
        for combination in itertools.islice(itertools.product(*values), 6):
            fixed = dict(zip(others, combination, strict=True))
            suffix = "".join(f"_{k}-{coordinate_text(v)}" for k, v in fixed.items())
            written.append(
                plots.heatmap(results, figures / f"heatmap{suffix}.png", x, y, fixed=fixed)
            )
    written += gain.gain_figures(results, folder)
    return written


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def snapshot_label(results: Results) -> str | None:
    """The configuration whose pheromone fields are worth drawing: the largest team that
    deposits (a stigmergic policy), else the largest team."""
    stored = set(results.episodes["label"]) if not results.episodes.empty else set()
    points = [p for p in results.study.points if p.label in stored]
    if not points:
        return None
    depositing = [p for p in points if any("stigmergic" in s["policy"] for s in p.team)]
    return max(depositing or points, key=lambda p: len(p.team)).label


SNAPSHOT_FIGURES = ("pheromone_snapshot.png", "last_frame.png", "episode.gif")


def write_snapshot(
    results: Results, folder: Path, label: str | None = None, *, gif: bool = False
) -> list[Path]:
    """Re-run the first stored episode of ``label`` and draw its end: the pheromone fields
    (matplotlib), the viewer's last frame with every field overlaid and, with ``gif``, a
    film of the episode (both need pygame; without it they are left out with a warning).

    Raises:
        RuntimeError: if the re-run does not reproduce the stored record.
    """
    label = label or snapshot_label(results)
    if label is None:
        return []
    row = results.episodes[results.episodes["label"] == label].iloc[0]
    stored = results.records[row["key"]]
    record, env = simulate(stored.config, stored.team, stored.seed)
    try:
        if record != stored:
            raise RuntimeError(f"re-running {label!r} seed {stored.seed} gave another record")
        ending = "completed" if record.completed else "truncated"
        title = f"{label}, seed {record.seed}: {ending} at step {record.steps}"
        figures = folder / "figures"
        written = [plots.pheromone_snapshot(env, figures / "pheromone_snapshot.png", title)]
        return written + report_media(env, record, figures, gif=gif)
    finally:
        env.close()


def report_media(env: Any, record: Any, folder: Path, *, gif: bool = False) -> list[Path]:
    """The viewer's pictures for a report of ``record``'s episode, written into ``folder``.

    A still of ``env`` (the env :func:`experiments.episodes.episode.simulate` left at the end of
    the episode) with every robot's pheromone, ``last_frame.png``; with ``gif``, also a
    film of the whole episode, ``episode.gif``, of at most about 150 frames. Without
    pygame there are no pictures to draw: a warning says so and the list is empty.

    Args:
        env: The episode's env in its final state.
        record: Its :class:`~experiments.episodes.episode.EpisodeRecord` (config, team, seed,
            steps).
        folder: Where the pictures go (a report's ``figures/``).
        gif: Also film the episode (re-running it).
    """
    import warnings

    from gymnasium.error import DependencyNotInstalled

    from experiments.episodes.session import record_episode
    from stigmergy.ui.recording import save_still

    try:
        written = [save_still(env, Path(folder) / "last_frame.png")]
        if gif:
            every = max(1, -(-record.steps // 150))
            film = record_episode(
                record.config, record.team, record.seed, Path(folder) / "episode.gif",
                every=every, max_frames=200, overlay="all",
            )  # fmt: skip
            written.append(film.path)
    except DependencyNotInstalled as error:
        warnings.warn(f"no viewer pictures in the report: {error}", stacklevel=2)
        return []
    return written


def write_report(
    results: Results, folder: Path, *, snapshot: bool = True, gif: bool = False
) -> Path:
    """Export tables, draw figures and write ``report.md`` into ``folder``; returns its path.

    With ``snapshot`` one stored episode is re-run for the pictures of its end (see
    :func:`write_snapshot`); without, pictures an earlier run left in ``figures/`` are
    listed again.
    """
    folder.mkdir(parents=True, exist_ok=True)
    tables.export(results, folder / "tables")
    figures = write_figures(results, folder)
    if snapshot or gif:
        figures += write_snapshot(results, folder, gif=gif)
    else:
        earlier = (folder / "figures" / name for name in SNAPSHOT_FIGURES)
        figures += [path for path in earlier if path.exists()]
    study = results.study
    lines = [f"# {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    lines += [headline_text(results), ""]
    lines += [
        f"{len(study.points)} configurations × {replication_text(study)} replicate seeds "
        f"(root seed {study.root_seed}); {len(results.episodes)} episodes stored. "
        "Truncated episodes count as not completed and enter the step statistics at "
        "max_cycles. CIs are bootstrap 95 % intervals of the mean.",
        "",
    ]
    for note in (paths_text(results), absent_counters_text(results)):
        if note:
            lines += [note, ""]
    lines += [
        "## Results",
        "",
        results_text(results),
        "",
    ]
    lines += ["## Interference", "", interference_text(results), ""]
    counted = policy_counters_text(results)
    if counted:
        lines += ["## What the robots counted", "", counted, ""]
    crowded = density_report.density_text(results)
    if crowded:
        lines += ["## Density", "", crowded, ""]
    if study.precision is not None:
        lines += ["## Replication by precision", "", precision_text(results), ""]
    analysis = design_analysis(results)
    if analysis is not None:
        lines += ["## The grid as a design: main effects and interactions", ""]
        lines += [design_text(analysis), ""]
    if study.reference:
        lines += ["## Against the published figures", "", _reference_text(results), ""]
    if study.code:
        lines += ["## Code", "", _code_text(results), ""]
    lines += ["## Figures", ""]
    lines += [f"![{p.stem}](figures/{p.name})" for p in figures]
    lines += ["", "Tables (CSV, Parquet): `tables/`. Study id: `" + study.study_id + "`.", ""]
    path = folder / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def paths_text(results: Results) -> str:
    """How the episodes ran — all compiled, or how many took which path and why — in a
    sentence ("" for no episodes)."""
    taken: dict[str, int] = {}
    notes: dict[str, int] = {}
    for record in results.records.values():
        path = record.path or "unrecorded"
        taken[path] = taken.get(path, 0) + 1
        if record.path_note:
            notes[record.path_note] = notes.get(record.path_note, 0) + 1
    if not taken:
        return ""
    total = sum(taken.values())
    if taken == {"compiled": total}:
        return f"Every episode ran in the compiled loop ({total})."
    names = {
        "compiled": "in the compiled loop",
        "batched": "on the batched path",
        "per_robot": "one robot at a time",
        "unrecorded": "on a path not recorded",
    }
    counts = "; ".join(f"{count} {names.get(path, path)}" for path, count in taken.items())
    why = "; ".join(f"{note} ({count})" for note, count in notes.items())
    return (
        f"Episodes by path: {counts}. Why not compiled: {why}."
        if why
        else (f"Episodes by path: {counts}.")
    )


def absent_counters_text(results: Results) -> str:
    """A sentence naming the counters some stored episodes predate (they read NaN there and
    are left out of those figures), or "" when every record has every counter."""
    absent: dict[str, int] = {}
    for record in results.records.values():
        for name in record.absent_counters:
            absent[name] = absent.get(name, 0) + 1
    if not absent:
        return ""
    listed = ", ".join(f"`{name}` ({count} of {len(results.records)} episodes)"
                       for name, count in absent.items())  # fmt: skip
    return (
        f"Some episodes were stored before counters were added and lack them: {listed}; "
        "their figures leave those episodes out."
    )


def _code_text(results: Results) -> str:
    """The fingerprints the study's episodes are keyed by, one row per distinct policy."""
    from experiments.episodes.canonical import stable_hash
    from experiments.episodes.team import team_label

    specs = {stable_hash(spec): spec for p in results.study.points for spec in p.team}
    rows = [
        {
            "policy": team_label([specs[key]]) if key in specs else key,
            "source": print_of.get("source") or "the installed version",
            "data": print_of.get("data") or "–",
        }
        for key, print_of in results.study.code.items()
    ]
    intro = (
        "Episodes are keyed by these fingerprints (policy module source, or the project's "
        "source tree when it runs from one; data a policy's fingerprint() reports): a change "
        "re-runs them."
    )
    columns = (("policy", "policy"), ("source", "source"), ("data", "data"))
    return intro + "\n\n" + markdown_table(pd.DataFrame(rows), columns)


def _reference_text(results: Results) -> str:
    """Each configuration's mean of every published figure, with its bootstrap 95 % CI and
    the relative difference from the published value."""
    frame = results.episodes
    rows = []
    for point in results.study.points:
        episodes = frame[frame["label"] == point.label] if not frame.empty else frame
        for metric, value in results.study.reference.items():
            values = episodes[metric] if len(episodes) and metric in episodes else []
            summary = stats.summarise(values)
            rows.append(
                {
                    "label": point.label,
                    "metric": metric,
                    "n": summary.n,
                    "ours": summary.mean,
                    "ci": f"{cell(summary.ci_low)}–{cell(summary.ci_high)}" if summary.n else "–",
                    "published": value,
                    "difference": (
                        f"{summary.mean / value - 1:+.1%}" if summary.n and value else "–"
                    ),
                }
            )
    return markdown_table(
        pd.DataFrame(rows),
        (
            ("label", "configuration"),
            ("metric", "figure"),
            ("n", "episodes"),
            ("ours", "mean here"),
            ("ci", "95 % CI of the mean"),
            ("published", "published"),
            ("difference", "difference"),
        ),  # fmt: skip
    )
