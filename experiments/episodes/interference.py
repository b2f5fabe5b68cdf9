"""How robots get in each other's way, and when the deliveries come: an episode's figures
derived from its counters, behaviours and delivery log.

A robot's blocked moves understate interference: a robot that sees another ahead turns
away or waits before it ever bumps into it. The world counts, per robot
(:mod:`stigmergy.counters`), the steps that end with its laser cut short by a robot (a
robot seen as an obstacle), the steps it waits, its moves refused by a robot and by a
wall, and the steps it ends within two cells of a goal cell; finding the goal is a
behaviour of the policy, counted from the behaviour labels it reports. Each becomes a
share of the team's robot-steps, so teams of different sizes compare.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Behaviour label of the policies' goal search (the reactive family's ``find goal``).
FIND_GOAL = "find goal"

#: Figure name → (counter or behaviour, what its share of robot-steps is).
SHARES: dict[str, tuple[str, str]] = {
    "laser_on_robot_share": ("laser_on_robot", "seeing a robot as an obstacle"),
    "waits_share": ("waits", "waiting"),
    "blocked_by_robot_share": ("blocked_by_robot", "blocked by a robot"),
    "blocked_by_wall_share": ("blocked_by_wall", "blocked by a wall or an obstacle"),
    "find_goal_share": (FIND_GOAL, "finding the goal"),
}
#: Figures about time: the steps of the first, median and last delivery.
DELIVERY_TIMES = ("first_delivery", "median_delivery", "last_delivery")
#: Robots within two cells of a goal cell, per step (mean over the episode).
CROWDING = "goal_crowding"
FIGURES = (*SHARES, CROWDING, *DELIVERY_TIMES)


def figures(record: Any) -> dict[str, float]:
    """The interference and timing figures of one
    :class:`~experiments.episodes.episode.EpisodeRecord`.

    Returns:
        Every name of :data:`FIGURES`: shares in [0, 1] of the team's robot-steps,
        ``goal_crowding`` in robots, delivery times in steps (NaN without deliveries).
    """
    robot_steps = record.steps * record.n_robots
    result: dict[str, float] = {}
    for name, (source, _) in SHARES.items():
        if source == FIND_GOAL:
            count = sum(robot.behaviours.get(FIND_GOAL, 0) for robot in record.robots)
        else:
            count = record.total(source)
        result[name] = count / robot_steps if robot_steps else float("nan")
    near = record.total("near_goal")
    result[CROWDING] = near / record.steps if record.steps else float("nan")
    times = np.array([step for step, _, _ in record.deliveries], dtype=float)
    if times.size:
        first, median, last = times[0], float(np.median(times)), times[-1]
    else:
        first = median = last = float("nan")
    result |= {"first_delivery": first, "median_delivery": median, "last_delivery": last}
    return result
