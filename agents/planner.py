"""``privileged_planner``: the deliberative upper bound (paper §8).

"The most efficient simulation used a deliberative architecture with a full
internal map." This baseline reads the world state (``env.state()``) every step:
it knows every wall, obstacle, resource and robot. It fetches the nearest target
resource by a breadth-first shortest path (8-connected: a forward move on a
diagonal heading is one move), carries it to the nearest cell of its goal the same
way, and repeats.

In a team the paths are planned through free cells only; a robot in the way is
waited for (a random 0–2 steps) and then planned around, treating robots as
walls, so two planners never wait for each other for ever. A path whose target
has gone (another robot took the resource) is replanned.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from agents.base import PrivilegedPolicy
from agents.params import Param
from agents.rules.navigation import turn_towards
from agents.rules.state import DROP, FORWARD, GRAB, STAY, TURN_LEFT
from stigmergy.constants import HEADINGS, StateChannel

# Plain ints: state[channel] runs every robot-step.
SOLID, GOAL = int(StateChannel.SOLID), int(StateChannel.GOAL)
RESOURCE, ROBOT = int(StateChannel.RESOURCE), int(StateChannel.ROBOT)


_PATIENCE = Param("patience", int, 2, "Steps to wait behind a robot before planning around it.",
                  low=0)  # fmt: skip


class PrivilegedPlanner(PrivilegedPolicy):
    """Shortest-path foraging with a full map; see the module docstring.

    Args:
        patience: Steps to wait behind a robot before planning around it.
    """

    name = "privileged_planner"

    def __init__(self, *, patience: int = 2) -> None:
        super().__init__()
        self.patience = _PATIENCE.check(patience)

    def on_reset(self) -> None:
        self.index = int(self.robot_id.rsplit("_", 1)[1])
        self.collect_type_b = self.knowledge.collect_type_b
        self._path: list[int] = []
        self._target = -1
        self._waited = 0
        self._avoid_robots = False
        self._parking_now = False

    def act(self, observation: Mapping[str, np.ndarray], state: np.ndarray) -> int:
        motion, self.behaviour = self._decide(observation, state)
        return motion  # deposit level 0: the action id is the motion

    def _decide(self, observation: Mapping[str, np.ndarray], state: np.ndarray) -> tuple[int, str]:
        width = state.shape[2]
        robots = state[ROBOT].ravel()
        here = int(np.flatnonzero(robots == self.index + 1)[0])
        heading = observation["heading"].item()
        carrying = observation["carrying"].item()
        wanted_type = 2 if self.collect_type_b and observation["stage"].item() else 1
        resources, goal = state[RESOURCE].ravel(), state[GOAL].ravel()
        if carrying and goal[here] == carrying:
            self._path = []
            return DROP, "deliver"
        if not carrying and resources[here] == wanted_type:
            self._path = []
            return GRAB, "grab"
        label = "fetch" if not carrying else "deliver"
        if self._path:
            target = self._target
            still = goal[target] == carrying if carrying else resources[target] == wanted_type
            if not (still or self._parking_now):
                self._path = []  # someone else took it
            elif self._path[0] == here:
                self._path.pop(0)
        if not self._path:
            # Full target masks only when planning: act() runs every robot-step.
            targets = goal == carrying if carrying else resources == wanted_type
            self._parking_now = not targets.any()
            if self._parking_now:
                # Nothing left to fetch: clear the goals for the robots still carrying.
                targets = self._parking(state[GOAL])
                if targets[here]:
                    return STAY, "idle"
            self._plan(state[SOLID].ravel(), robots, targets, here, width)
            if not self._path:
                self._avoid_robots = False
                return (TURN_LEFT, "no path") if self.rng.random() < 0.5 else (STAY, "no path")
        if self._parking_now:
            label = "make way"
        step = self._path[0]
        d_row, d_col = step // width - here // width, step % width - here % width
        wanted = _HEADING_OF[(d_row, d_col)]
        if wanted != heading:
            return turn_towards(heading, wanted), label
        if robots[step]:
            self._waited += 1
            if self._waited > self.patience + int(self.rng.integers(3)):
                self._waited = 0
                self._avoid_robots = True
                self._path = []
            return STAY, "wait"
        self._waited = 0
        self._avoid_robots = False
        return FORWARD, label

    @staticmethod
    def _parking(goal: np.ndarray) -> np.ndarray:
        """Flat mask of the cells two or more cells (Chebyshev) from every goal cell."""
        near = goal > 0
        grown = near.copy()
        for d_row in (-2, -1, 0, 1, 2):
            for d_col in (-2, -1, 0, 1, 2):
                grown |= np.roll(np.roll(near, d_row, axis=0), d_col, axis=1)
        return ~grown.ravel()

    def _plan(
        self, solid: np.ndarray, robots: np.ndarray, targets: np.ndarray, start: int, width: int
    ) -> None:
        """Breadth-first search to the nearest target cell; sets ``_path`` (start excluded)."""
        blocked = solid.astype(bool)
        if self._avoid_robots:
            blocked = blocked | (robots > 0)
            blocked[start] = False
        is_target = targets.tolist()
        # ``parent`` doubles as the visited mark: walls start visited (-2).
        parent = [-2 if w else -1 for w in blocked.tolist()]
        parent[start] = start
        offsets = [d_row * width + d_col for d_row, d_col in _STEPS]
        frontier = [start]
        found = -1
        while frontier and found < 0:
            following = []
            for cell in frontier:
                for offset in offsets:
                    neighbour = cell + offset
                    if parent[neighbour] == -1:
                        parent[neighbour] = cell
                        if is_target[neighbour]:
                            found = neighbour
                            break
                        following.append(neighbour)
                if found >= 0:
                    break
            frontier = following
        path: list[int] = []
        cell = found
        while cell >= 0 and cell != start:
            path.append(cell)
            cell = parent[cell]
        path.reverse()
        self._path = path
        self._target = found


_STEPS = [(int(r), int(c)) for r, c in HEADINGS]
_HEADING_OF = {step: heading for heading, step in enumerate(_STEPS)}
