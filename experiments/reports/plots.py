"""Figures of a study, written as PNG files.

Figures are built on :class:`matplotlib.figure.Figure` directly, never through pyplot,
so nothing here chooses a process-wide backend or keeps figures alive: it works headless
and inside worker processes alike.
"""

from __future__ import annotations

import hashlib
import re
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from experiments.analysis import stats
from experiments.analysis.tables import Results
from stigmergy.constants import StateChannel
from stigmergy.counters import COUNTER_SPECS

METRIC_TITLES = {
    "steps": "steps to completion",
    "efficiency": "deliveries per 1000 robot-steps",
    "delivered_share": "share of targets delivered",
    "completed": "completion rate",
} | {spec.name: f"{spec.description} (team total)" for spec in COUNTER_SPECS}


#: Characters a figure's or table's file name may hold on every file system.
PORTABLE = re.compile(r"[^A-Za-z0-9._-]")
#: Legend entries drawn inside the axes; more go beside them.
INSIDE_LEGEND = 6


def file_name(label: str) -> str:
    """``label`` as a portable file name part: only ``[A-Za-z0-9._-]``.

    A label that is already portable is kept as it is; any other has each other character
    replaced by ``-`` and a digest of the whole label appended, so that two labels never
    share a name (``module:Class`` and ``module-Class`` differ) and the same label always
    gets the same one.
    """
    cleaned = PORTABLE.sub("-", label)
    if cleaned == label and label not in ("", ".", ".."):
        return label
    digest = hashlib.sha256(label.encode("utf-8")).hexdigest()[:8]
    return f"{cleaned.strip('.-') or 'x'}-{digest}"


def _save(figure: Figure, path: Path) -> Path:
    path = path.with_name(file_name(path.stem) + path.suffix)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110, bbox_inches="tight")
    return path


def place_legend(ax: Any, *, title: str | None = None, fontsize: float = 8) -> Any:
    """A legend of ``ax``'s series that stays inside the figure: in the axes' best corner
    for a few entries, to the right of the axes (in as many columns as it takes to stay
    about as tall as them) for more. :func:`_save` crops to ``bbox_inches="tight"``, which
    takes in a legend outside the axes. Returns the legend (None without labelled series)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    if len(handles) <= INSIDE_LEGEND:
        return ax.legend(fontsize=fontsize, title=title, title_fontsize=fontsize)
    columns = -(-len(handles) // 14)
    legend = ax.legend(
        handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
        ncols=columns, fontsize=fontsize, title=title, title_fontsize=fontsize,
    )  # fmt: skip
    # Constrained layout shrinks the axes until the legend beside them fits in the figure;
    # the figure widens by about the legend's width so that they keep theirs.
    width, height = ax.figure.get_size_inches()
    ax.figure.set_size_inches(width + 2.8 * columns, height)
    ax.figure.set_layout_engine("constrained")
    return legend


def _values(results: Results, label: str, metric: str) -> np.ndarray:
    frame = results.episodes
    if frame.empty:
        return np.array([])
    return frame.loc[frame["label"] == label, metric].to_numpy(dtype=float)


def _series_name(coords: dict[str, Any], without: str) -> str:
    rest = {k: v for k, v in coords.items() if k != without}
    return ", ".join(f"{v}" if k in ("policy", "variant") else f"{k}={v}" for k, v in rest.items())


def scaling_plot(results: Results, path: Path, x: str = "n_robots") -> Path:
    """Steps to completion and per-robot efficiency against team size: median with its
    bootstrap 95 % CI (the statistic the team-size analysis compares), one line per other
    coordinate (the policy)."""
    from experiments.studies.precision import median_interval

    lines: dict[str, list[tuple[float, Any]]] = {}
    for point in results.study.points:
        if x in point.coords:
            name = _series_name(point.coords, x) or "all"
            lines.setdefault(name, []).append((point.coords[x], point.label))
    figure = Figure(figsize=(10, 4))
    axes = figure.subplots(1, 2)
    for ax, metric in zip(axes, ("steps", "efficiency"), strict=True):
        for name, members in lines.items():
            members.sort()
            sizes, medians, lows, highs = [], [], [], []
            for size, label in members:
                values = _values(results, label, metric)
                if values.size:
                    median, low, high = median_interval(values)
                    sizes.append(size)
                    medians.append(median)
                    lows.append(median - low)
                    highs.append(high - median)
            ax.errorbar(sizes, medians, yerr=[lows, highs], marker="o", capsize=3, label=name)
        ax.set_xscale("log", base=2)
        ax.set_xticks(sorted({s for m in lines.values() for s, _ in m}))
        ax.get_xaxis().set_major_formatter("{x:.0f}")
        ax.set_xlabel("robots in the team")
        ax.set_ylabel(METRIC_TITLES[metric] + " (median, 95 % CI)")
        ax.grid(alpha=0.3)
    if len(lines) > 1:
        place_legend(axes[-1])
    figure.suptitle(f"{results.study.name}: scaling with team size (median over seeds, 95 % CI)")
    return _save(figure, path)


def box_plots(results: Results, path: Path, metric: str | None = None) -> Path:
    """One box of ``metric`` (the study's by default) per configuration; baselines grey."""
    metric = metric or results.study.metric
    labels = [p.label for p in results.study.points]
    data = [_values(results, label, metric) for label in labels]
    figure = Figure(figsize=(max(5.0, 0.6 * len(labels) + 2), 4.5))
    ax = figure.subplots()
    boxes = ax.boxplot([d if d.size else [np.nan] for d in data], showmeans=True, patch_artist=True)
    baselines = {
        b.label for p in results.study.points if (b := results.study.baseline_of(p)) is not None
    }
    for box, label in zip(boxes["boxes"], labels, strict=True):
        box.set_facecolor("0.8" if label in baselines else "white")
    ax.set_xticks(range(1, len(labels) + 1), labels, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel(f"{METRIC_TITLES.get(metric, metric)}\n(line: median, box: quartiles, ▲: mean)")
    ax.set_title(f"{results.study.name}: {METRIC_TITLES.get(metric, metric)} per configuration")
    ax.grid(axis="y", alpha=0.3)
    return _save(figure, path)


def heatmap(
    results: Results,
    path: Path,
    x: str,
    y: str,
    metric: str | None = None,
    fixed: dict[str, Any] | None = None,
) -> Path:
    """Median of ``metric`` over two swept dimensions, the others held at ``fixed``."""
    metric = metric or results.study.metric
    fixed = fixed or {}
    points = [
        p for p in results.study.points if all(p.coords.get(k) == v for k, v in fixed.items())
    ]
    xs = list(dict.fromkeys(p.coords[x] for p in points))
    ys = list(dict.fromkeys(p.coords[y] for p in points))
    grid = np.full((len(ys), len(xs)), np.nan)
    for p in points:
        values = _values(results, p.label, metric)
        if values.size:
            grid[ys.index(p.coords[y]), xs.index(p.coords[x])] = np.median(values)
    figure = Figure(figsize=(1.1 * len(xs) + 3, 0.8 * len(ys) + 2.5))
    ax = figure.subplots()
    image = ax.imshow(grid, cmap="viridis", aspect="auto", origin="lower")
    for (row, col), value in np.ndenumerate(grid):
        if not np.isnan(value):
            ax.text(col, row, f"{value:.4g}", ha="center", va="center", color="w", fontsize=8)
    ax.set_xticks(range(len(xs)), [str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [str(v) for v in ys])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    figure.colorbar(image, ax=ax, label=f"median {METRIC_TITLES.get(metric, metric)}")
    title = ", ".join(f"{k}={v}" for k, v in fixed.items())
    ax.set_title(
        f"{results.study.name}: median {METRIC_TITLES.get(metric, metric)}"
        + (f" ({title})" if title else "")
    )
    return _save(figure, path)


def collection_curves(results: Results, path: Path, labels: Sequence[str] | None = None) -> Path:
    """Mean share of targets delivered against time, one curve per configuration: colour
    by the last swept dimension (the team size in a scaling study), line style by the rest."""
    study = results.study
    points = [p for p in study.points if labels is None or p.label in labels]
    frame = results.episodes
    episodes = {
        p.label: [results.records[k] for k in frame.loc[frame["label"] == p.label, "key"]]
        for p in points
    } if not frame.empty else {}  # fmt: skip
    horizon = max((r.steps for rs in episodes.values() for r in rs), default=1)
    steps = np.linspace(0, horizon, 400)
    last = study.dims[-1] if study.dims else None
    colours = list(dict.fromkeys(str(p.coords.get(last)) for p in points))
    styles = list(dict.fromkeys(_series_name(p.coords, last or "") for p in points))
    figure = Figure(figsize=(7, 4.5))
    ax = figure.subplots()
    for point in points:
        records = episodes.get(point.label, [])
        if not records:
            continue
        shares = [
            np.searchsorted([d[0] for d in r.deliveries], steps, side="right") / r.n_targets
            for r in records
        ]
        colour = f"C{colours.index(str(point.coords.get(last))) % 10}"
        style = ("-", "--", ":", "-.")[styles.index(_series_name(point.coords, last or "")) % 4]
        ax.plot(steps, np.mean(shares, axis=0), color=colour, linestyle=style)
    ax.set_xlabel("step")
    ax.set_ylabel("share of targets delivered (mean over seeds)")
    ax.set_xlim(0, horizon)
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    if ax.lines:
        _curve_legend(ax, last, colours, styles)
    ax.set_title(f"{study.name}: collection curves (mean over seeds)")
    return _save(figure, path)


def _curve_legend(ax: Any, last: str | None, colours: list[str], styles: list[str]) -> None:
    """The collection curves' key beside the axes: a colour per value of the last swept
    dimension, a line style per combination of the others (when there are several)."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=f"C{i % 10}", label=f"{last}={value}" if last else value)
               for i, value in enumerate(colours)]  # fmt: skip
    if len(styles) > 1:
        handles += [Line2D([], [], color="0.3", linestyle=("-", "--", ":", "-.")[i % 4],
                           label=name) for i, name in enumerate(styles)]  # fmt: skip
    columns = -(-len(handles) // 14)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              ncols=columns, fontsize=7)  # fmt: skip
    ax.figure.set_layout_engine("constrained")


def pheromone_snapshot(env: Any, path: Path, title: str = "") -> Path:
    """Every robot's pheromone field at the env's current step, summed, with the arena's
    obstacles (grey), goals (squares), resources left (dots; green A, blue B) and robots
    (triangles); beside it one small panel per robot's own field (at most 8)."""
    fields = np.asarray(env.pheromone_fields(), dtype=float)  # (n_robots, H, W)
    state = np.asarray(env.state())[:, 1:-1, 1:-1]  # (channels, H, W), walls cut off
    solid = state[StateChannel.SOLID] > 0
    goals, resources = state[StateChannel.GOAL], state[StateChannel.RESOURCE]
    robots = state[StateChannel.ROBOT]
    panels = min(len(fields), 8) if len(fields) > 1 else 0
    columns = (panels + 1) // 2
    figure = Figure(figsize=(5.5 + 1.8 * columns, 4.8), layout="constrained")
    grid = figure.add_gridspec(2, 1 + columns, width_ratios=[3.0] + [1.0] * columns)
    ax = figure.add_subplot(grid[:, 0])
    image = _draw_field(ax, fields.sum(axis=0), solid, goals, resources)
    rows, cols = np.nonzero(robots)
    ax.scatter(cols, rows, s=40, marker="^", c="w", edgecolors="k", linewidths=0.5, label="robot")
    figure.colorbar(image, ax=ax, fraction=0.046, label="pheromone (all robots)")
    figure.suptitle(title or f"pheromone at step {env.world.state.step}", fontsize=9)
    for index in range(panels):
        small = figure.add_subplot(grid[index % 2, 1 + index // 2])
        _draw_field(small, fields[index], solid, goals, resources, marks=False)
        small.set_title(f"robot_{index}", fontsize=8)
    return _save(figure, path)


def _draw_field(ax: Any, field: np.ndarray, solid, goals, resources, marks: bool = True) -> Any:
    masked = np.ma.masked_where(solid, field)
    image = ax.imshow(masked, cmap="magma", interpolation="nearest")
    ax.imshow(
        np.ma.masked_where(~solid, solid), cmap=ListedColormap(["0.55"]), interpolation="nearest"
    )
    if marks:
        for code, colour in ((1, "tab:green"), (2, "tab:blue")):
            rows, cols = np.nonzero(goals == code)
            ax.scatter(cols, rows, s=10, marker="s", c=colour, label=f"goal {'AB'[code - 1]}")
            rows, cols = np.nonzero(resources == code)
            ax.scatter(cols, rows, s=14, marker="o", edgecolors="w", c=colour, linewidths=0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def interaction_plot(
    results: Results, path: Path, x: str, trace: str, metric: str | None = None
) -> Path:
    """Geometric mean of ``metric`` (the scale the design analysis fits) against the levels
    of ``x``, one line per level of ``trace``, with bootstrap 95 % CIs; any other swept
    dimension is averaged over. Parallel lines: no interaction; lines that diverge or
    cross: the effect of ``x`` depends on ``trace``."""
    metric = metric or results.study.metric
    frame = results.episodes
    points = results.study.points
    xs = list(dict.fromkeys(p.coords[x] for p in points))
    traces = list(dict.fromkeys(p.coords[trace] for p in points))
    figure = Figure(figsize=(max(5.5, 0.9 * len(xs) + 3), 4.5))
    ax = figure.subplots()
    for index, level in enumerate(traces):
        centres, lows, highs, positions = [], [], [], []
        for position, value in enumerate(xs):
            labels = [p.label for p in points if p.coords[x] == value and p.coords[trace] == level]
            values = frame.loc[frame["label"].isin(labels), metric].to_numpy(dtype=float)
            if not values.size or np.any(values <= 0):
                continue
            summary = stats.summarise(np.log(values))
            centre = np.exp(summary.mean)
            positions.append(position + 0.04 * (index - (len(traces) - 1) / 2))
            centres.append(centre)
            lows.append(centre - np.exp(summary.ci_low))
            highs.append(np.exp(summary.ci_high) - centre)
        ax.errorbar(
            positions, centres, yerr=[lows, highs], marker="o", capsize=3, label=f"{trace}={level}"
        )
    ticks = [str(v) for v in xs]
    slanted = sum(len(tick) for tick in ticks) > 60  # long names would run into each other
    ax.set_xticks(range(len(xs)), ticks, rotation=30 if slanted else 0,
                  ha="right" if slanted else "center")  # fmt: skip
    ax.set_xlabel(x)
    ax.set_ylabel(f"{METRIC_TITLES.get(metric, metric)} (geometric mean, 95 % CI)")
    ax.grid(alpha=0.3)
    place_legend(ax)
    ax.set_title(f"{results.study.name}: {x} × {trace} (geometric mean, 95 % CI)")
    return _save(figure, path)


def interference_plot(results: Results, path: Path, x: str = "n_robots") -> Path:
    """Interference against team size, one line per other coordinate (the policy): the
    shares of robot-steps spent seeing a robot as an obstacle, waiting, blocked by a robot,
    blocked by a wall and finding the goal; the robots crowding the goal per step; and the
    steps of the first, median and last delivery. Means with bootstrap 95 % CIs."""
    from experiments.episodes import interference

    panels = [(name, f"share of robot-steps {what}") for name, (_, what) in
              interference.SHARES.items()]  # fmt: skip
    panels.append((interference.CROWDING, "robots within 2 cells of a goal, per step"))
    panels += [(name, f"step of the {name.split('_')[0]} delivery")
               for name in interference.DELIVERY_TIMES]  # fmt: skip
    lines: dict[str, list[tuple[float, str]]] = {}
    for point in results.study.points:
        if x in point.coords:
            lines.setdefault(_series_name(point.coords, x) or "all", []).append(
                (point.coords[x], point.label)
            )
    figure = Figure(figsize=(16, 7.5), layout="constrained")
    axes = figure.subplots(2, 5).ravel()
    for ax, (metric, title) in zip(axes, panels, strict=False):
        for index, (name, members) in enumerate(lines.items()):
            sizes, means, errors = [], [], ([], [])
            for size, label in sorted(members):
                values = _values(results, label, metric) if metric in results.episodes else []
                summary = stats.summarise(np.asarray(values, dtype=float)[~np.isnan(values)])
                if summary.n:
                    sizes.append(size)
                    means.append(summary.mean)
                    errors[0].append(summary.mean - summary.ci_low)
                    errors[1].append(summary.ci_high - summary.mean)
            ax.errorbar(sizes, means, yerr=errors, marker="o", ms=3, capsize=2,
                        color=f"C{index % 10}", label=name)  # fmt: skip
        ax.set_xscale("log", base=2)
        ax.get_xaxis().set_major_formatter("{x:.0f}")
        ax.set_title(textwrap.fill(title, 30), fontsize=9)
        ax.set_xlabel("robots in the team", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    if len(lines) > 1:
        # Beside every panel, in the figure: constrained layout makes room for it.
        handles, labels = axes[0].get_legend_handles_labels()
        figure.legend(handles, labels, loc="outside right upper", fontsize=7,
                      ncols=-(-len(handles) // 24))  # fmt: skip
    figure.suptitle(
        f"{results.study.name}: interference and timing against team size "
        "(mean over seeds, 95 % CI)"
    )
    return _save(figure, path)
