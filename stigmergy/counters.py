"""The per-robot counters: defined here once, read everywhere else.

Each counter is one column of :attr:`stigmergy.types.WorldState.counters`, in the
order of :data:`COUNTER_SPECS`. The kernels index columns by :class:`Counter`, the
environment reports every counter in ``infos`` under its name, and the experiments'
records, metrics and spec names are derived from :data:`COUNTERS` — so a new counter
is one line here plus the rule that increments it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


@dataclass(frozen=True)
class CounterSpec:
    """One per-robot counter.

    Attributes:
        name: Its key in ``infos``, records and tables (snake case).
        description: What one count is, for documentation and reports.
    """

    name: str
    description: str


COUNTER_SPECS: tuple[CounterSpec, ...] = (
    CounterSpec("moves", "forward moves made"),
    CounterSpec("turns", "45° turns made"),
    CounterSpec("blocked_moves", "forward moves refused by a wall, an obstacle or a robot"),
    CounterSpec("grabs", "resources picked up"),
    CounterSpec("drops", "resources put down, delivered or not"),
    CounterSpec("deliveries_a", "type-A resources delivered to their goal"),
    CounterSpec("deliveries_b", "type-B resources delivered to their goal"),
    # Interference: how robots get in each other's way (see stigmergy.dynamics).
    CounterSpec("blocked_by_robot", "forward moves refused because a robot held or won the cell"),
    CounterSpec("blocked_by_wall", "forward moves refused by a wall or an obstacle"),
    CounterSpec("waits", "steps the robot chose to stay where it was"),
    CounterSpec(
        "laser_on_robot",
        "steps ending with the laser cut short by a robot: a robot within laser range ahead, "
        "nearer than any wall (a robot seen as an obstacle)",
    ),
    CounterSpec("near_goal", "steps ending within GOAL_CROWD_RADIUS cells of a goal cell"),
)

#: Cells (Chebyshev distance) within which a robot counts as crowding a goal.
GOAL_CROWD_RADIUS = 2

#: Counter names in column order.
COUNTERS: tuple[str, ...] = tuple(spec.name for spec in COUNTER_SPECS)

#: Column of each counter: ``Counter.MOVES``, ``Counter.DELIVERIES_A``, …
Counter = IntEnum("Counter", {name.upper(): i for i, name in enumerate(COUNTERS)})
Counter.__doc__ = "Column index of each counter in ``WorldState.counters``."
Counter.__module__ = __name__

N_COUNTERS = len(COUNTERS)
