"""How a team's time changes with its size: the fastest size, and where more robots slow it.

Every team size of a study runs on the same replicate seeds, so the analysis works on the
seed × size table of a policy's steps: the fastest size is the one of least median, its
bootstrap CI comes from resampling whole seeds (rows, so each resample keeps the pairing),
and consecutive sizes are compared with the paired test of
:func:`experiments.analysis.stats.compare` (Holm over the consecutive pairs): adding robots
"starts to slow the team" at the first size whose successor is significantly slower.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from experiments.analysis import stats
from experiments.analysis.stats import BOOTSTRAP_SEED


@dataclass(frozen=True)
class TeamSizeAnalysis:
    """One policy's steps against team size.

    Attributes:
        series: The policy (the other coordinates of the points).
        fastest: Team size of least median.
        fastest_low, fastest_high: Bootstrap 95 % CI of the fastest size.
        fastest_share: Share of bootstrap resamples in which ``fastest`` is fastest.
        seeds: Seeds every size has (the rows resampled).
        steps: One row per consecutive pair of sizes: ``size``, ``next``, ``median``,
            ``median_next``, ``ratio`` (with ``ratio_ci_low``/``ratio_ci_high``), ``p`` and
            ``p_holm``.
        slows_after: The first size whose successor is significantly slower (Holm
            p < 0.05, ratio > 1), or None.
        truncated_sizes: Sizes left out because an episode of theirs was truncated (its
            steps are the horizon, not a time).
    """

    series: str
    fastest: int
    fastest_low: int
    fastest_high: int
    fastest_share: float
    seeds: int
    steps: pd.DataFrame
    slows_after: int | None
    truncated_sizes: tuple[int, ...] = ()


def seed_table(episodes: pd.DataFrame, labels: dict[int, str], metric: str) -> pd.DataFrame:
    """Seeds × team sizes of ``metric``; only seeds that every size has."""
    columns = {}
    for size, label in sorted(labels.items()):
        rows = episodes[episodes["label"] == label]
        columns[size] = rows.set_index("seed")[metric].astype(float)
    return pd.DataFrame(columns).dropna()


def fastest_size(
    table: pd.DataFrame, *, n_resamples: int = 2000, seed: int = BOOTSTRAP_SEED
) -> tuple[int, int, int, float]:
    """``(fastest, low, high, share)``: the size of least median steps, the 2.5 and 97.5
    percentiles of the fastest size over seeded bootstrap resamples of whole seeds, and
    the share of resamples in which it is the fastest."""
    sizes = np.asarray(table.columns, dtype=int)
    values = table.to_numpy(dtype=float)
    fastest = int(sizes[np.argmin(np.median(values, axis=0))])
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, len(values), size=(n_resamples, len(values)))
    medians = np.median(values[rows], axis=1)  # (n_resamples, sizes)
    chosen = sizes[np.argmin(medians, axis=1)]
    order = np.sort(chosen)
    low = int(order[int(0.025 * (n_resamples - 1))])
    high = int(order[int(np.ceil(0.975 * (n_resamples - 1)))])
    return fastest, low, high, float(np.mean(chosen == fastest))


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
    fastest, low, high, share = fastest_size(table)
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
    steps["p_holm"] = stats.holm(steps["p"].tolist())
    slower = steps[(steps["ratio"] > 1) & (steps["p_holm"] < stats.ALPHA)]
    slows_after = int(slower["size"].iloc[0]) if len(slower) else None
    return TeamSizeAnalysis(series, fastest, low, high, share, len(table), steps, slows_after)
