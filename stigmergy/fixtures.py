"""Hand-built worlds from ASCII art, for tests, tutorials and experiments on a fixed map.

Characters: ``#`` wall or obstacle, ``.`` floor, ``a``/``b`` a type-A/B resource,
``A``/``B`` a goal cell of type A/B, and a robot either as an arrow of its heading
(``^`` north, ``>`` east, ``v`` south, ``<`` west; numbered in reading order) or as
a digit ``0``–``9`` giving its index (heading from ``headings``, north by default).
The border must be all ``#``::

    config, world = world_from_ascii('''
        #######
        #..a..#
        #.>...#
        #AAA.B#
        #######
    ''')
    env = stigmergy.parallel_env(config=config, world=world)
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from typing import Any

import numpy as np

from stigmergy.config import ForagingConfig
from stigmergy.constants import Item
from stigmergy.types import WorldLayout

_ARROWS = {"^": 0, ">": 2, "v": 4, "<": 6}


def world_from_ascii(
    art: str, headings: Mapping[int, int] | None = None, **config: Any
) -> tuple[ForagingConfig, WorldLayout]:
    """Parse ASCII art into a config and a fixed layout.

    Args:
        art: The grid, walls included; common indentation is ignored.
        headings: Heading (0..7) of robots by index, overriding arrows and the default.
        **config: Other :class:`ForagingConfig` fields (rates, noise, …).

    Returns:
        The config (its sizes and counts taken from the art) and the layout.
    """
    rows = [line for line in textwrap.dedent(art).strip("\n").splitlines() if line.strip()]
    rows = [line.strip() for line in rows]
    if len({len(r) for r in rows}) != 1:
        raise ValueError("every line of the ASCII world must have the same length")
    grid = np.array([list(r) for r in rows])
    if not ((grid[[0, -1], :] == "#").all() and (grid[:, [0, -1]] == "#").all()):
        raise ValueError("the border of the ASCII world must be all '#'")
    known = set("#.abAB") | set(_ARROWS) | set("0123456789")
    strange = set(grid.ravel()) - known
    if strange:
        raise ValueError(f"unknown characters {sorted(strange)} in the ASCII world")

    robot_pos, robot_heading = _robots(grid, dict(headings or {}))
    resource_pos = np.concatenate([np.argwhere(grid == "a"), np.argwhere(grid == "b")])
    resource_type = np.repeat(
        np.array([Item.TYPE_A, Item.TYPE_B], dtype=np.int8),
        [np.count_nonzero(grid == "a"), np.count_nonzero(grid == "b")],
    )
    goal = np.zeros(grid.shape, dtype=np.int8)
    goal[grid == "A"] = Item.TYPE_A
    goal[grid == "B"] = Item.TYPE_B
    goal_length = max(np.count_nonzero(grid == "A"), np.count_nonzero(grid == "B"), 1)
    cfg = ForagingConfig(
        **{
            "n_robots": len(robot_pos),
            "height": grid.shape[0] - 2,
            "width": grid.shape[1] - 2,
            "n_obstacles": 0,
            "n_type_a": int(np.count_nonzero(grid == "a")),
            "n_type_b": int(np.count_nonzero(grid == "b")),
            "goal_length": goal_length,
            **config,
        }
    )
    layout = WorldLayout(
        solid=grid == "#",
        goal=goal,
        resource_pos=resource_pos.astype(np.int64).reshape(-1, 2),
        resource_type=resource_type,
        robot_pos=robot_pos,
        robot_heading=robot_heading,
    )
    return cfg, layout


def _robots(grid: np.ndarray, headings: dict[int, int]) -> tuple[np.ndarray, np.ndarray]:
    arrows = [
        (tuple(cell), _ARROWS[grid[tuple(cell)]])
        for cell in np.argwhere(np.isin(grid, list(_ARROWS)))
    ]
    digits = {int(grid[tuple(cell)]): tuple(cell) for cell in np.argwhere(np.char.isdigit(grid))}
    if arrows and digits:
        raise ValueError("mark robots either with arrows or with digits, not both")
    if digits:
        if sorted(digits) != list(range(len(digits))):
            raise ValueError(f"robot digits must be 0…{len(digits) - 1}; found {sorted(digits)}")
        cells = [digits[i] for i in range(len(digits))]
        heading = [headings.get(i, 0) for i in range(len(digits))]
    else:
        cells = [cell for cell, _ in arrows]
        heading = [headings.get(i, h) for i, (_, h) in enumerate(arrows)]
    if not cells:
        raise ValueError("the ASCII world has no robot")
    return np.array(cells, dtype=np.int64).reshape(-1, 2), np.array(heading, dtype=np.int64)
