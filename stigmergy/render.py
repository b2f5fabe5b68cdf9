"""Pictures of the world: a text grid, the colours of cells and the global state array.

Colours follow the paper's figure 2: walls and obstacles black, type A green,
type B blue, goals teal; each robot has a colour of its own and a dark line from
its centre towards the way it faces; a robot that carries shows its load's colour
in its centre.
The picture itself is drawn by :mod:`stigmergy.ui.viewer` from these colours; this
module needs nothing beyond numpy.
"""

from __future__ import annotations

import numpy as np

from stigmergy.constants import N_STATE_CHANNELS, Item, StateChannel
from stigmergy.types import WorldState

FLOOR_RGB = (255, 255, 255)
SOLID_RGB = (0, 0, 0)
TYPE_A_RGB = (0, 170, 0)
TYPE_B_RGB = (30, 60, 230)
GOAL_A_RGB = (0, 128, 128)
GOAL_B_RGB = (90, 190, 190)
#: Robot colours, cycled for large teams (matplotlib's tab10 without its green and blue).
ROBOT_RGB = np.array(
    [
        (214, 39, 40),
        (255, 127, 14),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ],
    dtype=np.uint8,
)
ITEM_RGB = {Item.TYPE_A: TYPE_A_RGB, Item.TYPE_B: TYPE_B_RGB}

_HEADING_CHARS = "^/>\\v/<\\"


def ansi(state: WorldState) -> str:
    """The grid as text: ``#`` solid, ``A``/``B`` goals, ``a``/``b`` resources, a
    robot as an arrow of its heading (upper-case ``R`` when it carries)."""
    grid = np.full(state.solid.shape, ".", dtype="<U1")
    grid[state.goal == Item.TYPE_A] = "A"
    grid[state.goal == Item.TYPE_B] = "B"
    kinds = resource_cells(state)
    lying = kinds > 0
    grid[lying] = np.where(kinds[lying] == Item.TYPE_A, "a", "b")
    grid[state.solid] = "#"
    carried = state.robot_load >= 0
    for (row, col), heading, loaded in zip(
        state.robot_pos, state.robot_heading, carried, strict=True
    ):
        grid[row, col] = "R" if loaded else _HEADING_CHARS[heading]
    return "\n".join("".join(line) for line in grid)


def background_colours(state: WorldState) -> np.ndarray:
    """(H, W, 3) uint8 — floor, goals and solid cells; resources and robots excluded.

    The viewer lays the pheromone heat map over this and draws resources and robots
    on top, so that a trail never hides what lies on the floor.
    """
    image = np.empty((*state.solid.shape, 3), dtype=np.uint8)
    image[:] = FLOOR_RGB
    image[state.goal == Item.TYPE_A] = GOAL_A_RGB
    image[state.goal == Item.TYPE_B] = GOAL_B_RGB
    image[state.solid] = SOLID_RGB
    return image


def resource_cells(state: WorldState) -> np.ndarray:
    """(H, W) int8 — type of the resource lying on each cell, 0 for none."""
    kinds = np.zeros(state.solid.shape, dtype=np.int8)
    lying = state.resource_at >= 0
    kinds[lying] = state.resource_type[state.resource_at[lying]]
    return kinds


def cell_colours(state: WorldState) -> np.ndarray:
    """(H, W, 3) uint8 — the colour of every cell, resources included, robots excluded."""
    image = background_colours(state)
    kinds = resource_cells(state)
    image[kinds == Item.TYPE_A] = TYPE_A_RGB
    image[kinds == Item.TYPE_B] = TYPE_B_RGB
    return image


def robot_rgb(index: int) -> tuple[int, int, int]:
    """The colour of robot ``index`` (the palette repeats for teams larger than it)."""
    r, g, b = ROBOT_RGB[index % len(ROBOT_RGB)]
    return int(r), int(g), int(b)


def state_channels(state: WorldState) -> np.ndarray:
    """(N_STATE_CHANNELS, H, W) int16 global state, walls included, one channel per
    :class:`~stigmergy.constants.StateChannel`: solid, goal type, type of the
    resource on the floor, robot index + 1, type carried by the robot on the cell,
    heading of that robot."""
    channels = np.zeros((N_STATE_CHANNELS, *state.solid.shape), dtype=np.int16)
    channels[StateChannel.SOLID] = state.solid
    channels[StateChannel.GOAL] = state.goal
    channels[StateChannel.RESOURCE] = resource_cells(state)
    rows, cols = state.robot_pos[:, 0], state.robot_pos[:, 1]
    channels[StateChannel.ROBOT, rows, cols] = np.arange(1, state.n_robots + 1)
    channels[StateChannel.CARRIED, rows, cols] = state.carried_type()
    channels[StateChannel.HEADING, rows, cols] = state.robot_heading
    return channels
