"""Loop detection: the paper's "singularities", where a robot circles for ever (§6).

A robot that makes progress (grabs or drops something) or explores keeps finding
new ``(row, col, heading)`` states; a robot caught in a loop passes through the
same states again and again. :class:`LoopWatchdog` counts, per state, the visits
since the last progress (and within a rolling window of steps); one state reached
``repeats`` times is a loop. Steps where the robot deliberately stands still are
not counted.
"""

from __future__ import annotations


class LoopWatchdog:
    """Counts visits to ``(row, col, heading)`` states between progress events.

    Args:
        repeats: Visits of one state that make a loop (≥ 2).
        window: Steps after which the counts are forgotten even without progress,
            so that a long sweep crossing its own path now and then is no loop.
    """

    def __init__(self, repeats: int = 4, window: int = 800) -> None:
        if repeats < 2:
            raise ValueError(f"watchdog repeats={repeats!r}: must be >= 2")
        if window < repeats:
            raise ValueError(f"watchdog window={window!r}: must be >= repeats ({repeats})")
        self.repeats = repeats
        self.window = window
        self.detections = 0
        self._visits: dict[tuple[int, int, int], int] = {}
        self._age = 0

    def progress(self) -> None:
        """Something useful happened (a grab, a drop): forget the visits."""
        self._visits.clear()
        self._age = 0

    def visit(self, row: int, col: int, heading: int) -> bool:
        """Record one moving step; True when it closes a loop (the counts then restart)."""
        self._age += 1
        if self._age > self.window:
            self._visits.clear()
            self._age = 1
        key = (row, col, heading)
        count = self._visits.get(key, 0) + 1
        if count >= self.repeats:
            self.detections += 1
            self._visits.clear()
            self._age = 0
            return True
        self._visits[key] = count
        return False
