"""Stored results as pandas tables: per-episode rows, per-configuration summaries,
comparisons with the baseline, and tidy long exports (CSV, and Parquet with pyarrow)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from experiments.analysis import stats, verdicts
from experiments.episodes.episode import EpisodeRecord
from experiments.episodes.team import team_label
from experiments.studies.spec import Study, coordinate_text
from experiments.studies.store import ResultStore
from stigmergy.counters import COUNTERS, Counter

#: Counters a summary shows beside the study's metric: the paper's moves and turns.
SUMMARY_COUNTERS = (COUNTERS[Counter.MOVES], COUNTERS[Counter.TURNS])


@dataclass
class Results:
    """A study with its stored episodes.

    Attributes:
        study: The study.
        episodes: One row per stored episode of the study (see :func:`episode_frame`).
        records: Those episodes' records by key.
        missing: Episodes of the study not stored yet.
    """

    study: Study
    episodes: pd.DataFrame
    records: dict[str, EpisodeRecord]
    missing: int


def load(results: str | Path, study: str | None = None) -> Results:
    """Read a study (the latest by default) and its stored episodes from a results folder."""
    with ResultStore(results, read_only=True) as store:
        chosen = store.study(study)
        members = store.members(chosen)
        records = store.records(m["key"] for m in members if m["stored"])
    frame = episode_frame(chosen, members, records)
    missing = sum(not m["stored"] for m in members)
    return Results(chosen, frame, records, missing)


def load_results(results: str | Path, study: str | None = None) -> pd.DataFrame:
    """One row per stored episode of a study: coordinates, parameters and figures."""
    return load(results, study).episodes


def episode_frame(
    study: Study, members: list[dict[str, Any]], records: dict[str, EpisodeRecord]
) -> pd.DataFrame:
    rows = []
    for member in members:
        record = records.get(member["key"])
        if record is None:
            continue
        point = study.point(member["label"])
        rows.append(
            {"study": study.name, "label": member["label"]}
            | _coordinate_cells(point.coords)
            | {
                "replicate": member["replicate"],
                "seed": record.seed,
                "key": record.key,
                "n_robots": record.n_robots,
                "team": team_label(record.team),
                "truncated": record.truncated,
            }
            | record.metrics()
            | {"wall_time_s": record.wall_time_s}
        )
    frame = pd.DataFrame(rows)
    if not frame.empty:
        order = {p.label: i for i, p in enumerate(study.points)}
        frame = frame.sort_values(["label", "replicate"], key=_by(order)).reset_index(drop=True)
    return frame


def _coordinate_cells(coords: dict[str, Any]) -> dict[str, Any]:
    """``coord.<dim>`` columns; a table-valued coordinate (a policy with parameters) as
    text, so that every column holds one type (Parquet needs it)."""
    return {
        f"coord.{k}": coordinate_text(v) if isinstance(v, dict | list) else v
        for k, v in coords.items()
    }


def _by(order: dict[str, int]) -> Any:
    return lambda column: column.map(order) if column.name == "label" else column


def summary_table(results: Results, metrics: tuple[str, ...] | None = None) -> pd.DataFrame:
    """Per configuration: episodes, completion rate, and median, IQR, mean and 95 % CI
    of each metric (the study's metric first, then efficiency, moves and turns)."""
    study, frame = results.study, results.episodes
    metrics = metrics or tuple(
        dict.fromkeys((study.metric, "steps", "efficiency", *SUMMARY_COUNTERS))
    )
    rows = []
    for point in study.points:
        episodes = frame[frame["label"] == point.label] if not frame.empty else frame
        row: dict[str, Any] = {"label": point.label} | _coordinate_cells(point.coords)
        row["episodes"] = len(episodes)
        row["completion_rate"] = stats.completion_rate(
            episodes["completed"].astype(bool) if len(episodes) else []
        )
        for metric in metrics:
            summary = stats.summarise(episodes[metric] if len(episodes) else [])
            row |= {
                f"{metric}_median": summary.median,
                f"{metric}_iqr": summary.iqr,
                f"{metric}_mean": summary.mean,
                f"{metric}_ci_low": summary.ci_low,
                f"{metric}_ci_high": summary.ci_high,
            }
        rows.append(row)
    return pd.DataFrame(rows)


def comparison_table(results: Results) -> pd.DataFrame:
    """Every non-baseline configuration against its baseline on the study's metric, paired
    on seeds where they share them (:func:`experiments.analysis.stats.compare`): the test,
    whether it ranked per-seed log-ratios (``on_ratios``; differences where a value is not
    positive), its p-value and the Holm-adjusted one over the family, the Hodges–Lehmann
    ratio with the CI the test inverts, A12 with its CI and magnitude, the n a test needs
    to detect the effect shown, and ``underpowered`` where the difference is not
    significant and n is below that."""
    study, frame = results.study, results.episodes
    pairs = []
    for point in study.points:
        baseline = study.baseline_of(point)
        if baseline is not None and baseline.label != point.label and not frame.empty:
            pairs.append((point.label, baseline.label))
    return _comparisons(frame, pairs, study.metric)


def pairwise_table(
    results: Results, dim: str, leave_out: frozenset[frozenset[str]] = frozenset()
) -> pd.DataFrame:
    """Each value of ``dim`` against each earlier value, every other coordinate equal,
    leaving out the pairs :func:`comparison_table` already makes and those of
    ``leave_out`` (pairs of labels, either way round) (one Holm family).

    For a scaling study of ``reactive, memory_only, stigmergic`` against ``reactive``,
    this is ``stigmergic`` against ``memory_only`` at every team size.
    """
    study, frame = results.study, results.episodes
    if frame.empty or dim not in study.dims:
        return pd.DataFrame()
    groups: dict[str, list] = {}
    for point in study.points:
        rest = {k: v for k, v in point.coords.items() if k != dim}
        groups.setdefault(repr(sorted(rest.items())), []).append(point)
    pairs = []
    for members in groups.values():
        for index, later in enumerate(members):
            for earlier in members[:index]:
                baseline = study.baseline_of(later)
                if baseline is None or baseline.label != earlier.label:
                    pairs.append((later.label, earlier.label))
    return _comparisons(frame, _without(pairs, leave_out), study.metric)


def _without(
    pairs: list[tuple[str, str]], leave_out: frozenset[frozenset[str]]
) -> list[tuple[str, str]]:
    return [pair for pair in pairs if frozenset(pair) not in leave_out]


def pair_set(table: pd.DataFrame) -> frozenset[frozenset[str]]:
    """The pairs of labels a comparison table compares, each either way round."""
    if table.empty:
        return frozenset()
    return frozenset(
        frozenset(pair) for pair in zip(table["label"], table["baseline"], strict=True)
    )


def control_table(
    results: Results, leave_out: frozenset[frozenset[str]] = frozenset()
) -> pd.DataFrame:
    """Each control of :data:`agents.CONTROLS` against the policy it removes one mechanism
    from, every other coordinate equal (one Holm family): an ablation study's answer to
    "what does each component add". For ``no_recruitment`` and ``stigmergic`` at the same
    team size and layout, ``no_recruitment`` against ``stigmergic``. Pairs of ``leave_out``
    (either way round) are left out."""
    import agents

    study, frame = results.study, results.episodes
    if frame.empty or "policy" not in study.dims:
        return pd.DataFrame()

    def where(coords: dict[str, Any]) -> str:
        return repr(sorted(coords.items()))

    labels = {where(point.coords): point.label for point in study.points}
    pairs = []
    for point in study.points:
        policy = point.coords["policy"]
        if isinstance(policy, str) and policy in agents.CONTROLS:
            base = labels.get(where({**point.coords, "policy": agents.CONTROLS[policy][0]}))
            if base is not None:
                pairs.append((point.label, base))
    return _comparisons(frame, _without(pairs, leave_out), study.metric)


def declared_table(results: Results) -> pd.DataFrame:
    """The comparisons the spec declares (``[[compare]]``), with a ``family`` column and
    Holm within each family, as :func:`comparison_table` otherwise; empty for a spec that
    declares none."""
    study, frame = results.study, results.episodes
    if frame.empty or not study.comparisons:
        return pd.DataFrame()
    families: dict[str, list[tuple[str, str]]] = {}
    for family, label, against in study.declared_pairs():
        families.setdefault(family, []).append((label, against))
    parts = []
    for family, pairs in families.items():
        table = _comparisons(frame, pairs, study.metric)
        table.insert(0, "family", family)
        parts.append(table)
    return pd.concat(parts, ignore_index=True)


def _comparisons(frame: pd.DataFrame, pairs: list[tuple[str, str]], metric: str) -> pd.DataFrame:
    rows = []
    for label, baseline in pairs:
        ours = frame[frame["label"] == label]
        theirs = frame[frame["label"] == baseline]
        x, y = ours[metric].to_numpy(dtype=float), theirs[metric].to_numpy(dtype=float)
        result = stats.compare(x, y, ours["seed"].to_numpy(), theirs["seed"].to_numpy())
        rows.append(
            {
                "label": label,
                "baseline": baseline,
                "metric": metric,
                "test": result.test,
                "method": result.method,
                "on_ratios": result.on_ratios,
                "n": result.n,
                "median": float(np.median(x)) if len(x) else float("nan"),
                "median_baseline": float(np.median(y)) if len(y) else float("nan"),
                "statistic": result.statistic,
                "p": result.p,
                "ratio": result.ratio,
                "ratio_ci_low": result.ratio_low,
                "ratio_ci_high": result.ratio_high,
                "a12": result.a12,
                "a12_ci_low": result.a12_low,
                "a12_ci_high": result.a12_high,
                "effect": stats.effect_magnitude(result.a12),
                "n_needed": result.n_needed,
                "underpowered": result.underpowered,
            }
        )
    table = pd.DataFrame(rows)
    if not table.empty:
        table.insert(table.columns.get_loc("p") + 1, "p_holm", stats.holm(table["p"].tolist()))
        # A significant difference was detected, whatever the power estimate says.
        table["underpowered"] &= ~(table["p_holm"] < stats.ALPHA)
        table["verdict"] = [
            verdicts.row_verdict(row, metric) for row in table.itertuples(index=False)
        ]
    return table


@dataclass(frozen=True)
class Family:
    """One Holm family of a report's comparisons.

    Attributes:
        name: How the report names it (``"against the baseline"``, ``"declared: main"``).
        title: The sentence opening its table (``"Against the baseline"``).
        table: Its rows, as :func:`comparison_table` returns them, Holm within the family.
        export: The name of its CSV file in ``tables/``.
    """

    name: str
    title: str
    table: pd.DataFrame
    export: str


def comparison_families(results: Results) -> list[Family]:
    """Every comparison a report makes, each pair of configurations in one family only.

    A spec that declares comparisons gets those families and nothing else. Otherwise:
    each configuration against its baseline, then each control against the policy it
    ablates (pairs the first family holds left out), then policy against policy (pairs
    either earlier family holds left out). Empty families are dropped.
    """
    if results.study.comparisons:
        table = declared_table(results)
        if table.empty:
            return []
        return [
            Family(f"declared: {name}", f"Family `{name}`",
                   rows.drop(columns="family").reset_index(drop=True), "declared")
            for name, rows in table.groupby("family", sort=False)
        ]  # fmt: skip
    baseline = comparison_table(results)
    taken = pair_set(baseline)
    controls = control_table(results, leave_out=taken)
    taken |= pair_set(controls)
    pairwise = pairwise_table(results, "policy", leave_out=taken)
    families = [
        Family("against the baseline", "Against the baseline", baseline, "comparison"),
        Family("control against the policy it ablates",
               "Each control against the policy it ablates", controls, "controls"),
        Family("policy against policy", "Policy against policy", pairwise, "pairwise_policies"),
    ]  # fmt: skip
    return [family for family in families if not family.table.empty]


def family_rows(families: list[Family]) -> dict[frozenset[str], tuple[Family, Any]]:
    """Each compared pair of labels (either way round) → its family and table row."""
    found: dict[frozenset[str], tuple[Family, Any]] = {}
    for family in families:
        for row in family.table.itertuples(index=False):
            found.setdefault(frozenset((row.label, row.baseline)), (family, row))
    return found


def interference_table(results: Results) -> pd.DataFrame:
    """Per configuration, the mean over its episodes of every figure of
    :mod:`experiments.episodes.interference` (shares of robot-steps, goal crowding, delivery
    times)."""
    from experiments.episodes import interference

    frame = results.episodes
    rows = []
    for point in results.study.points:
        episodes = frame[frame["label"] == point.label] if not frame.empty else frame
        row: dict[str, Any] = {"label": point.label, "episodes": len(episodes)}
        for name in interference.FIGURES:
            present = len(episodes) and name in episodes
            row[name] = float(episodes[name].mean()) if present else float("nan")
        rows.append(row)
    return pd.DataFrame(rows)


def policy_counter_table(results: Results) -> pd.DataFrame:
    """Per configuration whose robots count anything themselves
    (:attr:`~experiments.episodes.episode.RobotRecord.policy_counters`), each policy counter
    summed over every robot of every episode, and the episodes it comes from."""
    frame = results.episodes
    rows = []
    for point in results.study.points:
        episodes = frame[frame["label"] == point.label] if not frame.empty else frame
        totals: dict[str, int] = {}
        for key in episodes["key"] if len(episodes) else ():
            for robot in results.records[key].robots:
                for name, value in robot.policy_counters.items():
                    totals[name] = totals.get(name, 0) + value
        if totals:
            rows.append({"label": point.label, "episodes": len(episodes), **totals})
    return pd.DataFrame(rows)


def long_frame(results: Results) -> pd.DataFrame:
    """Tidy long form: one row per (episode, robot, figure); ``robot`` is ``"team"`` for
    the team's totals and ``robot_i`` for one robot's counters."""
    rows = []
    coords = [c for c in results.episodes.columns if c.startswith("coord.")]
    for episode in results.episodes.to_dict("records"):
        base = {c: episode[c] for c in ("label", *coords, "replicate", "seed", "key")}
        record = results.records[episode["key"]]
        for name, value in record.metrics().items():
            rows.append(base | {"robot": "team", "metric": name, "value": value})
        for robot in record.robots:
            for name in (*COUNTERS, "deliveries"):
                value = float(getattr(robot, name))
                rows.append(base | {"robot": robot.robot_id, "metric": name, "value": value})
    return pd.DataFrame(rows)


def deliveries_frame(results: Results) -> pd.DataFrame:
    """One row per delivery: label, replicate, step, robot index and item type (1 A, 2 B)."""
    rows = [
        {
            "label": e.label,
            "replicate": e.replicate,
            "key": e.key,
            "step": step,
            "robot": robot,
            "item": item,
        }  # fmt: skip
        for e in results.episodes.itertuples(index=False)
        for step, robot, item in results.records[e.key].deliveries
    ]
    return pd.DataFrame(rows, columns=["label", "replicate", "key", "step", "robot", "item"])


def export(results: Results, folder: str | Path) -> list[Path]:
    """Write the episodes, tidy long records, deliveries, summary and comparison tables as
    CSV (and Parquet when pyarrow is installed). Returns the files written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    chosen = comparison_families(results)
    families = {family.export: family.table for family in chosen}
    every = [family.table.assign(family=family.name) for family in chosen]
    tables = {
        "episodes": results.episodes,
        "records_long": long_frame(results),
        "deliveries": deliveries_frame(results),
        "summary": summary_table(results),
        # Each pair in one family only, as the report shows them (comparison_families).
        "comparison": families.get("comparison", pd.DataFrame()),
        "pairwise_policies": families.get("pairwise_policies", pd.DataFrame()),
        "controls": families.get("controls", pd.DataFrame()),
        "declared": declared_table(results),
        "comparisons": pd.concat(every, ignore_index=True) if every else pd.DataFrame(),
        "interference": interference_table(results),
        "policy_counters": policy_counter_table(results),
    }
    written = []
    parquet = _has_pyarrow()
    for name, table in tables.items():
        written.append(folder / f"{name}.csv")
        table.to_csv(written[-1], index=False)
        if parquet and name in ("episodes", "records_long", "deliveries"):
            written.append(folder / f"{name}.parquet")
            table.to_parquet(written[-1], index=False)
    return written


def _has_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True
