"""Dead reckoning's rules (:mod:`agents.rules.navigation`): the colour classifier and the
cardinal navigator."""

import numpy as np

from agents.rules.navigation import direction, surface, turn_towards
from agents.rules.state import TURN_LEFT, TURN_RIGHT
from stigmergy.sensors import classify_colour

from .conftest import call


def test_fast_colour_classifier_matches_the_sensor_module():
    grid = np.linspace(0.0, 10.0, 61)
    readings = np.array([(g, b) for g in grid for b in grid], dtype=np.float32)
    expected = classify_colour(readings)
    got = [surface.py_func(float(g), float(b)) for g, b in readings]
    assert got == expected.tolist()


def test_navigator_keeps_a_useful_heading_and_turns_the_cheap_way():
    # Heading east with the target north-east: east already helps, keep it.
    assert call(direction, 0, 0, 2, -3, 5) == (2, 5)
    # Heading west with the target north-east: north is one quarter turn, east two.
    assert call(direction, 0, 0, 6, -3, 5) == (0, 3)
    assert call(direction, 4, 4, 0, 4, 4)[1] == 0
    assert turn_towards.py_func(0, 2) == TURN_RIGHT
    assert turn_towards.py_func(0, 6) == TURN_LEFT
