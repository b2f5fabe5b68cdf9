"""The wander behaviour's plan (:mod:`agents.rules.sweep`): the lanes of an S-shaped sweep."""

from __future__ import annotations

import numpy as np

from agents.reactive import ReactivePolicy
from agents.rules import sweep
from agents.rules.state import new_robots

from .conftest import call


def _lanes(corner: tuple[int, int], *, shared: bool, rows: bool = True) -> list[int]:
    """The lanes, in the order swept, of a sweep of the known arena rows 0…49, columns
    0…49, from ``corner``: 9 cells apart, the outer ones 4 cells from the walls."""
    robot = new_robots(1)[0]
    robot["bound_row_max"] = robot["bound_col_max"] = 49
    params = np.zeros(1, dtype=ReactivePolicy.params_dtype())[0]
    params["spacing"], params["half_width"], params["waypoint_step"] = 9, 4, 4
    call(sweep.start, robot, params, *corner, rows, shared)
    lanes = []
    for lane in range(robot["sweep_lanes"]):
        robot["sweep_lane"], robot["sweep_index"] = lane, 0
        call(sweep.locate, robot, params)
        lanes.append(int(robot["sweep_current_row" if rows else "sweep_current_col"]))
    return lanes


def test_lanes_are_spaced_from_the_starting_wall_the_last_one_short():
    assert _lanes((0, 0), shared=False) == [4, 13, 22, 31, 40, 45]
    assert _lanes((49, 0), shared=False) == [45, 36, 27, 18, 9, 4]
    assert _lanes((0, 49), shared=False, rows=False) == [45, 36, 27, 18, 9, 4]


def test_shared_lanes_are_the_same_from_either_corner():
    north = _lanes((0, 0), shared=True)
    south = _lanes((49, 0), shared=True)
    assert sorted(north) == sorted(south) and south == sorted(south, reverse=True)
    # Laid from the starting wall (the reactive robot's sweep), they differ.
    assert sorted(_lanes((49, 0), shared=False)) != sorted(north)
