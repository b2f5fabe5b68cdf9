"""The pheromone colour map: logarithmic, legible when faint, silent where there is none."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from stigmergy.ui import heatmap
from stigmergy.ui.viewer import LEGEND

LOW, HIGH = 1e-4, 30.0


def test_log_scale_maps_the_bounds_to_0_and_1_and_decades_evenly():
    levels = heatmap.log_scale(np.array([0.0, LOW, 1e-3, 1e-2, HIGH, 1e6]), 1e-4, 1e-1)
    np.testing.assert_allclose(levels, [0, 0, 1 / 3, 2 / 3, 1, 1])


def test_log_scale_refuses_bounds_out_of_order():
    with pytest.raises(ValueError, match="low"):
        heatmap.log_scale(np.ones(3), 1.0, 1.0)
    with pytest.raises(ValueError, match="low"):
        heatmap.log_scale(np.ones(3), 0.0, 1.0)


def test_scale_bounds_follow_the_world_and_survive_a_zero_floor():
    assert heatmap.scale_bounds(1e-4, 1.0, 4) == (1e-4, 30.0)
    low, high = heatmap.scale_bounds(0.0, 2.0, 2)
    assert 0 < low < high == 20.0


def test_ramp_runs_through_its_stops_and_avoids_the_map_colours():
    np.testing.assert_allclose(heatmap.ramp(np.array([0.0, 1.0])), heatmap.RAMP_RGB[[0, -1]])
    samples = heatmap.ramp(np.linspace(0, 1, 50))
    for label, rgb in LEGEND:
        if label != "wall / obstacle":  # the darkest end may near black, never green or blue
            assert np.abs(samples - rgb).sum(axis=1).min() > 60, label


fields = hnp.arrays(
    np.float64,
    (6, 7),
    elements=st.one_of(st.just(0.0), st.floats(1e-5, 1e3, allow_nan=False)),
)


@given(fields)
def test_overlay_tints_every_cell_with_pheromone_and_no_other(field):
    # Floor, resource and goal colours in turn: what the overlay is laid over.
    colours = np.array([rgb for _, rgb in LEGEND[1:]], dtype=np.uint8)
    base = np.resize(colours, (42, 3)).reshape(6, 7, 3)
    image = heatmap.overlay(base, field, LOW, HIGH)
    assert image.dtype == np.uint8 and image.shape == base.shape
    moved = (image != base).any(axis=-1)
    assert np.array_equal(moved, field > 0)


def test_stronger_pheromone_is_darker_and_faint_pheromone_is_plain_to_see():
    white = np.full((1, 4, 3), 255, dtype=np.uint8)
    field = np.array([[LOW, 1e-2, 1.0, HIGH]])
    image = heatmap.overlay(white, field, LOW, HIGH).astype(int)
    brightness = image.sum(axis=-1)[0]
    assert (np.diff(brightness) < 0).all()
    assert (255 - image[0, 0]).max() >= 30  # the faintest trace still shifts a channel by 30+


def test_colour_bar_matches_overlay_over_the_floor():
    bar = heatmap.colour_bar(5)
    white = np.full((1, 5, 3), 255, dtype=np.uint8)
    levels = np.exp(np.linspace(np.log(LOW), np.log(HIGH), 5))[None, :]
    np.testing.assert_allclose(heatmap.overlay(white, levels, LOW, HIGH)[0], bar, atol=1)
