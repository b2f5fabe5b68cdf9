"""Pictures of the world: a text grid, an RGB raster and the global state array.

Colours follow the paper's figure 2: walls and obstacles black, type A green,
type B blue, goals teal; each robot has a colour of its own and a dark tick on
the side it faces; a robot that carries shows its load's colour in its centre.
"""

from __future__ import annotations

import numpy as np

from stigmergy.constants import HEADINGS, Item
from stigmergy.types import WorldState

FLOOR_RGB = (255, 255, 255)
SOLID_RGB = (0, 0, 0)
TYPE_A_RGB = (0, 170, 0)
TYPE_B_RGB = (30, 60, 230)
GOAL_A_RGB = (0, 128, 128)
GOAL_B_RGB = (90, 190, 190)
#: Robot colours, cycled for large teams (matplotlib's tab10 without its green and blue).
ROBOT_RGB = np.array(
    [(214, 39, 40), (255, 127, 14), (148, 103, 189), (140, 86, 75), (227, 119, 194),
     (127, 127, 127), (188, 189, 34), (23, 190, 207)],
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
    lying = state.floor >= 0
    kinds = state.resource_type[state.floor[lying]]
    grid[lying] = np.where(kinds == Item.TYPE_A, "a", "b")
    grid[state.solid] = "#"
    carried = state.robot_load >= 0
    for (row, col), heading, loaded in zip(state.robot_pos, state.robot_heading, carried, strict=True):
        grid[row, col] = "R" if loaded else _HEADING_CHARS[heading]
    return "\n".join("".join(line) for line in grid)


def cell_colours(state: WorldState) -> np.ndarray:
    """(H, W, 3) uint8 — the colour of every cell, robots excluded."""
    image = np.empty((*state.solid.shape, 3), dtype=np.uint8)
    image[:] = FLOOR_RGB
    image[state.goal == Item.TYPE_A] = GOAL_A_RGB
    image[state.goal == Item.TYPE_B] = GOAL_B_RGB
    lying = state.floor >= 0
    kinds = state.resource_type[state.floor]
    image[lying & (kinds == Item.TYPE_A)] = TYPE_A_RGB
    image[lying & (kinds == Item.TYPE_B)] = TYPE_B_RGB
    image[state.solid] = SOLID_RGB
    return image


def rgb_frame(state: WorldState, cell_px: int = 8) -> np.ndarray:
    """(H·cell_px, W·cell_px, 3) uint8 picture of the world."""
    image = np.repeat(np.repeat(cell_colours(state), cell_px, axis=0), cell_px, axis=1)
    carried = state.carried_type()
    inset = max(cell_px // 4, 1)
    for i, ((row, col), heading) in enumerate(zip(state.robot_pos, state.robot_heading, strict=True)):
        top, left = row * cell_px, col * cell_px
        image[top : top + cell_px, left : left + cell_px] = ROBOT_RGB[i % len(ROBOT_RGB)]
        if carried[i]:
            image[top + inset : top + cell_px - inset, left + inset : left + cell_px - inset] = (
                ITEM_RGB[Item(carried[i])]
            )
        # A dark tick on the cell's edge in the direction the robot faces.
        d_row, d_col = HEADINGS[heading]
        centre = (cell_px - 1) / 2
        r0 = int(round(centre + d_row * centre))
        c0 = int(round(centre + d_col * centre))
        rows = slice(top + max(r0 - inset // 2, 0), top + min(r0 + inset // 2 + 1, cell_px))
        cols = slice(left + max(c0 - inset // 2, 0), left + min(c0 + inset // 2 + 1, cell_px))
        image[rows, cols] = SOLID_RGB
    return image


def state_channels(state: WorldState) -> np.ndarray:
    """(6, H, W) int16 global state, walls included.

    Channels: 0 solid; 1 goal type; 2 type of the resource on the floor; 3 robot
    index + 1; 4 type carried by the robot on the cell; 5 heading of that robot.
    """
    channels = np.zeros((6, *state.solid.shape), dtype=np.int16)
    channels[0] = state.solid
    channels[1] = state.goal
    lying = state.floor >= 0
    channels[2][lying] = state.resource_type[state.floor[lying]]
    rows, cols = state.robot_pos[:, 0], state.robot_pos[:, 1]
    channels[3, rows, cols] = np.arange(1, state.n_robots + 1)
    channels[4, rows, cols] = state.carried_type()
    channels[5, rows, cols] = state.robot_heading
    return channels
