"""``stigmergic``: the reactive robot whose only extra memory is the pheromone (§3, §6, §9).

The robot has the internal memory of :class:`~agents.reactive.ReactivePolicy` and no
more: after every delivery it restarts its sweep from the nearest corner, keeps no map
of what it covered and does not resume an interrupted sweep. What it gains over the
reactive robot it gains by reading the pheromone that it and the others lay, the
paper's plan: coverage marks against redundant sweeping (§6) and a strong trail that
leads back to a cluster (§3). Each component is a switch:

* **Coverage marks** (``avoid_own``, ``avoid_others``). While it searches (after its
  lap of the walls, whose marks would say nothing of the lanes), the robot lays its
  own pheromone at ``travel_level`` on every cell it enters. Sweeping along a lane, it
  counts the cells ahead that carry at least ``avoid_threshold`` of its own marks
  (``avoid_own``) or of the others' (``avoid_others``); after ``covered_run`` such cells
  in a row the lane is finished there, as if a wall stood in the way: the ground ahead
  was swept already, by itself before its last delivery or by another robot. A run of
  marked cells, not one, because a path that crossed the lane marks one cell of it and
  says nothing of the rest. The memory lasts as long as the marks: with evaporation
  ``e`` per step a mark of one unit reads below ``avoid_threshold`` after
  ``ln(1 / avoid_threshold) / e`` steps (230 for the defaults), sooner where marks
  diffuse.
* **Shared lanes** (``shared_lanes``). Its sweeps lay their lanes from the north or
  west wall whichever corner they start from, so that a lane swept from one end is
  the same lane as one swept from the other, and its marks lie along it.
* **Return trail** (``follow_trail``). From a grab to the delivery it lays
  ``trail_level`` instead, stronger than any travel mark laid as recently. After the
  delivery it follows that trail outward, cell by cell, to where it grabbed, which on
  a clustered layout is a cluster with more resources: repeated grabs from one cluster
  without a sweep between them. At the trail's end it looks round (three quarter
  turns, the thermal rule watching) before it wanders again.
* **Recruitment** (``recruit``). Searching at least ``recruit_distance`` cells from
  the goal, a robot that senses at least ``recruit_threshold`` of the others'
  pheromone next to it has met another robot's return trail (travel marks are
  weaker) and follows it outward, away from the goal, to the cluster it leads from.
  It is not recruited again for ``recruit_cooldown`` steps, so that a trail to an
  emptied cluster is not followed twice in a row.
* **Reading nothing** (``sense_pheromone``). False reads every pheromone window as
  empty: the same rules, no pheromone. The robot still lays its marks, so the others'
  view of it is unchanged.

Following a trail, of the cells ahead, left, right and behind the robot takes the one
with the most of the trail's pheromone, provided it holds at least ``follow_threshold``
and ``follow_ratio`` times the pheromone of the current cell, does not lead back in
(the trail was laid toward the goal, so outward it leads away: for its own trail, no
nearer the cell of the delivery; for another's, no nearer the goal's wall) and was not
passed on this run (the only state a run keeps, forgotten at its end). It lays nothing
while it follows, so that following a trail does not strengthen it. A cell hot enough
to hold a resource still takes priority over the trail; faint heat does not (the
column rule would pull the robot off a trail that leads to surer heat).

World pheromone physics (evaporation, diffusion, deposit unit) belong to the
environment; the levels and thresholds here are in deposit units as sensed. Diffusion
blurs the line of marks that a swept lane leaves into a band, and evaporation limits
how long a lane reads as swept, so the ablation study
(``experiments/specs/ablation.toml``) runs without diffusion and with half the paper's
evaporation.
"""

from __future__ import annotations

from typing import Any

from agents.validation import check_bool, check_float, check_int, check_optional
from reference.odometry import FORWARD, GRAB, STAY, STEP, TURN_LEFT, TURN_RIGHT
from reference.reactive import FORAGE, ReactivePolicy

#: Egocentric window offsets (row, col) from the centre — ahead, left, right, behind —
#: and the 45° turns that face each.
CANDIDATES = (((-1, 0), 0), ((0, -1), -2), ((0, 1), 2), ((1, 0), 4))

#: Which pheromone window each trail is read from.
OWN, OTHERS = "pheromone_own", "pheromone_others"

#: Steps a trail-follower waits for a robot in its way (one coming down the trail)
#: before it gives the trail up.
TRAIL_WAIT = 3

#: Trail steps after which the end of a recruitment run is worth a look round.
RECRUIT_LOOK_AFTER = 3

#: Quarter turns of the look round at a trail's end: three quarter turns, the thermal
#: rule watching.
LOOK_ROUND = 6


class StigmergicPolicy(ReactivePolicy):
    """The reactive robot with pheromone trails; see the module docstring.

    Args:
        travel_level: Deposit level while searching (0 lays nothing).
        trail_level: Deposit level while carrying a resource to the goal; default
            the highest level the world offers.
        sense_pheromone: False reads every pheromone window as empty (the robot
            still deposits): the control with every rule but no pheromone.
        avoid_own: Finish a sweep lane where its own marks show it swept before.
        avoid_others: Finish a sweep lane where the others' marks show it swept.
        shared_lanes: Lay sweep lanes from the north or west wall whichever corner
            the sweep starts from.
        follow_trail: Follow its own return trail back after a delivery.
        recruit: Follow another robot's strong trail outward to its cluster.
        avoid_threshold: Least pheromone on a cell ahead for it to count as swept.
        covered_run: Swept cells in a row along a lane that finish the lane.
        follow_threshold: Least pheromone a cell needs to count as trail.
        follow_ratio: Least share of the current cell's pheromone the next trail
            cell must hold (lower: follows fainter trails, and strays more).
        recruit_threshold: Least of the others' pheromone next to the robot that
            counts as a return trail to follow.
        recruit_cooldown: Steps after a recruitment before the next one.
        recruit_distance: Least distance (cells, row + column) from the nearest goal
            cell at which a trail recruits the robot; nearer, every robot's trail
            runs into the goal and the field does not tell one from another.
        **reactive: Parameters of :class:`~agents.reactive.ReactivePolicy`.
    """

    name = "stigmergic"
    #: The batched twin, compiled over all robots (the experiments use it for whole teams).


    def __init__(
        self,
        *,
        travel_level: int = 1,
        trail_level: int | None = None,
        sense_pheromone: bool = True,
        avoid_own: bool = True,
        avoid_others: bool = True,
        shared_lanes: bool = True,
        follow_trail: bool = True,
        recruit: bool = True,
        avoid_threshold: float = 0.1,
        covered_run: int = 3,
        follow_threshold: float = 0.02,
        follow_ratio: float = 0.5,
        recruit_threshold: float = 1.5,
        recruit_cooldown: int = 150,
        recruit_distance: int = 8,
        **reactive: Any,
    ) -> None:
        super().__init__(**reactive)
        self.sense_pheromone = check_bool("sense_pheromone", sense_pheromone)
        self.avoid_own = check_bool("avoid_own", avoid_own)
        self.avoid_others = check_bool("avoid_others", avoid_others)
        self.use_shared_lanes = check_bool("shared_lanes", shared_lanes)
        self.follow_trail = check_bool("follow_trail", follow_trail)
        self.recruit = check_bool("recruit", recruit)
        self.travel_level = check_int("travel_level", travel_level, 0)
        self.trail_level = check_optional("trail_level", trail_level, check_int, 0)
        self.avoid_threshold = check_float("avoid_threshold", avoid_threshold, 0.0)
        self.covered_run = check_int("covered_run", covered_run, 1)
        self.follow_threshold = check_float("follow_threshold", follow_threshold, 0.0)
        self.follow_ratio = check_float("follow_ratio", follow_ratio, 0.0, 1.0)
        self.recruit_threshold = check_float("recruit_threshold", recruit_threshold, 0.0)
        self.recruit_cooldown = check_int("recruit_cooldown", recruit_cooldown, 0)
        self.recruit_distance = check_int("recruit_distance", recruit_distance, 0)
        self._reset_run()

    def _reset_run(self) -> None:
        """Forget the run of marked cells ahead counted along a lane."""
        self._covered_cells = 0
        self._covered_at: tuple[int, int] | None = None

    def on_reset(self) -> None:
        super().on_reset()
        if self.knowledge.pheromone_radius < 1:
            raise ValueError(
                "stigmergic reads the pheromone next to the robot: pheromone_radius=0 "
                "senses only its own cell (use 1 or more)"
            )
        top = self.n_levels - 1
        for name, level in (("travel_level", self.travel_level), ("trail_level", self.trail_level)):
            if level is not None and level > top:
                raise ValueError(
                    f"{name}={level}: the world has deposit levels 0…{top} (n_deposit_levels)"
                )
        self._trail = top if self.trail_level is None else self.trail_level
        self._following: str | None = None  # OWN or OTHERS while on a trail
        self._trail_home = (0, 0)
        self._trail_visited: set[tuple[int, int]] = set()
        self._trail_waited = 0
        self._look_turns = 0
        self._recruit_after = 0
        self._reset_run()

    # -- deposits -----------------------------------------------------------------------

    def deposit_level(self, motion: int) -> int:
        # One deposit per cell entered: marks laid while turning on the spot would
        # make hot spots that a trail-follower takes for the trail's strong end.
        if motion == GRAB:
            return self._trail
        if motion != FORWARD:
            return 0
        if self.carrying:
            return self._trail
        if self._following or self.phase != FORAGE:
            # Marks along the walls would say nothing of the lanes, and many robots'
            # laps add up to what reads as a return trail.
            return 0
        return self.travel_level

    def on_grab(self) -> None:
        super().on_grab()
        self._following = None
        self._look_turns = 0

    def on_delivery(self) -> None:
        super().on_delivery()
        self._look_turns = 0
        if self.follow_trail:
            self._start_trail(OWN)
        else:
            self._following = None

    def shared_lanes(self) -> bool:
        return self.use_shared_lanes

    # -- searching: trails, the look round, recruitment, the sweep ------------------------------

    def explore(self) -> tuple[int, str]:
        if self._following:
            step = self._follow()
            if step is not None:
                return step
        if self._look_turns:
            self._look_turns -= 1
            return TURN_LEFT, "look around"
        if self.recruit and self.steps >= self._recruit_after and self._trail_nearby():
            self._start_trail(OTHERS)
            self._recruit_after = self.steps + self.recruit_cooldown
            step = self._follow()
            if step is not None:
                return step
        return self.wander()

    def window(self, key: str) -> list[list[float]]:
        """The pheromone window ``key`` as nested lists, row 0 ahead; all zeros when
        the robot does not sense pheromone."""
        window = self.observation[key]
        if not self.sense_pheromone:
            return [[0.0] * window.shape[1] for _ in range(window.shape[0])]
        return window.tolist()

    def _trail_nearby(self) -> bool:
        """Whether a cell next to the robot holds a return trail of another robot."""
        if not self.sense_pheromone:
            return False
        goal = self._nearest(self.goal_cells[1])
        if goal is None:
            return False
        if abs(goal[0] - self.row) + abs(goal[1] - self.col) < self.recruit_distance:
            return False
        window = self.observation[OTHERS]
        c = window.shape[0] // 2
        return float(window[c - 1 : c + 2, c - 1 : c + 2].max()) >= self.recruit_threshold

    def _start_trail(self, key: str) -> None:
        self._following = key
        self._trail_visited = set()
        self._trail_waited = 0
        self._trail_home = (self.row, self.col)  # own trail: the delivery cell

    def _homeward(self, cell: tuple[int, int]) -> int:
        """How far ``cell`` lies from where the followed trail leads in: cells (row +
        column) to the delivery cell for the own trail; for another robot's, which ends
        at a goal cell of its choosing, cells from the goal's wall, the one distance
        that every trail into the goal reduces at each step."""
        if self._following == OWN:
            home = self._trail_home
            return abs(cell[0] - home[0]) + abs(cell[1] - home[1])
        origin, bounds = self.goal_origin or (0, 0), self.bounds
        if bounds is not None and origin[0] in (bounds.row_min, bounds.row_max):
            return abs(cell[0] - origin[0])
        return abs(cell[1] - origin[1])

    def _follow(self) -> tuple[int, str] | None:
        """One step outward along the trail followed; None at its end (after a look
        round where the trail led somewhere).

        The cells already passed on this run are excluded: they are the newer,
        stronger end of the trail; so are cells nearer where the trail leads in
        (:meth:`_homeward`) than the robot, which pheromone diffused from the trail,
        not the trail, has reached.
        """
        key = self._following
        field = self.window(key)
        centre = len(field) // 2
        here = field[centre][centre]
        f_row, f_col = STEP[self.heading]
        r_row, r_col = STEP[(self.heading + 2) % 8]
        distance = self._homeward((self.row, self.col))
        best, best_turn, best_cell = -1.0, 0, None
        for (d_i, d_j), turn in CANDIDATES:
            ahead, across = -d_i, d_j
            cell = (
                self.row + ahead * f_row + across * r_row,
                self.col + ahead * f_col + across * r_col,
            )
            if cell in self._trail_visited:
                continue
            if self._homeward(cell) < distance:
                continue
            value = field[centre + d_i][centre + d_j]
            if value > best:
                best, best_turn, best_cell = value, turn, cell
        if best_cell is None or best < self.follow_threshold or best < self.follow_ratio * here:
            self._end_trail(key)
            return None
        label = "follow trail" if key == OWN else "recruited: follow trail"
        if best_turn == 0:
            if self.laser == 0:  # a robot in the way, most likely coming down the trail
                self._trail_waited += 1
                if self._trail_waited > TRAIL_WAIT:
                    self._following = None
                    return None
                return STAY, label
            self._trail_waited = 0
            self._trail_visited.add((self.row, self.col))
            return FORWARD, label
        turn = TURN_RIGHT if best_turn > 0 else TURN_LEFT
        self.queue_motions([turn] * (abs(best_turn) - 1), label)
        return turn, label

    def _end_trail(self, key: str) -> None:
        """At a trail's end: look round where it led somewhere (the cluster)."""
        self._following = None
        if key == OWN or len(self._trail_visited) >= RECRUIT_LOOK_AFTER:
            self._look_turns = LOOK_ROUND

    def column_rule_allowed(self) -> bool:
        # Faint heat would pull the robot off its trail, which leads to surer heat.
        return not self._following

    # -- sweeping: marked ground is covered ground ----------------------------------------------

    def covered_ahead(self) -> bool:
        here = (self.row, self.col)
        previous = self._covered_at
        d_row, d_col = STEP[self.heading]
        in_a_row = previous is not None and (previous[0] + d_row, previous[1] + d_col) == here
        self._covered_at = here
        if not self._marked_ahead():
            self._covered_cells = 0
            return False
        self._covered_cells = self._covered_cells + 1 if in_a_row else 1
        if self._covered_cells >= self.covered_run:
            self._reset_run()
            return True
        return False

    def _marked_ahead(self) -> bool:
        """Whether the cell ahead carries enough of the marks the robot reads."""
        if not self.sense_pheromone:
            return False
        threshold, observation = self.avoid_threshold, self.observation
        c = observation[OWN].shape[0] // 2
        if self.avoid_others and observation[OTHERS][c - 1, c].item() >= threshold:
            return True
        return self.avoid_own and observation[OWN][c - 1, c].item() >= threshold
