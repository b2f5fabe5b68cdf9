"""Text pictures and cell colours: the parts of rendering that need no pygame."""

import textwrap

import numpy as np

from stigmergy.dynamics import initial_state
from stigmergy.fixtures import world_from_ascii
from stigmergy.render import (
    FLOOR_RGB,
    GOAL_A_RGB,
    GOAL_B_RGB,
    SOLID_RGB,
    TYPE_A_RGB,
    TYPE_B_RGB,
    ansi,
    background_colours,
    cell_colours,
    resource_cells,
    robot_rgb,
)

ART = """
#######
#>.a..#
#..#.v#
#.b...#
#AA.BB#
#######
"""


def state():
    _, layout = world_from_ascii(ART)
    return initial_state(layout)


def test_ansi_draws_the_world_as_its_ascii_art():
    assert ansi(state()) == textwrap.dedent(ART).strip()


def test_ansi_marks_a_carrying_robot():
    s = state()
    s.robot_load[0] = 0  # robot_0 holds the type-A resource
    s.resource_at[1, 3] = -1
    assert ansi(s).splitlines()[1] == "#R....#"


def test_cell_colours_follow_figure_2():
    s = state()
    colours = cell_colours(s)
    assert tuple(colours[0, 0]) == SOLID_RGB and tuple(colours[2, 3]) == SOLID_RGB
    assert tuple(colours[1, 3]) == TYPE_A_RGB and tuple(colours[3, 2]) == TYPE_B_RGB
    assert tuple(colours[4, 1]) == GOAL_A_RGB and tuple(colours[4, 4]) == GOAL_B_RGB
    assert tuple(colours[1, 2]) == FLOOR_RGB
    background = background_colours(s)
    assert tuple(background[1, 3]) == FLOOR_RGB  # resources are drawn on top by the viewer
    kinds = resource_cells(s)
    assert kinds[1, 3] == 1 and kinds[3, 2] == 2 and np.count_nonzero(kinds) == 2


def test_each_robot_has_its_own_colour_for_the_first_eight():
    colours = {robot_rgb(i) for i in range(8)}
    assert len(colours) == 8
    assert not colours & {TYPE_A_RGB, TYPE_B_RGB, GOAL_A_RGB, GOAL_B_RGB, SOLID_RGB, FLOOR_RGB}
    assert robot_rgb(8) == robot_rgb(0)
