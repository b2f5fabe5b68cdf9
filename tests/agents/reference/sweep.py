"""The wander behaviour's plan: an S-shaped sweep (boustrophedon) of the known arena.

A sweep starts at a corner of the arena as the robot has learnt it (the bounding box
of the cells it has visited, first of all on its lap along the walls). Lanes run
parallel to one pair of walls, ``spacing`` cells apart, the first and last
``half_width`` cells from the walls, so that each lane's thermal sweep covers
``half_width`` cells to either side. Each lane is a list of waypoints ``step``
cells apart, traversed in alternating directions. The policy navigates from
waypoint to waypoint; obstacles in a lane are skirted by obstacle avoidance, and a
waypoint known to be solid is skipped.

Lanes are laid from the starting wall, so sweeps from opposite corners use different
lanes unless the extent fits the spacing. ``shared=True`` lays them from the low wall
(north, west) whichever corner the sweep starts from: every sweep of one orientation
then runs along the same lanes, so a lane swept once can be recognised by the marks
along it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Bounds:
    """Arena cells known to the robot, in its odometry frame (inclusive)."""

    row_min: int
    row_max: int
    col_min: int
    col_max: int

    def nearest_corner(self, row: int, col: int) -> tuple[int, int]:
        corner_row = self.row_min if row - self.row_min <= self.row_max - row else self.row_max
        corner_col = self.col_min if col - self.col_min <= self.col_max - col else self.col_max
        return corner_row, corner_col


def lane_offsets(extent: int, spacing: int, half_width: int) -> list[int]:
    """Offsets of the lanes from the starting wall across ``extent + 1`` cells."""
    first = min(half_width, extent)
    offsets = [first]
    while offsets[-1] + half_width < extent:
        following = min(offsets[-1] + spacing, extent - half_width)
        if following <= offsets[-1]:
            break
        offsets.append(following)
    return offsets


class Sweep:
    """One sweep of the arena, lane by lane.

    Args:
        bounds: The known arena.
        corner: The corner it starts from, ``(row, col)``.
        rows: True for lanes along rows (constant row, moving east/west), False
            for lanes along columns.
        spacing: Cells between lanes.
        half_width: Cells from a wall to the nearest lane.
        step: Cells between waypoints along a lane.
        shared: Lanes laid from the low wall whichever corner the sweep starts
            from (the same lanes for every sweep of one orientation).
    """

    def __init__(
        self,
        bounds: Bounds,
        corner: tuple[int, int],
        *,
        rows: bool,
        spacing: int,
        half_width: int,
        step: int,
        shared: bool = False,
    ) -> None:
        self.rows = rows
        self.step = step
        if rows:
            across = (bounds.row_min, bounds.row_max, corner[0])
            self._along_ends = (bounds.col_min, bounds.col_max)
            along_start = corner[1]
        else:
            across = (bounds.col_min, bounds.col_max, corner[1])
            self._along_ends = (bounds.row_min, bounds.row_max)
            along_start = corner[0]
        low, high, start = across
        sign = 1 if start == low else -1
        offsets = lane_offsets(high - low, spacing, half_width)
        if shared and sign < 0:
            self.lanes = [low + o for o in reversed(offsets)]
        else:
            self.lanes = [start + sign * o for o in offsets]
        self.lane = -1
        self.done = False
        self._waypoints: list[int] = []
        self._next_start = along_start
        self._next_lane()

    @property
    def past_first_waypoint(self) -> bool:
        """Whether the robot has left the current lane's first waypoint behind."""
        return self._index > 0

    def waypoint(self) -> tuple[int, int]:
        """The cell to head for now."""
        return self._current

    def advance(self) -> None:
        """Move on to the next waypoint (the next lane after the last one)."""
        self._index += 1
        if self._index >= len(self._waypoints):
            self._next_start = self._waypoints[-1]
            self._next_lane()
        else:
            self._locate()

    def _locate(self) -> None:
        along = self._waypoints[self._index]
        lateral = self.lanes[self.lane]
        self._current = (lateral, along) if self.rows else (along, lateral)

    def end_lane_here(self, along: int) -> None:
        """Finish the current lane at ``along`` (ground ahead already covered)."""
        self._next_start = along
        self._next_lane()

    def along_of(self, row: int, col: int) -> int:
        return col if self.rows else row

    def _next_lane(self) -> None:
        self.lane += 1
        if self.lane >= len(self.lanes):
            self.done = True
            self.lane = len(self.lanes) - 1
            self._index = len(self._waypoints) - 1
            self._locate()
            return
        low, high = self._along_ends
        start = self._next_start
        end = high if high - start >= start - low else low
        sign = 1 if end >= start else -1
        points = list(range(start, end, sign * self.step)) + [end]
        self._waypoints = points
        self._index = 0
        self._locate()
