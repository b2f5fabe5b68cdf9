"""The analyses a report is written from, shared by its tables and its headline."""

from __future__ import annotations

import dataclasses

from experiments.analysis import design, scaling
from experiments.analysis.tables import Results


def team_size_analyses(results: Results) -> list[scaling.TeamSizeAnalysis]:
    """One analysis per series of a study that sweeps ``n_robots`` over three or more sizes."""
    study = results.study
    if "n_robots" not in study.dims or results.episodes.empty:
        return []
    series: dict[str, dict[int, str]] = {}
    for point in study.points:
        rest = ", ".join(f"{v}" for k, v in point.coords.items() if k != "n_robots")
        series.setdefault(rest or "team", {})[int(point.coords["n_robots"])] = point.label
    analyses = []
    episodes = results.episodes
    truncated = set(episodes.loc[episodes["truncated"].astype(bool), "label"])
    for name, every in series.items():
        # A truncated episode's steps are the horizon, not a time: its size is left out.
        labels = {size: label for size, label in every.items() if label not in truncated}
        if len(labels) >= 3:
            analysis = scaling.analyse_team_sizes(episodes, labels, study.metric, name)
            if analysis is not None:
                left_out = tuple(sorted(set(every) - set(labels)))
                analyses.append(dataclasses.replace(analysis, truncated_sizes=left_out))
    return analyses


def design_analysis(results: Results) -> design.DesignAnalysis | None:
    """The factorial analysis of a study of two or more swept dimensions, else None.

    The points of an ``[invariant]`` control are left out: their episodes are the same in
    every cell, and fitted once per cell they would count as that many replicates.
    """
    study = results.study
    points = [p for p in study.points if not (study.invariant and study.invariant.holds(p.coords))]
    factors = design.swept_factors(study.dims, [p.coords for p in points])
    labels = {p.label for p in points}
    episodes = results.episodes
    if len(points) < len(study.points) and not episodes.empty:
        episodes = episodes[episodes["label"].isin(labels)]
    return design.analyse(episodes, factors, study.metric)
