"""What a sensor-only robot keeps in its head: dead reckoning and a cardinal navigator.

Positions are ``(row, col)`` offsets from the robot's start cell, in the world's
orientation (the robot has a compass: its heading is observed). They stay exact
because the observation says whether the last forward move was blocked.

Everything here runs once per robot-step, so it works on plain Python ints and
tuples, never on numpy arrays.
"""

from __future__ import annotations

from stigmergy.constants import COLOUR_FULL_SCALE, HEADINGS, Motion, Surface, encode_action

#: (d_row, d_col) of each heading, as plain ints.
STEP: tuple[tuple[int, int], ...] = tuple((int(r), int(c)) for r, c in HEADINGS)

FORWARD, TURN_LEFT, TURN_RIGHT = int(Motion.FORWARD), int(Motion.TURN_LEFT), int(Motion.TURN_RIGHT)
STAY, GRAB, DROP = int(Motion.STAY), int(Motion.GRAB), int(Motion.DROP)

_HALF, _THIRD = COLOUR_FULL_SCALE / 2, COLOUR_FULL_SCALE / 3

#: :class:`~stigmergy.constants.Surface` codes as plain ints (enum look-ups are slow).
FLOOR, TYPE_A, TYPE_B = int(Surface.FLOOR), int(Surface.TYPE_A), int(Surface.TYPE_B)
GOAL_A, GOAL_B = int(Surface.GOAL_A), int(Surface.GOAL_B)


def surface(green: float, blue: float) -> int:
    """:func:`stigmergy.sensors.classify_colour` for one reading, on Python floats.

    The same thresholds (tests hold the two equal); the numpy version costs
    microseconds per call, this one a few hundred nanoseconds.
    """
    if green > _THIRD and blue > _THIRD:
        return GOAL_A if green >= blue else GOAL_B
    if green > _HALF:
        return TYPE_A
    if blue > _HALF:
        return TYPE_B
    return FLOOR


def heading_of(d_row: int, d_col: int) -> int:
    """The cardinal heading of a unit step along one axis."""
    if d_row < 0:
        return 0
    if d_col > 0:
        return 2
    if d_row > 0:
        return 4
    return 6


def turn_towards(heading: int, wanted: int) -> int:
    """The 45° turn that brings ``heading`` closest to ``wanted`` (right on a tie)."""
    delta = (wanted - heading) % 8
    return TURN_RIGHT if 0 < delta <= 4 else TURN_LEFT


def turns_needed(heading: int, wanted: int) -> int:
    """45° turns from ``heading`` to ``wanted``."""
    delta = (wanted - heading) % 8
    return min(delta, 8 - delta)


class Navigator:
    """Step-by-step moves to a cell on cardinal headings (the paper's move_to_goal).

    Each call reduces the row or the column offset to the target: it keeps going
    when its heading already does, and otherwise turns to the axis that costs the
    fewest turns (the longer remaining axis on a tie).
    """

    @staticmethod
    def direction(
        row: int, col: int, heading: int, target_row: int, target_col: int
    ) -> tuple[int, int]:
        """The cardinal heading to take and the free run needed along it.

        Returns:
            ``(wanted_heading, distance)``; distance 0 means arrived.
        """
        d_row, d_col = target_row - row, target_col - col
        if d_row == 0 and d_col == 0:
            return heading, 0
        options = []
        if d_row:
            options.append((heading_of(d_row, 0), abs(d_row)))
        if d_col:
            options.append((heading_of(0, d_col), abs(d_col)))
        for wanted, distance in options:
            if wanted == heading:
                return wanted, distance
        best = min(options, key=lambda o: (turns_needed(heading, o[0]), -o[1]))
        return best


def diagonal_direction(row: int, col: int, target_row: int, target_col: int) -> tuple[int, int]:
    """The paper's move_to_goal on 8 headings: the step that brings the robot one cell
    closer "horizontally and vertically, if possible".

    Returns:
        ``(wanted_heading, distance)``: the heading of ``(sign d_row, sign d_col)`` and the
        cells along it before one offset is used up; distance 0 means arrived (the
        heading is then 0).
    """
    d_row, d_col = target_row - row, target_col - col
    sign_row = (d_row > 0) - (d_row < 0)
    sign_col = (d_col > 0) - (d_col < 0)
    if not (sign_row or sign_col):
        return 0, 0
    wanted = _HEADING_OF_SIGNS[(sign_row, sign_col)]
    if sign_row and sign_col:
        return wanted, min(abs(d_row), abs(d_col))
    return wanted, abs(d_row) + abs(d_col)


_HEADING_OF_SIGNS = {step: heading for heading, step in enumerate(STEP)}


def action_table(n_levels: int) -> list[list[int]]:
    """``actions[motion][level]`` — the Discrete action id of each motion and deposit
    level, as plain ints (``act`` looks its answer up instead of encoding it)."""
    return [[encode_action(motion, level) for level in range(n_levels)] for motion in Motion]
