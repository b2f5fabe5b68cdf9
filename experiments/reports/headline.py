"""The paragraph that opens a report: the study's question answered in words.

Everything in it is read from the same analyses the report's tables show — the team-size
analysis, the Holm families of comparisons
(:func:`experiments.analysis.tables.comparison_families`), the pheromone's comparison with
its control, the factorial design — and its verdict words are those of
:mod:`experiments.analysis.verdicts`, so that the headline and the tables cannot disagree.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import pandas as pd

from experiments.analysis import density, scaling, stats, tables, verdicts
from experiments.analysis.tables import Results
from experiments.reports.markdown import cell

#: Rows of one verdict named one by one; more are counted.
LISTED = 4


def headline_text(results: Results) -> str:
    """The headline of a study's report: a short Markdown paragraph and bullets answering
    its question with the numbers, the test and the family of each claim."""
    from experiments.reports import analyses as report
    from experiments.reports import density_report, gain

    study = results.study
    if results.episodes.empty:
        return "**In short:** no episode of this study is stored yet, so there is no answer."
    metric = study.metric
    bullets: list[str] = []
    analyses = report.team_size_analyses(results)
    if len(analyses) > LISTED:
        bullets += team_size_groups(analyses, metric)
    else:
        bullets += [team_size_line(analysis, metric) for analysis in analyses]
    families = tables.comparison_families(results)
    pheromone = density_report.pheromone_table(results)
    covered: set[frozenset[str]] = set()
    if not pheromone.empty:
        found = tables.family_rows(families)
        for answer in density.reversals(pheromone):
            rows = pheromone[pheromone["series"] == answer.series]
            bullets.append(
                pheromone_line(answer, rows, found, single=pheromone["series"].nunique() == 1)
            )
        covered = set(pheromone_pairs(results))
    for family in families:
        line = family_line(results, family, covered)
        if line:
            bullets.append(line)
    gains = [line for line in gain.gain_text(results).split("\n\n") if line]
    bullets += gains
    if not analyses:
        best = best_line(results)
        if best:
            bullets.append(best)
    analysis = report.design_analysis(results)
    if analysis is not None and not gains:  # the gain's own analysis answers a sweep's question
        bullets.append(design_line(analysis))
    if not bullets:
        bullets.append("nothing is compared: the study has a single configuration.")
    intro = (
        f"**In short** ({_metric_words(metric)}; comparisons on seed-matched pairs by the "
        "Wilcoxon signed-rank test, ratios are Hodges–Lehmann per-seed ratios with their 95 % "
        "CI, p Holm-adjusted within the family named). " + verdicts.meaning_text()
    )
    return intro + "\n\n" + "\n".join(f"- {line}" for line in bullets)


def _metric_words(metric: str) -> str:
    if metric == "steps":
        return "steps to deliver every target, fewer is faster"
    return f"`{metric}`"


def _ratio(ratio: float, low: float, high: float) -> str:
    return f"{cell(float(ratio))} (95 % CI {cell(float(low))}–{cell(float(high))})"


def _inverse(value: float) -> float:
    """``1 / value``; an interval bound of 0 (too few pairs) turns into infinity."""
    return math.inf if value == 0 else 1 / float(value)


def _span(lows: Iterable[float], highs: Iterable[float]) -> str:
    """From the lowest CI bound to the highest, ``"0.63–1.6"``."""
    return f"{cell(float(min(lows)))}–{cell(float(max(highs)))}"


def _robots(sizes: Iterable[int]) -> str:
    listed = [str(size) for size in sizes]
    words = listed[0] if len(listed) == 1 else f"{', '.join(listed[:-1])} and {listed[-1]}"
    return words + (" robot" if listed == ["1"] else " robots")


def team_size_line(analysis: scaling.TeamSizeAnalysis, metric: str) -> str:
    """Which sizes are fastest for one policy, and how its fastest team compares with its
    smallest."""
    sizes = sorted([analysis.fastest, *analysis.against_fastest["size"]])
    family = f"family `team sizes of {analysis.series}`"
    chosen = scaling.sizes_text(analysis.not_slower, sizes)
    if len(analysis.not_slower) == 1:
        which = f"fastest with {_robots([analysis.fastest])}, every other size detectably slower"
    else:
        which = (
            f"fastest with {chosen} robots (the least median at {analysis.fastest}; the other "
            "sizes of that set are not detectably slower)"
        )
    smallest = sizes[0]
    line = f"`{analysis.series}` is {which}"
    if smallest != analysis.fastest:
        row = analysis.against_fastest.set_index("size").loc[smallest]
        # The row is smallest / fastest: turned round, the fastest team's share of the time.
        ratio, low, high = (
            _inverse(row["ratio"]),
            _inverse(row["ratio_ci_high"]),
            _inverse(row["ratio_ci_low"]),
        )
        line += (
            f"; {_robots([analysis.fastest])} need {cell(float(ratio))} × the {metric} of "
            f"{_robots([smallest])} (95 % CI {cell(float(low))}–{cell(float(high))}; "
            f"{cell(float(row['ratio']))} × as fast; Holm p {cell(float(row['p_holm']))})"
        )
    if analysis.slows_after is not None:
        line += f"; adding robots beyond {analysis.slows_after} slows it"
    if analysis.truncated_sizes:
        line += f"; sizes with truncated episodes left out: {_robots(analysis.truncated_sizes)}"
    return line + f" ({family}, {analysis.seeds} seeds)."


def _range(values: Sequence[float]) -> str:
    low, high = cell(float(min(values))), cell(float(max(values)))
    return low if low == high else f"{low}–{high}"


def team_size_groups(analyses: Sequence[scaling.TeamSizeAnalysis], metric: str) -> list[str]:
    """Many series in few lines: the series that share their fastest sizes, each group
    with the range of its fastest team's share of the smallest team's time."""
    groups: dict[tuple, list[scaling.TeamSizeAnalysis]] = {}
    for analysis in analyses:
        key = (analysis.not_slower, analysis.fastest, analysis.slows_after is not None)
        groups.setdefault(key, []).append(analysis)
    lines = []
    for (not_slower, fastest, slows), members in groups.items():
        names = ", ".join(f"`{a.series}`" for a in members)
        if len(not_slower) == 1:
            which = f"fastest with {_robots([fastest])}, every other size detectably slower"
        else:
            sizes = sorted({fastest, *members[0].against_fastest["size"]})
            which = (
                f"fastest with {scaling.sizes_text(not_slower, sizes)} robots (the least median "
                f"at {fastest}; the others of that set not detectably slower)"
            )
        shares, worst = [], 0.0
        for a in members:
            sizes = sorted([a.fastest, *a.against_fastest["size"]])
            if sizes[0] != a.fastest:
                row = a.against_fastest.set_index("size").loc[sizes[0]]
                shares.append(_inverse(row["ratio"]))
                worst = max(worst, float(row["p_holm"]))
        line = f"{names}: {which}"
        if shares:
            smallest = sorted([members[0].fastest, *members[0].against_fastest["size"]])[0]
            line += (
                f"; {_robots([fastest])} need {_range(shares)} × the "
                f"{metric} of {_robots([smallest])} (Holm p ≤ {cell(worst)})"
            )
        if slows:
            line += f"; adding robots beyond {fastest} slows each" if len(members) > 1 else ""
        seeds = sorted({a.seeds for a in members})
        line += f" (a family per series, {seeds[0]}–{seeds[-1]} seeds)." if len(seeds) > 1 else (
            f" (a family per series, {seeds[0]} seeds)."
        )
        lines.append(line)
    return lines


def pheromone_pairs(results: Results) -> list[frozenset[str]]:
    """The pairs of labels of the pheromone's comparison with its control, at every size."""
    pairs = []
    for one in density.density_series(results.study):
        ours = one.labels.get(density.TREATMENT, {})
        theirs = one.labels.get(density.CONTROL, {})
        pairs += [frozenset((ours[n], theirs[n])) for n in sorted(set(ours) & set(theirs))]
    return pairs


def pheromone_line(
    answer: density.Reversal,
    rows: pd.DataFrame,
    found: dict[frozenset[str], tuple[tables.Family, Any]],
    single: bool,
) -> str:
    """Whether the pheromone team beats its control, size by size, in one world."""
    parts = []
    for word in (*verdicts.direction_words("steps"), verdicts.NO_DIFFERENCE):
        chosen = rows[rows["verdict"] == word].sort_values("n_robots")
        if chosen.empty:
            continue
        numbers = "; ".join(
            ("" if len(chosen) == 1 else f"{int(r.n_robots)}: ")
            + f"ratio {_ratio(r.ratio, r.ratio_ci_low, r.ratio_ci_high)}, "
            f"Holm p {cell(float(r.p_holm))}"
            for r in chosen.itertuples(index=False)
        )
        parts.append(f"{word} at {_robots(chosen['n_robots'].astype(int))} ({numbers})")
    unsure = rows[rows["verdict"] == verdicts.INCONCLUSIVE].sort_values("n_robots")
    if not unsure.empty:
        span = _span(unsure["ratio_ci_low"], unsure["ratio_ci_high"])
        parts.append(
            f"{verdicts.INCONCLUSIVE} at {_robots(unsure['n_robots'].astype(int))} "
            f"(their CIs span {span})"
        )
    families = ", ".join(f"`{name}`" for name in dict.fromkeys(rows["family"]))
    where = "" if single else f" in {answer.series}"
    if answer.reverses_at is not None:
        turn = (
            f"; its advantage reverses at {_robots([answer.reverses_at])}: faster in a smaller "
            "team, significantly slower in this one"
        )
    elif answer.faster_at:
        turn = "; no larger team is significantly slower, so the advantage does not reverse"
    else:
        turn = ""
    return (
        f"Pheromone{where}: `{density.TREATMENT}` against `{density.CONTROL}` (the same robot "
        f"without pheromone) is {'; '.join(parts)}{turn} (family {families})."
    )


def _series_of(results: Results, label: str) -> tuple[str, int | None]:
    """A label's coordinates but the team size, and its team size (None without one)."""
    coords = results.study.point(label).coords
    size = coords.get("n_robots")
    rest = ", ".join(
        f"{v}" if k in ("policy", "variant") else f"{k}={v}"
        for k, v in coords.items()
        if k != "n_robots"
    )
    return (rest or label) if size is not None else label, size


def family_line(results: Results, family: tables.Family, covered: set[frozenset[str]]) -> str:
    """One family's verdicts in a sentence: what is faster or slower than what, with its
    ratios and Holm p, and how many comparisons are inconclusive; "" when the pheromone
    line already told every row."""
    rows = [
        row
        for row in family.table.itertuples(index=False)
        if frozenset((row.label, row.baseline)) not in covered
    ]
    if not rows:
        return ""
    groups: dict[tuple[str, str, str], list[Any]] = {}
    for row in rows:
        ours, size = _series_of(results, row.label)
        theirs, _ = _series_of(results, row.baseline)
        groups.setdefault((row.verdict, ours, theirs), []).append((size, row))
    below, above = verdicts.direction_words(results.study.metric)
    said = []
    for word in (below, above, verdicts.NO_DIFFERENCE):
        for (verdict, ours, theirs), members in groups.items():
            if verdict == word:
                said.append(_group_text(word, ours, theirs, members))
    unsure = [row for row in rows if row.verdict == verdicts.INCONCLUSIVE]
    if unsure:
        span = _span([r.ratio_ci_low for r in unsure], [r.ratio_ci_high for r in unsure])
        said.append(f"{len(unsure)} of {len(rows)} {verdicts.INCONCLUSIVE} (their CIs span {span})")
    if family.export == "declared":
        opening = f"The spec's family `{family.name.removeprefix('declared: ')}`"
    else:
        opening = f"{family.title} (family `{family.name}`"
    opening += (", " if family.export != "declared" else " (") + f"{len(family.table)} comparisons)"
    return f"{opening}: " + "; ".join(said) + "."


def _predicate(word: str) -> str:
    """A verdict word as what one configuration is to another: "is faster than"."""
    if word == verdicts.NO_DIFFERENCE:
        return f"shows {word} from"
    return f"is {word} than"


def _pair_words(label: str, baseline: str) -> tuple[str, str, str]:
    """Two labels as what tells them apart and what they share: ``("stigmergic",
    "memory_only", "n_robots=16, layout=uniform: ")``."""
    mine, other = _coords(label), _coords(baseline)
    if mine is None or other is None:
        return label, baseline, ""
    differ = [k for k in mine if mine[k] != other.get(k)]
    shared = [f"{k}={mine[k]}" for k in mine if k not in differ]

    def words(coords: dict[str, str]) -> str:
        return ", ".join(v if k in ("policy", "variant") else f"{k}={v}"
                         for k, v in coords.items() if k in differ)  # fmt: skip

    where = ", ".join(shared) + ": " if shared else ""
    return words(mine) or label, words(other) or baseline, where


def _coords(label: str) -> dict[str, str] | None:
    """``"policy=a, n_robots=4"`` as its coordinates; None for a label of another form."""
    pairs = [part.partition("=") for part in label.split(", ")]
    if not all(sep for _, sep, _ in pairs):
        return None
    return {key: value for key, _, value in pairs}


def _group_text(
    word: str, ours: str, theirs: str, members: Sequence[tuple[int | None, Any]]
) -> str:
    """``"memory_only faster than reactive at 1, 2 and 4 robots (ratios 0.527–0.769, Holm p ≤
    0.0273)"``, or the rows one by one."""
    sized = all(size is not None for size, _ in members) and ours != theirs
    if sized and len(members) > 1:
        ratios = [float(row.ratio) for _, row in members]
        worst = max(float(row.p_holm) for _, row in members)
        sizes = sorted(int(size) for size, _ in members)
        return (
            f"`{ours}` {_predicate(word)} `{theirs}` at {_robots(sizes)} (ratios "
            f"{cell(min(ratios))}–{cell(max(ratios))}, Holm p ≤ {cell(worst)})"
        )
    ordered = sorted(members, key=lambda member: float(member[1].p_holm))
    shown = []
    for _, row in ordered[:LISTED]:
        mine, other, where = _pair_words(row.label, row.baseline)
        shown.append(
            f"`{mine}` {_predicate(word)} `{other}` ({where}"
            f"{_ratio(row.ratio, row.ratio_ci_low, row.ratio_ci_high)}, "
            f"Holm p {cell(float(row.p_holm))})"
        )
    if len(ordered) > LISTED:
        shown.append(f"{len(ordered) - LISTED} more {word}")
    return "; ".join(shown)


def best_line(results: Results) -> str:
    """The configuration of least median of the study's metric (greatest for another
    metric than steps), with the ones its family cannot tell from it."""
    summary = tables.summary_table(results, (results.study.metric,))
    column = f"{results.study.metric}_median"
    summary = summary.dropna(subset=[column])
    if len(summary) < 2:
        return ""
    lowest = results.study.metric == "steps"
    best = summary.sort_values(column, ascending=lowest).iloc[0]
    which = "least" if lowest else "greatest"
    return (
        f"The {which} median {results.study.metric}: `{best['label']}` "
        f"({cell(float(best[column]))}; the median of each configuration is in the summary "
        "table, and whether it differs from another in the comparisons above)."
    )


def _p(p: float) -> str:
    """A p-value; one below the smallest double (an F far in the tail) as a bound."""
    return "< 1e-300" if p < 1e-300 else cell(p)


def design_line(analysis: Any) -> str:
    """Which factors and interactions of the grid matter, by the ANOVA of the design."""
    table = analysis.table
    terms = table[~table["term"].isin(["residual", "seed (block)"])]
    matter = terms[terms["p"] < stats.ALPHA].sort_values("share", ascending=False)
    rest = terms[~(terms["p"] < stats.ALPHA)]
    said = [
        f"{r.term} ({100 * float(r.share):.0f} % of the variance, p {_p(float(r.p))})"
        for r in matter.itertuples(index=False)
    ]
    line = f"The grid as a design (type II ANOVA of {analysis.response}, p < {stats.ALPHA}): " + (
        f"what matters is {', '.join(said)}" if said else "no factor detectably matters"
    )
    if not rest.empty:
        line += "; not detectably: " + ", ".join(
            f"{r.term} (p {cell(float(r.p))})" for r in rest.itertuples(index=False)
        )
    return line + "."
