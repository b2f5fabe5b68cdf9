"""Figures: portable file names, legends inside the picture, the statistic named."""

from __future__ import annotations

import re

import numpy as np
import pytest
from experiment_helpers import TINY_WORLD, WANDER
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from experiments.analysis import tables
from experiments.reports import plots, report
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore

SITTER = "experiment_helpers:Sitter"
PORTABLE = re.compile(r"^[A-Za-z0-9._-]+$")


def test_file_names_are_portable_distinct_and_deterministic():
    labels = ["heatmap_policy-experiment_helpers:Sitter",
              "heatmap_policy-experiment_helpers-Sitter",
              "a b/c", "box_plots", "..", "policy={policy = 'x'}"]  # fmt: skip
    names = [plots.file_name(label) for label in labels]
    assert all(PORTABLE.match(name) for name in names)
    assert len(set(names)) == len(names)
    assert names == [plots.file_name(label) for label in labels]
    assert plots.file_name("box_plots") == "box_plots"  # a portable name is kept


def legend_inside(figure: Figure) -> bool:
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    renderer = canvas.get_renderer()
    box = figure.bbox
    legends = [*figure.legends, *(ax.get_legend() for ax in figure.axes if ax.get_legend())]
    assert legends, "no legend"
    for legend in legends:
        extent = legend.get_window_extent(renderer)
        if not (extent.x0 >= box.x0 - 1 and extent.y0 >= box.y0 - 1
                and extent.x1 <= box.x1 + 1 and extent.y1 <= box.y1 + 1):  # fmt: skip
            return False
    return True


@pytest.mark.parametrize("series", [3, 18])
def test_a_legend_of_few_or_many_entries_stays_inside_the_figure(series):
    figure = Figure(figsize=(7, 4.5))
    ax = figure.subplots()
    for index in range(series):
        ax.plot(np.arange(5), np.arange(5) * index, label=f"evaporation_rate={index / 100}, x")
    plots.place_legend(ax)
    assert legend_inside(figure)


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """Two module:Class policies × two numeric dimensions (a heatmap per policy)."""
    folder = tmp_path_factory.mktemp("figures")
    table = {
        "name": "tiny-figures", "replicates": 2, "root_seed": 5,
        "baseline": {"policy": WANDER, "evaporation_rate": 0.0, "n_robots": 1},
        "team": WANDER, "world": TINY_WORLD | {"max_cycles": 300},
        "grid": {"policy": [SITTER, WANDER], "evaporation_rate": [0.0, 0.01],
                 "n_robots": [1, 2]},
    }  # fmt: skip
    with ResultStore(folder) as store:
        run_study(build_study(table), store, workers=1, progress=False)
    return tables.load(folder), folder


def test_figures_of_module_class_policies_have_portable_names(stored):
    results, folder = stored
    written = report.write_figures(results, folder / "out")
    heatmaps = [path for path in written if path.name.startswith("heatmap")]
    assert len(heatmaps) == 2
    for path in written:
        assert PORTABLE.match(path.name), path.name
        assert path.exists()


def test_curves_and_scaling_have_a_legend_inside_and_name_their_statistic(stored, monkeypatch):
    results, folder = stored
    drawn: list[Figure] = []
    save = plots._save
    monkeypatch.setattr(
        plots, "_save", lambda figure, path: drawn.append(figure) or save(figure, path)
    )
    plots.collection_curves(results, folder / "c" / "curves.png")
    plots.scaling_plot(results, folder / "c" / "scaling.png")
    plots.interaction_plot(results, folder / "c" / "interaction.png", "evaporation_rate", "policy")
    for figure in drawn:
        assert legend_inside(figure)
        words = " ".join(
            [figure.get_suptitle(), *(ax.get_title() for ax in figure.axes),
             *(ax.get_ylabel() for ax in figure.axes)]
        )  # fmt: skip
        assert re.search(r"\b(median|mean|geometric mean)\b", words), words
