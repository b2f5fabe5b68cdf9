"""Action ids, headings and cell codes shared by the world, the sensors and the policies."""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class Motion(IntEnum):
    """The motion half of a robot's action."""

    STAY = 0
    FORWARD = 1
    TURN_LEFT = 2  # 45° anticlockwise
    TURN_RIGHT = 3  # 45° clockwise
    GRAB = 4
    DROP = 5


N_MOTIONS = len(Motion)


def encode_action(motion: int, deposit_level: int = 0) -> int:
    """The Discrete action id of a motion with a deposit level."""
    return int(motion) + N_MOTIONS * int(deposit_level)


def decode_action(action: int) -> tuple[int, int]:
    """``(motion, deposit_level)`` of a Discrete action id."""
    level, motion = divmod(int(action), N_MOTIONS)
    return motion, level


N_HEADINGS = 8

#: Unit step of each heading as (d_row, d_col); heading 0 is north (up), then clockwise.
HEADINGS = np.array(
    [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)], dtype=np.int64
)
HEADING_NAMES = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
CARDINAL_HEADINGS = (0, 2, 4, 6)


class Item(IntEnum):
    """What a robot carries, and the type of a resource."""

    NONE = 0
    TYPE_A = 1
    TYPE_B = 2


class Surface(IntEnum):
    """What the colour sensors can see under a robot."""

    FLOOR = 0
    TYPE_A = 1
    TYPE_B = 2
    GOAL_A = 3
    GOAL_B = 4


#: Noiseless [green, blue] colour-sensor readings of each Surface, full scale 10.
COLOUR_SIGNATURES = np.array(
    [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0), (7.0, 4.0), (4.0, 7.0)], dtype=np.float32
)
COLOUR_FULL_SCALE = 10.0


class ResourceStatus(IntEnum):
    """Where a resource is (``WorldState.resource_status``)."""

    ON_FLOOR = 0
    CARRIED = 1
    DELIVERED = 2


class StateChannel(IntEnum):
    """Channels of the global state array (``env.state()``), each (H, W) int16."""

    SOLID = 0  # 1 for walls and obstacles
    GOAL = 1  # the resource type a goal cell accepts, 0 elsewhere
    RESOURCE = 2  # type of the resource lying on the cell, 0 for none
    ROBOT = 3  # index + 1 of the robot on the cell, 0 for none
    CARRIED = 4  # type carried by the robot on the cell
    HEADING = 5  # heading of the robot on the cell, 0..7


N_STATE_CHANNELS = len(StateChannel)
