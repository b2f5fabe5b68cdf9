"""``stigmergic``: the reactive robot plus pheromones, the paper's future work (§3, §6, §9).

On top of :class:`~agents.reactive.ReactivePolicy`:

* **Travel marks.** While it searches, the robot lays its own pheromone at
  ``travel_level`` every step.
* **Trail to the goal.** From the grab to the delivery it lays ``trail_level``
  instead, a trail stronger than any travel mark laid as recently.
* **Back along the trail.** After a delivery it follows its own trail outward,
  one cell at a time: of the cells ahead, left and right (never behind, which is
  where it came from and where the trail is newer, hence stronger; never one
  nearer the cell of the delivery, since the trail was laid toward it), the one with
  the most of its own pheromone, provided it holds at least ``follow_threshold``
  and ``follow_ratio`` times the pheromone of the current cell. When no cell
  qualifies, the robot is where it grabbed the last resource, i.e. in the
  cluster: it looks round (up to three quarter turns, the thermal rule watching)
  before it wanders again.
* **Avoiding covered ground.** While it sweeps, a lane whose next cell carries at
  least ``avoid_threshold`` of the other robots' pheromone is finished there, as if
  a wall stood in the way, so a team does not sweep the same ground twice. With
  ``own_avoid_threshold`` set, the robot's own travel marks count as well.

A cell hot enough to hold a resource still takes priority over the trail; faint
heat does not (the column rule would pull the robot off a trail that leads to
surer heat). World pheromone physics (evaporation,
diffusion, deposit unit) belong to the environment; the levels and thresholds here
are in deposit units as sensed.
"""

from __future__ import annotations

from typing import Any

from agents.odometry import FORWARD, GRAB, STEP, TURN_LEFT, TURN_RIGHT
from agents.reactive import ReactivePolicy
from agents.validation import check_bool, check_float, check_int, check_optional

#: Egocentric window offsets (row, col) from the centre — ahead, left, right, behind —
#: and the 45° turns that face each.
_CANDIDATES = (((-1, 0), 0), ((0, -1), -2), ((0, 1), 2), ((1, 0), 4))


class StigmergicPolicy(ReactivePolicy):
    """The reactive robot with pheromone trails; see the module docstring.

    Args:
        travel_level: Deposit level while searching (0 lays nothing).
        trail_level: Deposit level while carrying a resource to the goal; default
            the highest level the world offers.
        follow_threshold: Least own pheromone a cell needs to count as trail.
        follow_ratio: Least share of the current cell's own pheromone the next
            trail cell must hold (lower: follows fainter trails, and strays more).
        avoid_threshold: Others' pheromone ahead that ends a sweep lane.
        own_avoid_threshold: Own pheromone ahead that ends a sweep lane; None
            (default) ignores the robot's own marks while sweeping. Measured, it
            does not pay: with slow evaporation (0.001) a robot skips lanes it
            crossed long ago, where resources it missed still lie, and some
            episodes did not finish within 20 000 steps.
        sense_pheromone: False reads every pheromone window as empty (the robot
            still deposits): the control that has every rule but no pheromone.
        follow_trail: False never follows the own trail back after a delivery (the
            control without the return trail).
        avoid_others: False ignores the other robots' pheromone while sweeping (the
            control without avoidance of covered ground).
        **reactive: Parameters of :class:`~agents.reactive.ReactivePolicy`.
    """

    name = "stigmergic"

    def __init__(
        self,
        *,
        travel_level: int = 1,
        trail_level: int | None = None,
        follow_threshold: float = 0.02,
        follow_ratio: float = 0.5,
        avoid_threshold: float = 0.05,
        own_avoid_threshold: float | None = None,
        sense_pheromone: bool = True,
        follow_trail: bool = True,
        avoid_others: bool = True,
        **reactive: Any,
    ) -> None:
        super().__init__(**reactive)
        self.sense_pheromone = check_bool("sense_pheromone", sense_pheromone)
        self.follow_trail = check_bool("follow_trail", follow_trail)
        self.avoid_others = check_bool("avoid_others", avoid_others)
        self.travel_level = check_int("travel_level", travel_level, 0)
        self.trail_level = check_optional("trail_level", trail_level, check_int, 0)
        self.follow_threshold = check_float("follow_threshold", follow_threshold, 0.0)
        self.follow_ratio = check_float("follow_ratio", follow_ratio, 0.0, 1.0)
        self.avoid_threshold = check_float("avoid_threshold", avoid_threshold, 0.0)
        self.own_avoid_threshold = check_optional(
            "own_avoid_threshold", own_avoid_threshold, check_float, 0.0
        )

    def on_reset(self) -> None:
        super().on_reset()
        top = self.n_levels - 1
        for name, level in (("travel_level", self.travel_level), ("trail_level", self.trail_level)):
            if level is not None and level > top:
                raise ValueError(
                    f"{name}={level}: the world has deposit levels 0…{top} (n_deposit_levels)"
                )
        self._trail = top if self.trail_level is None else self.trail_level
        self._following = False
        self._trail_visited: set[tuple[int, int]] = set()
        self._look_turns = 0

    # -- deposits -----------------------------------------------------------------------

    def deposit_level(self, motion: int) -> int:
        # One deposit per cell entered: marks laid while turning on the spot would
        # make hot spots that the trail-follower takes for the trail's strong end.
        if motion == GRAB:
            return self._trail
        if motion != FORWARD:
            return 0
        if self.carrying:
            return self._trail
        return 0 if self._following else self.travel_level

    def on_grab(self) -> None:
        super().on_grab()
        self._following = False
        self._look_turns = 0

    def on_delivery(self) -> None:
        super().on_delivery()
        self._following = self.follow_trail
        self._trail_visited = set()
        self._trail_home = (self.row, self.col)
        self._look_turns = 0

    # -- after a delivery: back along the trail ------------------------------------------------

    def explore(self) -> tuple[int, str]:
        if self._following:
            step = self._follow_trail()
            if step is not None:
                return step
        if self._look_turns:
            self._look_turns -= 1
            return TURN_LEFT, "look around"
        return self.wander()

    def _window(self, key: str) -> list[list[float]]:
        window = self.observation[key]
        if not self.sense_pheromone:
            return [[0.0] * window.shape[1] for _ in range(window.shape[0])]
        return window.tolist()

    def _follow_trail(self) -> tuple[int, str] | None:
        """One step outward along the own trail; None (and a look round) at its end.

        The cells already passed on this run are excluded: they are the newer,
        stronger end of the trail; so are cells nearer the delivery cell than the
        robot, which pheromone diffused from the trail, not the trail, has reached.
        """
        own = self._window("pheromone_own")
        centre = len(own) // 2
        here = own[centre][centre]
        f_row, f_col = STEP[self.heading]
        r_row, r_col = STEP[(self.heading + 2) % 8]
        home = self._trail_home
        distance = abs(self.row - home[0]) + abs(self.col - home[1])
        best, best_turn, best_cell = -1.0, 0, None
        for (d_i, d_j), turn in _CANDIDATES:
            ahead, across = -d_i, d_j
            cell = (
                self.row + ahead * f_row + across * r_row,
                self.col + ahead * f_col + across * r_col,
            )
            if cell in self._trail_visited:
                continue
            # The trail was laid on the way to the goal, so outward it leads away.
            if abs(cell[0] - home[0]) + abs(cell[1] - home[1]) < distance:
                continue
            value = own[centre + d_i][centre + d_j]
            if value > best:
                best, best_turn, best_cell = value, turn, cell
        if best_cell is None or best < self.follow_threshold or best < self.follow_ratio * here:
            self._following = False
            self._look_turns = 6  # three quarter turns, the thermal rule watching
            return None
        if best_turn == 0:
            if self.laser == 0:  # a robot on the trail: let the sweep take over
                self._following = False
                return None
            self._trail_visited.add((self.row, self.col))
            return FORWARD, "follow trail"
        turn = TURN_RIGHT if best_turn > 0 else TURN_LEFT
        self.queue_motions([turn] * (abs(best_turn) - 1), "follow trail")
        return turn, "follow trail"

    def column_rule_allowed(self) -> bool:
        # Faint heat would pull the robot off its trail, which leads to surer heat.
        return not self._following

    # -- sweeping: others' ground is covered ground ---------------------------------------------

    def covered_ahead(self) -> bool:
        others = self._window("pheromone_others")
        centre = len(others) // 2
        if self.avoid_others and others[centre - 1][centre] >= self.avoid_threshold:
            return True
        if self.own_avoid_threshold is not None:
            own = self._window("pheromone_own")
            return own[centre - 1][centre] >= self.own_avoid_threshold
        return False
