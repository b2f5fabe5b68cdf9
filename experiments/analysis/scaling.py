"""How a team's time changes with its size: the fastest sizes, and where more robots slow it.

Every team size of a study runs on the same replicate seeds, so the analysis works on the
seed × size table of a policy's steps, with the paired test of
:func:`experiments.analysis.stats.compare` throughout:

* **the fastest sizes** are the size of least median and every size not detectably slower
  than it: each other size against it on the same seeds, and a size is left out only when
  it is significantly slower (Holm p < α). Which size has the least median is a noisy
  choice among sizes that may not differ; the set says which sizes the data cannot tell
  from it.
* **consecutive sizes** are compared: adding robots "starts to slow the team" at the first
  size whose successor is significantly slower.

Both kinds of comparison form one Holm family per series, each distinct pair of sizes
tested once: the sizes next to the fastest are compared with it once, and that one
adjusted p serves both tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from experiments.analysis import stats


@dataclass(frozen=True)
class TeamSizeAnalysis:
    """One policy's steps against team size.

    Attributes:
        series: The policy (the other coordinates of the points).
        fastest: Team size of least median.
        not_slower: ``fastest`` and every size not detectably slower than it, ascending.
        against_fastest: One row per other size: ``size``, ``median``, ``ratio`` (against
            ``fastest``, with ``ratio_ci_low``/``ratio_ci_high``), ``p``, ``p_holm`` (Holm
            over the series' family, see the module) and ``slower`` (Holm p < α,
            ratio > 1).
        seeds: Seeds every size has (the pairs compared).
        steps: One row per consecutive pair of sizes: ``size``, ``next``, ``median``,
            ``median_next``, ``ratio`` (with ``ratio_ci_low``/``ratio_ci_high``), ``p``,
            ``p_holm`` (the same family) and ``with_fastest`` (the pair is one of
            ``against_fastest``: the same test, shown there).
        slows_after: The first size whose successor is significantly slower (Holm
            p < 0.05, ratio > 1), or None.
        truncated_sizes: Sizes left out because an episode of theirs was truncated (its
            steps are the horizon, not a time).
    """

    series: str
    fastest: int
    not_slower: tuple[int, ...]
    against_fastest: pd.DataFrame
    seeds: int
    steps: pd.DataFrame
    slows_after: int | None
    truncated_sizes: tuple[int, ...] = ()

    @property
    def family_size(self) -> int:
        """Distinct comparisons in the series' Holm family."""
        return len(self.against_fastest) + int((~self.steps["with_fastest"]).sum())


def seed_table(episodes: pd.DataFrame, labels: dict[int, str], metric: str) -> pd.DataFrame:
    """Seeds × team sizes of ``metric``; only seeds that every size has."""
    columns = {}
    for size, label in sorted(labels.items()):
        rows = episodes[episodes["label"] == label]
        columns[size] = rows.set_index("seed")[metric].astype(float)
    return pd.DataFrame(columns).dropna()


def fastest_sizes(table: pd.DataFrame) -> tuple[int, tuple[int, ...], pd.DataFrame]:
    """``(fastest, not_slower, against_fastest)`` of a seeds × sizes table (see
    :class:`TeamSizeAnalysis`): the size of least median (the smallest of equal medians),
    and each other size against it on the seed-matched pairs, Holm over those comparisons.
    """
    medians = table.median(axis=0)
    fastest = int(medians.idxmin())
    rows = []
    for size in table.columns:
        if size == fastest:
            continue
        result = stats.compare(table[size], table[fastest], table.index, table.index)
        rows.append(
            {"size": int(size), "median": float(medians[size]), "ratio": result.ratio,
             "ratio_ci_low": result.ratio_low, "ratio_ci_high": result.ratio_high,
             "p": result.p}
        )  # fmt: skip
    against = pd.DataFrame(rows, columns=["size", "median", "ratio", "ratio_ci_low",
                                          "ratio_ci_high", "p"])  # fmt: skip
    against["p_holm"] = stats.holm(against["p"].tolist())
    against["slower"] = (against["p_holm"] < stats.ALPHA) & (against["ratio"] > 1)
    kept = [fastest, *against.loc[~against["slower"], "size"]]
    return fastest, tuple(sorted(int(size) for size in kept)), against


def sizes_text(chosen: tuple[int, ...], sizes: list[int]) -> str:
    """Team sizes as a reader takes them in: runs of consecutive sizes of ``sizes`` as
    ``"16–64"``, the rest listed (``"4, 16–32"``)."""
    runs: list[list[int]] = []
    for size in sorted(chosen):
        previous = runs[-1][-1] if runs else None
        if previous is not None and sizes.index(size) == sizes.index(previous) + 1:
            runs[-1].append(size)
        else:
            runs.append([size])
    return ", ".join(f"{run[0]}" if len(run) == 1 else f"{run[0]}–{run[-1]}" for run in runs)


def analyse_team_sizes(
    episodes: pd.DataFrame, labels: dict[int, str], metric: str, series: str
) -> TeamSizeAnalysis | None:
    """The analysis of one policy's points, ``labels`` mapping team size → point label.

    Returns:
        None with fewer than two sizes or fewer than two seeds shared by every size.
    """
    if len(labels) < 2 or episodes.empty:
        return None
    table = seed_table(episodes, labels, metric)
    if len(table) < 2:
        return None
    fastest, not_slower, against = fastest_sizes(table)
    rows = []
    sizes = list(table.columns)
    for size, following in zip(sizes, sizes[1:], strict=False):
        result = stats.compare(
            table[following].to_numpy(), table[size].to_numpy(), table.index, table.index
        )
        rows.append(
            {
                "size": int(size),
                "next": int(following),
                "median": float(table[size].median()),
                "median_next": float(table[following].median()),
                "ratio": result.ratio,
                "ratio_ci_low": result.ratio_low,
                "ratio_ci_high": result.ratio_high,
                "p": result.p,
            }
        )
    steps = pd.DataFrame(rows)
    # One family: each distinct pair of sizes once (a doubling next to the fastest size is
    # the comparison with it).
    steps["with_fastest"] = (steps["size"] == fastest) | (steps["next"] == fastest)
    own = steps.loc[~steps["with_fastest"], "p"].tolist()
    adjusted = stats.holm(against["p"].tolist() + own)
    against["p_holm"] = adjusted[: len(against)]
    against["slower"] = (against["p_holm"] < stats.ALPHA) & (against["ratio"] > 1)
    kept = [fastest, *(int(n) for n in against.loc[~against["slower"], "size"])]
    not_slower = tuple(sorted(kept))
    by_size = dict(zip(against["size"], against["p_holm"], strict=True))
    rest = iter(adjusted[len(against) :])
    steps["p_holm"] = [
        by_size[r.next if r.size == fastest else r.size] if r.with_fastest else next(rest)
        for r in steps.itertuples(index=False)
    ]
    slower = steps[(steps["ratio"] > 1) & (steps["p_holm"] < stats.ALPHA)]
    slows_after = int(slower["size"].iloc[0]) if len(slower) else None
    return TeamSizeAnalysis(series, fastest, not_slower, against, len(table), steps, slows_after)
