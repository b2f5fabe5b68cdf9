"""Density: how a team's time, and the pheromone's edge over memory, change as robots fill
the arena.

A density study sweeps ``n_robots`` and ``policy`` over one or more worlds (variants,
layouts). Its points fall into *series*, one per world — every coordinate but the team size
and the policy — and within a series every point runs on the same replicate seeds, so each
question is answered on seed-matched pairs:

* **density** is the team size over the cells a robot may stand on (:func:`free_cells`),
  so that arenas of different sizes compare;
* **the reversal**: at each team size, ``stigmergic`` against its control ``memory_only``
  (the reactive robot that resumes its sweep: memory, no pheromone), by the Wilcoxon
  signed-rank test with Holm over the sizes of a series (or within the family a report
  holds the pair in); the pheromone's advantage *reverses* when the pheromone team,
  significantly faster at some size, is significantly slower at a larger one;
* **interference against density**: the interference shares of
  :mod:`experiments.episodes.interference` (per robot-step) at each size, each size compared with
  the next smaller one on the same seeds.

Truncated episodes are not times: a pair in which either episode was truncated is
counted as such; steps enter the tests as ``max_cycles`` (a lower bound, so the sign of a
pair's difference stays right), and the table says how many there were.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from experiments.analysis import ranks, stats, verdicts
from experiments.studies.spec import Study, coordinate_text

#: The policy whose pheromone advantage is asked about, and the control lacking only it.
TREATMENT = "stigmergic"
CONTROL = "memory_only"
#: Interference shares tested size against size (names of :data:`interference.SHARES`).
TESTED_SHARES = ("laser_on_robot_share", "waits_share", "blocked_by_robot_share")


def free_cells(config: Mapping[str, Any]) -> int:
    """Cells a robot may stand on: the arena less its obstacles.

    Goal cells count (robots stand on them to deliver), resources do not reduce it (they
    are picked up). Walls are outside ``width × height``.
    """
    obstacles = config["n_obstacles"] * config["obstacle_size"] ** 2
    return int(config["width"] * config["height"] - obstacles)


def robots_per_free_cell(config: Mapping[str, Any]) -> float:
    """Density of a world: ``n_robots / free_cells``."""
    return config["n_robots"] / free_cells(config)


@dataclass(frozen=True)
class Series:
    """The points of one world of a density study.

    Attributes:
        name: The coordinates the points share (``"paper, layout=clustered"``), or ``"all"``.
        labels: Policy → team size → point label.
        density: Team size → robots per free cell.
        resources: Team size → type-A resources of the world (they may scale with the team).
    """

    name: str
    labels: dict[str, dict[int, str]]
    density: dict[int, float]
    resources: dict[int, int]

    @property
    def sizes(self) -> list[int]:
        return sorted(self.density)


def density_series(study: Study) -> list[Series]:
    """The series of a study that sweeps ``n_robots`` and ``policy``; empty otherwise."""
    if not {"n_robots", "policy"} <= set(study.dims):
        return []
    grouped: dict[str, Series] = {}
    for point in study.points:
        rest = {k: v for k, v in point.coords.items() if k not in ("n_robots", "policy")}
        name = ", ".join(
            coordinate_text(v) if k == "variant" else f"{k}={coordinate_text(v)}"
            for k, v in rest.items()
        )
        series = grouped.setdefault(name or "all", Series(name or "all", {}, {}, {}))
        size = int(point.coords["n_robots"])
        policy = coordinate_text(point.coords["policy"])
        series.labels.setdefault(policy, {})[size] = point.label
        series.density[size] = robots_per_free_cell(point.config)
        series.resources[size] = int(point.config["n_type_a"])
    return list(grouped.values())


def _paired(episodes: pd.DataFrame, label: str, other: str, column: str) -> pd.DataFrame:
    """Seed-matched values of ``column`` of two points: columns ``x``, ``y``, ``truncated_x``,
    ``truncated_y``, indexed by seed (only seeds both have)."""
    pair = []
    for name, which in ((label, "x"), (other, "y")):
        rows = episodes[episodes["label"] == name].set_index("seed")
        pair.append(
            pd.DataFrame(
                {which: rows[column].astype(float), f"truncated_{which}": rows["truncated"]}
            )
        )
    return pair[0].join(pair[1], how="inner")


def reversal_table(
    episodes: pd.DataFrame,
    series: Sequence[Series],
    metric: str = "steps",
    treatment: str = TREATMENT,
    control: str = CONTROL,
    adjusted: Mapping[frozenset[str], tuple[str, float]] | None = None,
) -> pd.DataFrame:
    """``treatment`` against ``control`` at every team size of every series that has both.

    With ``adjusted`` (a pair of labels, either way round → the name of the Holm family that
    holds it and its adjusted p there), the adjusted p is that family's and the pairs it
    lacks are left out, so that a report shows one adjusted p per comparison; without, Holm
    runs over the sizes of each series.

    Returns:
        One row per series and size: ``series``, ``n_robots``, ``density``, ``n`` (pairs),
        ``median`` and ``median_control``, ``ratio`` (Hodges–Lehmann per-seed ratio) with
        ``ratio_ci_low``/``ratio_ci_high`` (the interval the test inverts), ``p`` (Wilcoxon
        signed-rank of the per-seed log-ratios) and ``p_holm``
        (Holm over the sizes of the series, or from ``adjusted``), ``family`` (its Holm
        family), ``truncated`` (pairs with a truncated episode) and ``verdict``
        (:func:`experiments.analysis.verdicts.verdict`: ``"faster"``, ``"slower"``,
        ``"no detectable difference"`` or ``"inconclusive"``).
    """
    rows = []
    for one in series:
        if treatment not in one.labels or control not in one.labels:
            continue
        ours, theirs = one.labels[treatment], one.labels[control]
        for size in sorted(set(ours) & set(theirs)):
            if adjusted is not None and frozenset((ours[size], theirs[size])) not in adjusted:
                continue
            pairs = _paired(episodes, ours[size], theirs[size], metric)
            if pairs.empty:
                continue
            x, y = pairs["x"].to_numpy(), pairs["y"].to_numpy()
            result = stats.compare(x, y, pairs.index, pairs.index)
            rows.append(
                {
                    "series": one.name,
                    "n_robots": size,
                    "density": one.density[size],
                    "n": result.n,
                    "median": float(np.median(x)),
                    "median_control": float(np.median(y)),
                    "ratio": result.ratio,
                    "ratio_ci_low": result.ratio_low,
                    "ratio_ci_high": result.ratio_high,
                    "p": result.p,
                    "labels": frozenset((ours[size], theirs[size])),
                    "truncated": int((pairs["truncated_x"] | pairs["truncated_y"]).sum()),
                }
            )
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    if adjusted is None:
        # One family per series, as the doublings of a team-size analysis.
        holm = table.groupby("series", sort=False)["p"].transform(lambda p: stats.holm(list(p)))
        family = [f"{treatment} against {control}, {name}" for name in table["series"]]
    else:
        holm = pd.Series([adjusted[labels][1] for labels in table["labels"]], index=table.index)
        family = [adjusted[labels][0] for labels in table["labels"]]
    table.insert(table.columns.get_loc("p") + 1, "p_holm", holm)
    table.insert(table.columns.get_loc("p_holm") + 1, "family", family)
    table = table.drop(columns="labels")
    table["verdict"] = [
        verdicts.verdict(r.ratio, r.ratio_ci_low, r.ratio_ci_high, r.p_holm, metric)
        for r in table.itertuples(index=False)
    ]
    return table


@dataclass(frozen=True)
class Reversal:
    """The answer for one series.

    Attributes:
        series: The series.
        faster_at: Team sizes at which the treatment is significantly faster.
        slower_at: Team sizes at which it is significantly slower.
        reverses_at: The first size at which it is slower, larger than a size at which it
            was faster (an advantage that turns into a loss), or None.
        largest: The largest size compared.
        density_at: Robots per free cell at ``reverses_at`` (or at ``largest``).
        inconclusive_at: Sizes whose comparison is inconclusive
            (:data:`experiments.analysis.verdicts.INCONCLUSIVE`).
        same_at: Sizes with no detectable difference (the CI excludes meaningful effects).
    """

    series: str
    faster_at: tuple[int, ...]
    slower_at: tuple[int, ...]
    reverses_at: int | None
    largest: int
    density_at: float
    inconclusive_at: tuple[int, ...] = ()
    same_at: tuple[int, ...] = ()

    @property
    def text(self) -> str:
        """The answer in words: where the treatment is faster, slower, inconclusive, and
        whether its advantage turns into a loss in a larger team."""
        parts = [
            f"{words} at {_robots(sizes)}"
            for words, sizes in (
                ("faster", self.faster_at),
                ("slower", self.slower_at),
                (verdicts.INCONCLUSIVE, self.inconclusive_at),
                (verdicts.NO_DIFFERENCE, self.same_at),
            )
            if sizes
        ]
        density = f"{self.density_at:.3g} robots per free cell"
        if self.reverses_at is not None:
            parts.append(
                f"the advantage reverses at {_robots((self.reverses_at,))} ({density}): "
                "faster in a smaller team, significantly slower in this one"
            )
        elif self.faster_at:
            parts.append(
                f"no larger team is significantly slower, up to {_robots((self.largest,))} "
                f"({density}): the advantage does not reverse"
            )
        else:
            parts.append(f"never significantly faster up to {_robots((self.largest,))}")
        return "; ".join(parts)


def _robots(sizes: Sequence[int]) -> str:
    """``"1 robot"``, ``"4 and 16 robots"``, ``"1, 4 and 16 robots"``."""
    words = [str(size) for size in sizes]
    listed = words[0] if len(words) == 1 else f"{', '.join(words[:-1])} and {words[-1]}"
    return f"{listed} robot" + ("" if list(sizes) == [1] else "s")


def reversals(table: pd.DataFrame) -> list[Reversal]:
    """The reversal answer of every series of a :func:`reversal_table`."""
    answers = []
    if table.empty:
        return answers
    for name, rows in table.groupby("series", sort=False):
        rows = rows.sort_values("n_robots")
        sizes = rows["n_robots"].astype(int)
        faster = tuple(int(n) for n in sizes[rows["verdict"] == "faster"])
        slower = tuple(int(n) for n in sizes[rows["verdict"] == "slower"])
        inconclusive = tuple(int(n) for n in sizes[rows["verdict"] == verdicts.INCONCLUSIVE])
        same = tuple(int(n) for n in sizes[rows["verdict"] == verdicts.NO_DIFFERENCE])
        after = [n for n in slower if faster and n > min(faster)]
        reverses = after[0] if after else None
        at = rows[sizes == (reverses if reverses is not None else int(sizes.max()))].iloc[0]
        answers.append(
            Reversal(str(name), faster, slower, reverses, int(sizes.max()), float(at["density"]),
                     inconclusive, same)
        )  # fmt: skip
    return answers


def interference_table(episodes: pd.DataFrame, series: Sequence[Series]) -> pd.DataFrame:
    """Every interference figure's mean per robot-step, per series, policy and team size.

    Returns:
        One row per point: ``series``, ``policy``, ``n_robots``, ``density``, ``episodes``
        and the mean of every share of :data:`experiments.episodes.interference.SHARES`, plus
        ``goal_crowding_per_robot`` (robots near a goal per step, over the team size).
    """
    from experiments.episodes import interference

    rows = []
    for one in series:
        for policy, labels in one.labels.items():
            for size in sorted(labels):
                chosen = episodes[episodes["label"] == labels[size]]
                row = {"series": one.name, "policy": policy, "n_robots": size,
                       "density": one.density[size], "episodes": len(chosen)}  # fmt: skip
                for name in interference.SHARES:
                    row[name] = float(chosen[name].mean()) if len(chosen) else float("nan")
                crowding = chosen[interference.CROWDING] if len(chosen) else pd.Series([np.nan])
                row["goal_crowding_per_robot"] = float(crowding.mean()) / size
                rows.append(row)
    return pd.DataFrame(rows)


def interference_steps(
    episodes: pd.DataFrame, series: Sequence[Series], shares: Sequence[str] = TESTED_SHARES
) -> pd.DataFrame:
    """Each share at each team size against the next smaller size of the same series and
    policy, on seed-matched pairs (Wilcoxon signed-rank; Holm over the size steps of one
    share of one policy in one series).

    Returns:
        One row per series, policy, share and size step: ``series``, ``policy``, ``share``,
        ``size``, ``next``, ``mean`` and ``mean_next`` (shares of robot-steps),
        ``difference`` (Hodges–Lehmann per-seed difference next − size, the signed-rank
        test's own estimate: a share is often 0 with one robot, so no ratio), ``p``,
        ``p_holm`` and ``verdict`` (``"more"`` or ``"less"`` at the larger size where
        significant, else ``"not significant"``).
    """
    rows = []
    for one in series:
        for policy, labels in one.labels.items():
            sizes = sorted(labels)
            for share in shares:
                for size, following in zip(sizes, sizes[1:], strict=False):
                    pairs = _paired(episodes, labels[following], labels[size], share).dropna()
                    if pairs.empty:
                        continue
                    x, y = pairs["x"].to_numpy(), pairs["y"].to_numpy()
                    _, p, _ = stats.wilcoxon_signed_rank(x, y)
                    rows.append(
                        {"series": one.name, "policy": policy, "share": share, "size": size,
                         "next": following, "mean": float(y.mean()), "mean_next": float(x.mean()),
                         "difference": ranks.hodges_lehmann(x - y), "p": p}
                    )  # fmt: skip
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    family = table.groupby(["series", "policy", "share"], sort=False)["p"]
    table["p_holm"] = family.transform(lambda p: stats.holm(list(p)))
    table["verdict"] = [
        "not significant" if not p < stats.ALPHA or d == 0 else ("more" if d > 0 else "less")
        for d, p in zip(table["difference"], table["p_holm"], strict=True)
    ]
    return table
