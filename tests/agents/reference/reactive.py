"""``reactive``: the robot of the Matlab foraging study this project extends (§4, App. A).

The robot senses only its own laser, colour, thermal, compass and load readings,
knows a priori that the goal lies along a wall, and keeps one piece of
deliberative state, as the paper's robot does: its position by dead reckoning.
Each call of :meth:`ReactivePolicy.act` reads the observation once, before any
rule runs, so no rule acts on stale readings (the paper's own bug, §6).

## Behaviours, highest priority first
1. ``detect_goal`` — carrying a target and standing on its goal: drop it there.
2. ``detect_reward`` — carrying nothing and standing on a target (type A; type B
   too in the staged mode once the observation's ``stage`` is 1): grab it.
3. ``detect_avoid`` — standing on a type B that is not a target: remember the
   cell (it is left where it lies, and its heat is discounted from now on).
4. A manoeuvre already under way (a turn of 90° is two 45° actions; avoiding an
   obstacle is "turn 90°, move two cells") continues, unless its next forward
   move is blocked, which cancels it.
5. ``move_to_goal`` — carrying: reduce the row and column offsets to the nearest
   known cell of the load's goal; ``detect_obstacle`` runs before every forward
   move.
6. ``detect_object`` — the thermal rule: sum the 3×3 reading; if it is not zero, the
   column with the largest sum gives the direction (middle: forward); for a side
   column whose near (third) row is hotter than its far (first) row the robot
   turns sharply (90° now), otherwise it moves forward and then turns.
7. ``wander`` — an S-shaped sweep from the nearest corner (:mod:`agents.sweep`).

Before all of them, once: ``find_goal`` — move in the facing direction until
blocked, turn 90° left, repeat until the colour sensors see goal A; the cell where
that happens is the goal's (0, 0).

## Choices where the paper is silent or ambiguous
Each departure from the paper is listed, with the passage it reads, in docs/fidelity.md;
four of them have a switch back to the paper's reading (``diagonal``, ``lap``,
``approach_origin``, ``hot_cell_target``; all four together are the registry's
``paper_faithful`` variant). The defaults are the project's robot:
* **A lap of the walls.** After finding the goal the robot keeps following the
  walls until it is back at (0, 0). The lap teaches it the arena's extent (the
  bounding box of the cells visited) and the whole goal, which the sweep's
  corners and lanes need, and which the paper's robot had as constants.
  Type A met on the way is grabbed and dropped when the lap reaches the goal.
* **Cardinal headings only.** All turns are by 90° (two actions), so the robot
  moves along rows and columns and the thermal window is always a square; the
  paper notes that 45° turns overshoot resources (§6).
* **Thermal rule, grid version.** A window cell reading at least
  ``resource_heat`` (a resource's own cell reads 1 ± noise, a neighbour at most
  0.8 + noise) is taken to be a resource and becomes a target cell, reached by
  the navigator: this is what stops the circling that the column rule alone
  produces on a grid. The column rule steers only while no such cell is in view,
  for at most ``heat_patience`` consecutive decisions. Heat that known type-B
  cells would emit (``1 − d/(heat_radius+1)``) is subtracted first.
* **Obstacle avoidance.** "An obstacle 1–3 ahead" means a laser reading of 0–2;
  it only counts when the obstacle lies before the navigation target, which
  resolves the paper's conflict with the wall behind the goal. The robot turns
  toward the side where its target lies (or keeps the side it chose last time,
  so that consecutive avoidances do not undo each other) and moves two cells,
  one more for each avoidance in quick succession (the paper's "increasing the
  amount of perturbation").
* **Wander.** Lanes are ``2 · heat_radius + 1`` cells apart (the thermal
  window reaches one column to either side, and heat spreads ``heat_radius``
  cells), so a resource anywhere between two lanes warms one of them. The first
  sweep runs parallel to the goal's wall; after a complete sweep the next one has
  the other orientation. After each delivery the sweep restarts from the corner
  nearest the robot, as the paper's robot does.
* **Wall following waits.** The laser also sees robots; before turning at a
  reading of 0 the robot waits ``wall_wait`` steps (staying costs no move or
  turn), so that a passing robot is not taken for a wall.
* **Watchdog** (:mod:`agents.watchdog`). A state ``(row, col, heading)`` visited
  ``watchdog_repeats`` times without a grab or a drop is a loop. The robot then
  gives up what it was heading for (a heat target, the goal cell, the waypoint),
  turns a random multiple of 90° and moves a few cells, more at each successive
  detection. The loop it meets most is the thermal rule's own: near a known type
  B, noise can push a resource's discounted reading below ``resource_heat``, and
  the column rule's sharp turns then alternate on the spot; in teams, robots
  crowding the goal cause the rest.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from agents.base import Policy
from agents.validation import check_bool, check_float, check_int, check_optional
from reference.odometry import (
    DROP,
    FLOOR,
    FORWARD,
    GOAL_A,
    GOAL_B,
    GRAB,
    STAY,
    STEP,
    TURN_LEFT,
    TURN_RIGHT,
    TYPE_A,
    TYPE_B,
    Navigator,
    action_table,
    diagonal_direction,
    surface,
    turn_towards,
)
from reference.sweep import Bounds, Sweep
from reference.watchdog import LoopWatchdog
from stigmergy.constants import decode_action

_GOAL_SURFACE = (FLOOR, GOAL_A, GOAL_B)  # by carried type
_MOVING = (FORWARD, TURN_LEFT, TURN_RIGHT)

FIND_GOAL, LAP, FORAGE = "find goal", "follow walls", "forage"
CORNER = "locate corner"


def _ahead_distance_diagonal(heading: int, d_row: int, d_col: int) -> int:
    """Cells still to go along ``heading`` (any of the 8) toward an offset while it is the
    paper's "closer horizontally and vertically, if possible" step; 0 when it is not."""
    wanted, distance = diagonal_direction(0, 0, d_row, d_col)
    return distance if wanted == heading else 0


def _ahead_distance(heading: int, d_row: int, d_col: int) -> int:
    """Cells still to go along ``heading`` toward an offset, 0 if it does not help."""
    if heading == 0:
        return -d_row if d_row < 0 else 0
    if heading == 2:
        return d_col if d_col > 0 else 0
    if heading == 4:
        return d_row if d_row > 0 else 0
    if heading == 6:
        return -d_col if d_col < 0 else 0
    return 0


class ReactivePolicy(Policy):
    """The paper's reactive robot; see the module docstring for the rules.

    ## Hooks for subclasses
    A subclass changes the robot by overriding these methods (each is called by
    :meth:`act` at one point of the decision, and the defaults are the paper's robot);
    :class:`~agents.stigmergic.StigmergicPolicy` is built from them alone.

    * :meth:`on_reset` — set up the subclass's own episode state; call ``super()``
      first. The knowledge (``self.knowledge``) and every attribute below are set.
    * :meth:`decide` — the whole decision, ``(motion, label)``, after this step's
      readings are taken in; the behaviours in priority order by default.
    * :meth:`explore` — nothing carried, nothing to grab, no heat to follow: what
      to do, ``(motion, label)``; by default :meth:`wander`.
    * :meth:`covered_ahead` — while sweeping, whether the lane ahead is already
      covered (True ends the lane here); by default False.
    * :meth:`column_rule_allowed` — whether faint heat (no cell hot enough to hold a
      resource) may steer the robot now; by default True.
    * :meth:`deposit_level` — the deposit level to send with a motion; by default 0.
    * :meth:`shared_lanes` — whether sweeps lay their lanes from the low wall whichever
      corner they start from (:class:`~agents.sweep.Sweep`); by default False.
    * :meth:`on_grab`, :meth:`on_delivery` — told when the robot grabs a target or
      delivers one; call ``super()``, which forgets the aims the event fulfils.

    What a hook may read: this step's readings ``laser``, ``heading``, ``surface``,
    ``carrying``, ``stage``, ``thermal`` and the whole ``observation``; the dead
    reckoned ``row`` and ``col``; ``steps`` taken; what the robot has learnt
    (``goal_cells``, ``known_b``, ``known_solid``, ``bounds``). To commit the robot to
    several actions, :meth:`queue_motions` them.

    Args:
        watchdog: Detect loops and perturb the robot out of them.
        watchdog_repeats: Visits of one ``(row, col, heading)`` state, without a
            grab or drop, that count as a loop.
        watchdog_window: Steps after which the watchdog forgets old visits.
        lane_spacing: Cells between sweep lanes; default ``2 · heat_radius + 1``.
        waypoint_step: Cells between waypoints along a lane.
        resource_heat: Thermal reading taken to mean "a resource lies on that cell".
        min_heat: Total thermal reading below which nothing is sensed.
        heat_patience: Consecutive column-rule decisions before heat without a
            target cell is ignored for a while.
        wall_wait: Steps to wait at a laser reading of 0 before turning while
            following walls.
        restart_sweep: After a delivery, start a new sweep from the nearest corner
            (the paper); False resumes the interrupted sweep where it was left, a
            memory the paper's robot did not have (an ablation for the
            stigmergic comparison).
        diagonal: Let the robot face and move along the 8 headings, as the paper's
            robot did (its turns are 45° units, §6): heat is read on diagonal headings
            too (the thermal window is then the world's diamond), the column rule turns
            45° (90° for a sharp turn), and move_to_goal steps diagonally while both
            offsets remain. False keeps the robot on cardinal headings.
        lap: After finding the goal, follow the walls back to it to learn the arena
            (the project's choice); False is the paper's order: the robot goes on
            along the goal's wall to the corner ahead, and the arena's size, which it
            knows a priori, gives it the rest of the arena from that corner.
        approach_origin: Carrying, head for the goal's (0, 0), the cell where the goal
            was found (the paper); False heads for the nearest known goal cell.
        hot_cell_target: Take a thermal cell reading at least ``resource_heat`` for a
            resource and make it a target (the project's choice); False leaves all the
            steering to the paper's column rule.
    """

    name = "reactive"
    #: The batched twin, compiled over all robots (the experiments use it for whole teams).


    def __init__(
        self,
        *,
        watchdog: bool = True,
        watchdog_repeats: int = 4,
        watchdog_window: int = 800,
        lane_spacing: int | None = None,
        waypoint_step: int = 4,
        resource_heat: float = 0.89,
        min_heat: float = 0.1,
        heat_patience: int = 12,
        wall_wait: int = 1,
        restart_sweep: bool = True,
        diagonal: bool = False,
        lap: bool = True,
        approach_origin: bool = False,
        hot_cell_target: bool = True,
    ) -> None:
        super().__init__()
        self.use_watchdog = check_bool("watchdog", watchdog)
        self.restart_sweep = check_bool("restart_sweep", restart_sweep)
        self.watchdog_repeats = check_int("watchdog_repeats", watchdog_repeats, 2)
        self.watchdog_window = check_int("watchdog_window", watchdog_window, self.watchdog_repeats)
        self.lane_spacing = check_optional("lane_spacing", lane_spacing, check_int, 1)
        self.waypoint_step = check_int("waypoint_step", waypoint_step, 1)
        self.resource_heat = check_float("resource_heat", resource_heat, 0.0)
        self.min_heat = check_float("min_heat", min_heat, 0.0)
        self.heat_patience = check_int("heat_patience", heat_patience, 0)
        self.wall_wait = check_int("wall_wait", wall_wait, 0)
        self.diagonal = check_bool("diagonal", diagonal)
        self.lap = check_bool("lap", lap)
        self.approach_origin = check_bool("approach_origin", approach_origin)
        self.hot_cell_target = check_bool("hot_cell_target", hot_cell_target)
        # 45° actions of the column rule's ordinary turn: 90° on cardinal headings.
        self._heat_turn = 1 if diagonal else 2

    # -- episode start -----------------------------------------------------------------

    def on_reset(self) -> None:
        """Hook: the episode's state, from the knowledge; a subclass calls ``super()``
        first, then sets up its own."""
        self._learn_knowledge()
        self._reset_odometry()
        self._reset_memory()
        self._reset_behaviours()

    def _learn_knowledge(self) -> None:
        """What the robot knows a priori, in the forms its rules use."""
        knowledge = self.knowledge
        self.n_levels = knowledge.n_deposit_levels
        self._actions = action_table(self.n_levels)
        heat_radius = self.heat_radius = knowledge.heat_radius
        # Heat a resource gives a cell at offset (d_row, d_col), over-estimated by
        # the thermal noise so that what is left of a known type B does not steer.
        self._b_heat = [
            [
                max(0.0, 1.0 - (d_row**2 + d_col**2) ** 0.5 / (heat_radius + 1)) * 1.15
                if d_row**2 + d_col**2 <= heat_radius**2
                else 0.0
                for d_col in range(-heat_radius, heat_radius + 1)
            ]
            for d_row in range(-heat_radius, heat_radius + 1)
        ]
        self.half_width = heat_radius
        self.spacing = self.lane_spacing or 2 * heat_radius + 1
        self.collect_type_b = knowledge.collect_type_b
        self.laser_range = knowledge.laser_range
        self.arena_size = (knowledge.arena_height, knowledge.arena_width)  # (rows, cols)

    def _reset_odometry(self) -> None:
        """Dead reckoning, from the start cell."""
        self.row = self.col = 0
        self.heading = 0
        self.last_motion = STAY
        self.steps = 0
        self._bbox = [0, 0, 0, 0]
        self._bbox_grew = 0

    def _reset_memory(self) -> None:
        """What the robot has learnt: nothing yet."""
        self.phase = FIND_GOAL
        self.goal_origin: tuple[int, int] | None = None
        self.goal_cells: dict[int, set[tuple[int, int]]] = {1: set(), 2: set()}
        self.known_b: set[tuple[int, int]] = set()
        self.known_solid: set[tuple[int, int]] = set()
        self.ignored: dict[tuple[int, int], int] = {}
        self.bounds: Bounds | None = None
        # Walls met while locating a corner without the lap: cardinal heading → the
        # row or column of the arena's last cells that way.
        self.walls: dict[int, int] = {}
        self._side_check: int | None = None

    def _reset_behaviours(self) -> None:
        """The behaviours' own state: no manoeuvre, target, sweep or loop yet."""
        self._queue: list[int] = []
        self._queue_label = "avoid obstacle"
        self._perturbing = False
        self._waited = 0
        self._lap_start = 0
        self.heat_target: tuple[int, int] | None = None
        self._goal_target: tuple[int, int] | None = None
        self._heat_target_deadline = 0
        self._heat_steps = 0
        self._heat_ignore_until = 0
        self._avoid_side = TURN_LEFT
        self._avoid_until = -1
        self._avoid_streak = 0
        self._side_forced_until = -1
        self.sweep: Sweep | None = None
        self._sweep_rows = True
        self._waypoint: tuple[int, int] | None = None
        self._waypoint_deadline = 0
        self.watchdog = LoopWatchdog(self.watchdog_repeats, self.watchdog_window)
        self._escalation = 0

    # -- the step ------------------------------------------------------------------------

    def act(self, observation: Mapping[str, np.ndarray]) -> int:
        self._read(observation)
        motion, label = self.decide()
        self.last_motion = motion
        self.behaviour = label
        return self._actions[motion][self.deposit_level(motion)]

    def overridden(self, observation: Mapping[str, np.ndarray], action: int) -> None:
        """This step's action was chosen by hand (``stigmergy play``): read the
        observation as :meth:`act` would and remember the motion taken, so that dead
        reckoning stays exact when the robot is handed back; a manoeuvre under way is
        dropped."""
        self._read(observation)
        self.last_motion = decode_action(action)[0]
        self._queue.clear()
        self.behaviour = "manual"

    @property
    def position(self) -> tuple[int, int]:
        """Dead-reckoned ``(row, col)`` offset from the start cell."""
        return self.row, self.col

    def _read(self, observation: Mapping[str, np.ndarray]) -> None:
        """Take in this step's readings, once, before any rule runs."""
        self.steps += 1
        # ``.item()`` turns a 1-element array into a Python int several times faster
        # than ``int(array[0])``; act() runs every robot-step.
        if self.last_motion == FORWARD and not observation["blocked"].item():
            d_row, d_col = STEP[self.heading]
            self.row += d_row
            self.col += d_col
            self._grow_bbox()
        heading = self.heading = observation["heading"].item()
        laser = self.laser = observation["laser"].item()
        green, blue = observation["colour"].tolist()
        kind = self.surface = surface(green, blue)
        self.carrying = observation["carrying"].item()
        self.stage = observation["stage"].item()
        self.thermal = observation["thermal"]
        self.observation = observation
        if kind != FLOOR:
            here = (self.row, self.col)
            if kind == GOAL_A:
                self.goal_cells[1].add(here)
            elif kind == GOAL_B:
                self.goal_cells[2].add(here)
            elif kind == TYPE_B:
                self.known_b.add(here)
        elif self.known_b and (self.row, self.col) in self.known_b:
            self.known_b.discard((self.row, self.col))  # taken away by someone
        if laser <= 2 and (not heading & 1 or self.diagonal):
            d_row, d_col = STEP[heading]
            reach = laser + 1
            self.known_solid.add((self.row + reach * d_row, self.col + reach * d_col))
        if (
            self.use_watchdog
            and self.last_motion in _MOVING
            and self.watchdog.visit(self.row, self.col, heading)
        ):
            self._perturb()

    def _grow_bbox(self) -> None:
        box = self._bbox
        grew = False
        if self.row < box[0]:
            box[0], grew = self.row, True
        elif self.row > box[1]:
            box[1], grew = self.row, True
        if self.col < box[2]:
            box[2], grew = self.col, True
        elif self.col > box[3]:
            box[3], grew = self.col, True
        if grew:
            self._bbox_grew = self.steps
            if self.bounds is not None and self.lap:
                self.bounds = Bounds(*box)

    def deposit_level(self, motion: int) -> int:
        """Hook: the deposit level sent with ``motion`` (0 … n_levels − 1); none by default."""
        return 0

    def _b_is_target(self) -> bool:
        return self.collect_type_b and self.stage == 1

    # -- decisions -----------------------------------------------------------------------

    def decide(self) -> tuple[int, str]:
        """Hook: this step's ``(motion, label)``, the readings taken in; the behaviours in
        priority order (see the module docstring)."""
        if self.phase != FORAGE:
            return self._find_goal()
        surface_here, carrying = self.surface, self.carrying
        b_target = self._b_is_target()
        if carrying and surface_here == _GOAL_SURFACE[carrying] and (carrying == 1 or b_target):
            self.on_delivery()
            return DROP, "detect goal: drop"
        if not carrying and (surface_here == TYPE_A or (surface_here == TYPE_B and b_target)):
            self.on_grab()
            return GRAB, "detect reward: grab"
        queued = self._queued()
        if queued is not None:
            return queued
        if carrying:
            return self._return_to_goal()
        heat = self._detect_object(b_target)
        if heat is not None:
            return heat
        if surface_here == TYPE_B:
            motion, _ = self.explore()
            return motion, "detect avoid: leave type B"
        return self.explore()

    def explore(self) -> tuple[int, str]:
        """Hook: ``(motion, label)`` with nothing carried, nothing to grab and no heat to
        follow; by default :meth:`wander`."""
        return self.wander()

    def covered_ahead(self) -> bool:
        """Hook: while sweeping along a lane, whether the cell ahead is known to be
        covered already (True ends the lane here); never by default."""
        return False

    def column_rule_allowed(self) -> bool:
        """Hook: whether faint heat may steer the robot now (the paper's column rule);
        always by default."""
        return True

    def shared_lanes(self) -> bool:
        """Hook: whether a new sweep lays its lanes from the low wall whichever corner it
        starts from (the same lanes for every sweep of one orientation); no by default."""
        return False

    def queue_motions(self, motions: Sequence[int], label: str) -> None:
        """Commit the robot to ``motions`` on the next steps, in order, under ``label``.

        A queued forward move that the laser shows blocked cancels the rest.
        """
        self._queue = list(reversed(motions))
        self._queue_label = label

    def _queued(self) -> tuple[int, str] | None:
        if not self._queue:
            self._perturbing = False
            return None
        label = "watchdog: perturb" if self._perturbing else self._queue_label
        if self._queue[-1] == FORWARD and self.laser == 0:
            if self._perturbing:
                return (TURN_LEFT if self.rng.random() < 0.5 else TURN_RIGHT), label
            self._queue.clear()
            # The side we chose is blocked too: next time, try the other one.
            self._avoid_side = TURN_RIGHT if self._avoid_side == TURN_LEFT else TURN_LEFT
            self._side_forced_until = self.steps + 30
            return None
        return self._queue.pop(), label

    def on_grab(self) -> None:
        """Hook: the robot grabs a target now; call ``super()``, which forgets the heat
        target and the goal cell it was heading for."""
        self._goal_target = None
        self.heat_target = None
        self._heat_steps = 0
        self.known_b.discard((self.row, self.col))
        self.watchdog.progress()
        self._escalation = 0

    def on_delivery(self) -> None:
        """Hook: the robot delivers its load now; call ``super()``, which drops the
        manoeuvre under way and (with ``restart_sweep``) the sweep."""
        self._goal_target = None
        self.watchdog.progress()
        self._escalation = 0
        self._queue.clear()
        if self.restart_sweep:
            self.sweep = None  # the paper's robot restarts its sweep from the nearest corner

    # -- find_goal and the lap of the walls ------------------------------------------------

    def _find_goal(self) -> tuple[int, str]:
        here = (self.row, self.col)
        if self.phase == FIND_GOAL and self.surface == GOAL_A:
            self.goal_origin = here
            self.phase = LAP
            self._lap_start = self.steps
            if not self.lap:
                self._start_corner_search()
        if self.carrying == 1 and self.surface == GOAL_A:
            self.watchdog.progress()
            return DROP, "detect goal: drop"
        if not self.carrying and self.surface == TYPE_A:
            self.watchdog.progress()
            return GRAB, "detect reward: grab"
        if self.phase == LAP and self._lap_complete(here):
            self._start_foraging()
            return self.decide()
        if self.phase == CORNER and self._corner_located():
            self._start_foraging()
            return self.decide()
        queued = self._queued()
        if queued is not None:
            return queued[0], self.phase
        if self.heading & 1:
            return TURN_LEFT, "align"  # a diagonal start: back to a cardinal heading
        if self.laser == 0:
            if self._waited < self.wall_wait:
                self._waited += 1
                return STAY, self.phase
            self._waited = 0
            if self.phase == CORNER:
                self._wall_ahead()
            self._queue, self._queue_label = [TURN_LEFT], self.phase
            return TURN_LEFT, self.phase
        self._waited = 0
        return FORWARD, self.phase

    def _lap_complete(self, here: tuple[int, int]) -> bool:
        if self.steps - self._lap_start < 8:
            return False
        if here == self.goal_origin:
            return True
        box = self._bbox
        perimeter = 2 * (box[1] - box[0] + box[3] - box[2]) + 40
        return self.steps - max(self._bbox_grew, self._lap_start) > perimeter

    # -- without the lap: the corner ahead and the arena's size ---------------------------

    def _start_corner_search(self) -> None:
        """On the goal, without the lap: go on along the goal's wall to the corner ahead.

        Goal cells lie on the arena's border row and obstacles keep a free cell to the
        walls, so a laser reading of 0 along that row can only be the corner's wall. A
        robot that finds the goal facing a wall knows the goal's wall already.
        """
        self.phase = CORNER
        self.walls = {}
        self._side_check = None
        if self.laser == 0 and not self.heading & 1:
            self._record_wall(self.heading)

    def _wall_ahead(self) -> None:
        """A wall ahead while locating the corner: the first one seen from along the
        goal's wall leaves the goal's side open, which the left turn then shows."""
        if self.heading & 1:
            return
        if not self.walls:
            self._side_check = self.heading
        self._record_wall(self.heading)

    def _record_wall(self, heading: int) -> None:
        self.walls[heading] = self.row if heading in (0, 4) else self.col

    def _corner_located(self) -> bool:
        """Whether two perpendicular walls are known (or the search has run too long)."""
        check = self._side_check
        if check is not None and not self._queue and self.heading == (check - 2) % 8:
            # After the left turn at the corner: a wall straight ahead now was on the
            # left; an open view means the goal's wall was on the right.
            self._record_wall((check - 2) % 8 if self.laser == 0 else (check + 2) % 8)
            self._side_check = None
        if len({heading % 4 for heading in self.walls}) == 2:
            return True
        return self.steps - self._lap_start > 2 * sum(self.arena_size) + 40

    def _arena_bounds(self) -> Bounds:
        """The arena in the odometry frame from the walls met and its a-priori size; the
        visited cells' bounding box along an axis no wall has fixed."""
        row_min, row_max, col_min, col_max = self._bbox
        rows, cols = self.arena_size
        walls = self.walls
        if 0 in walls:
            row_min, row_max = walls[0], walls[0] + rows - 1
        elif 4 in walls:
            row_min, row_max = walls[4] - rows + 1, walls[4]
        if 6 in walls:
            col_min, col_max = walls[6], walls[6] + cols - 1
        elif 2 in walls:
            col_min, col_max = walls[2] - cols + 1, walls[2]
        return Bounds(row_min, row_max, col_min, col_max)

    def _start_foraging(self) -> None:
        self.phase = FORAGE
        self._queue.clear()
        self.bounds = Bounds(*self._bbox) if self.lap else self._arena_bounds()
        origin = self.goal_origin or (self.row, self.col)
        # The first sweep runs parallel to the goal's wall.
        self._sweep_rows = origin[0] in (self.bounds.row_min, self.bounds.row_max)
        self.watchdog.progress()

    # -- movement ---------------------------------------------------------------------

    def _go_to(self, target: tuple[int, int], label: str) -> tuple[int, str] | None:
        """One step toward ``target`` with obstacle avoidance; None once there. With
        ``diagonal``, the paper's step closer "horizontally and vertically, if possible"."""
        heading = self.heading
        d_row, d_col = target[0] - self.row, target[1] - self.col
        if self.diagonal:
            distance = _ahead_distance_diagonal(heading, d_row, d_col)
        else:
            distance = _ahead_distance(heading, d_row, d_col)
        if not distance:
            if self.diagonal:
                wanted, distance = diagonal_direction(self.row, self.col, target[0], target[1])
            else:
                wanted, distance = Navigator.direction(
                    self.row, self.col, heading, target[0], target[1]
                )
            if distance == 0:
                return None
            return turn_towards(heading, wanted), label
        if self.laser < distance and self.laser <= 2:
            return self._avoid(target)
        return FORWARD, label

    def _avoid(self, target: tuple[int, int]) -> tuple[int, str]:
        """detect_obstacle: turn 90° and move two cells (more if it keeps happening)."""
        recent = self.steps <= self._avoid_until
        if self.steps <= self._side_forced_until or recent:
            side = self._avoid_side
        else:
            r_row, r_col = STEP[(self.heading + 2) % 8]
            across = (target[0] - self.row) * r_row + (target[1] - self.col) * r_col
            if across > 0:
                side = TURN_RIGHT
            elif across < 0:
                side = TURN_LEFT
            else:
                side = TURN_LEFT if self.rng.random() < 0.5 else TURN_RIGHT
        self._avoid_streak = self._avoid_streak + 1 if recent else 0
        self._avoid_side = side
        self._avoid_until = self.steps + 25
        moves = 2 + min(self._avoid_streak, 4)
        self._queue = [FORWARD] * moves + [side]
        self._queue_label = "avoid obstacle"
        return side, "avoid obstacle"

    def _return_to_goal(self) -> tuple[int, str]:
        target = self._goal_target
        if target is None or self.ignored.get(target, -1) > self.steps:
            target = self._goal_target = self._goal_cell()
        if target is None:
            return self._wall_follow("find goal")
        step = self._go_to(target, "move to goal")
        if step is None:  # on a remembered goal cell that does not read as one
            self.ignored[target] = self.steps + 500
            return STAY, "move to goal"
        return step

    def _goal_cell(self) -> tuple[int, int] | None:
        """The goal cell to head for: the goal's (0, 0) with ``approach_origin`` (while it
        is not ignored), otherwise the nearest known cell of the load's goal."""
        origin = self.goal_origin
        if (
            self.approach_origin
            and self.carrying == 1
            and origin is not None
            and self.ignored.get(origin, -1) <= self.steps
        ):
            return origin
        return self._nearest(self.goal_cells[self.carrying])

    def _nearest(self, cells: set[tuple[int, int]]) -> tuple[int, int] | None:
        """The nearest cell not ignored (Manhattan); among equals the least ``(row, col)``,
        so that the answer does not depend on the order a set iterates in."""
        best, best_distance = None, 1 << 30
        row, col, now = self.row, self.col, self.steps
        for cell in cells:
            if self.ignored.get(cell, -1) > now:
                continue
            distance = abs(cell[0] - row) + abs(cell[1] - col)
            if distance < best_distance or (distance == best_distance and cell < best):
                best, best_distance = cell, distance
        return best

    def _wall_follow(self, label: str) -> tuple[int, str]:
        if self.laser == 0:
            self._queue, self._queue_label = [TURN_LEFT], label
            return TURN_LEFT, label
        return FORWARD, label

    # -- detect_object: the thermal rule -------------------------------------------------------

    def _detect_object(self, b_target: bool) -> tuple[int, str] | None:
        """detect_object: a step toward heat, or None when there is none to follow."""
        label = "detect object: approach heat"
        if self.heat_target is not None:
            step = self._approach_heat_target(label)
            if step is not None:
                return step
        if b_target and self.known_b:
            remembered = self._nearest(self.known_b)
            if remembered is not None:
                return self._set_heat_target(remembered, "collect type B")
        if self.steps < self._heat_ignore_until or (self.heading & 1 and not self.diagonal):
            return None
        heat = self._sensed_heat(b_target)
        if heat is None:
            self._heat_steps = 0
            return None
        # A cell hot enough to hold a resource: go there.
        flat = heat[0] + heat[1] + heat[2]
        if self.hot_cell_target and max(flat) >= self.resource_heat:
            best = self._hottest_new_cell(flat)
            if best is not None:
                return self._set_heat_target(best, label)
        if not self.column_rule_allowed():
            return None
        self._heat_steps += 1
        if self._heat_steps > self.heat_patience:
            self._heat_steps = 0
            self._heat_ignore_until = self.steps + 2 * self.heat_patience
            return None
        return self._column_rule(heat, label)

    def _approach_heat_target(self, label: str) -> tuple[int, str] | None:
        """A step toward the heat target; None (and the target dropped) once reached,
        overdue or unreachable."""
        target = self.heat_target
        if (self.row, self.col) == target or self.steps > self._heat_target_deadline:
            self.ignored[target] = self.steps + 2000
            self.heat_target = None
            return None
        step = self._go_to(target, label)
        if step is None:
            self.heat_target = None
        return step

    def _sensed_heat(self, b_target: bool) -> list[list[float]] | None:
        """The 3×3 thermal reading, less the heat of known type-B cells that are not
        targets; None when what is left is below ``min_heat``."""
        heat = self.thermal.tolist()
        if sum(heat[0] + heat[1] + heat[2]) < self.min_heat:
            return None
        if self.known_b and not b_target:
            heat = self._discount_known_b(heat)
            if sum(heat[0] + heat[1] + heat[2]) < self.min_heat:
                return None
        return heat

    def _hottest_new_cell(self, flat: list[float]) -> tuple[int, int] | None:
        """The hottest window cell reading at least ``resource_heat`` that is neither
        ignored nor a known type B (the last of equals, row-major)."""
        best, best_heat = None, self.resource_heat
        for k, value in enumerate(flat):
            if value >= best_heat:
                cell = self._window_cell(k)
                if self.ignored.get(cell, -1) <= self.steps and cell not in self.known_b:
                    best, best_heat = cell, value
        return best

    def _column_rule(self, heat: list[list[float]], label: str) -> tuple[int, str]:
        """The paper's column rule: toward the hottest column, sharply when its near
        row is the hotter."""
        left = heat[0][0] + heat[1][0] + heat[2][0]
        middle = heat[0][1] + heat[1][1] + heat[2][1]
        right = heat[0][2] + heat[1][2] + heat[2][2]
        if middle >= left and middle >= right:
            if self.laser == 0:
                return self._avoid((self.row, self.col))
            return FORWARD, label
        column, side = (0, TURN_LEFT) if left > right else (2, TURN_RIGHT)
        if heat[2][column] > heat[0][column]:
            self.queue_motions([side], "detect object: sharp turn")
            return side, self._queue_label
        if self.laser == 0:
            self.queue_motions([side] * (self._heat_turn - 1), "detect object: turn")
            return side, self._queue_label
        self.queue_motions([side] * self._heat_turn, "detect object: forward, then turn")
        return FORWARD, self._queue_label

    def _set_heat_target(self, cell: tuple[int, int], label: str) -> tuple[int, str] | None:
        self.heat_target = cell
        self._heat_steps = 0
        distance = abs(cell[0] - self.row) + abs(cell[1] - self.col)
        self._heat_target_deadline = self.steps + 4 * distance + 16
        step = self._go_to(cell, label)
        if step is None:
            self.heat_target = None
        return step

    def _window_cell(self, k: int) -> tuple[int, int]:
        """World cell of thermal window cell ``k`` (row-major; row 0 three cells ahead)."""
        f_row, f_col = STEP[self.heading]
        r_row, r_col = STEP[(self.heading + 2) % 8]
        ahead, across = 3 - k // 3, k % 3 - 1
        return (
            self.row + ahead * f_row + across * r_row,
            self.col + ahead * f_col + across * r_col,
        )

    def _discount_known_b(self, heat: list[list[float]]) -> list[list[float]]:
        """The reading minus the heat that the known type-B cells would emit."""
        reach = self.heat_radius + 4
        row, col = self.row, self.col
        # Sorted: the heat is subtracted in one fixed order, whatever order the set iterates in.
        near = sorted(
            b for b in self.known_b if abs(b[0] - row) <= reach and abs(b[1] - col) <= reach
        )
        if not near:
            return heat
        table, radius = self._b_heat, self.heat_radius
        flat = heat[0] + heat[1] + heat[2]
        for k in range(9):
            cell_row, cell_col = self._window_cell(k)
            value = flat[k]
            for b_row, b_col in near:
                d_row, d_col = cell_row - b_row, cell_col - b_col
                if -radius <= d_row <= radius and -radius <= d_col <= radius:
                    value -= table[d_row + radius][d_col + radius]
            flat[k] = value if value > 0.0 else 0.0
        return [flat[0:3], flat[3:6], flat[6:9]]

    # -- wander: the sweep -------------------------------------------------------------------

    def wander(self) -> tuple[int, str]:
        """``(motion, label)`` of the S-shaped sweep from the nearest corner."""
        for _ in range(64):
            if self.sweep is None or self.sweep.done:
                self._new_sweep()
            waypoint = self.sweep.waypoint()
            if waypoint != self._waypoint:
                self._waypoint = waypoint
                distance = abs(waypoint[0] - self.row) + abs(waypoint[1] - self.col)
                self._waypoint_deadline = self.steps + 3 * distance + 20
            if (
                waypoint == (self.row, self.col)
                or waypoint in self.known_solid
                or self.steps > self._waypoint_deadline
            ):
                self.sweep.advance()
                continue
            step = self._go_to(waypoint, "wander")
            if step is not None:
                if step[0] == FORWARD and self._along_lane() and self.covered_ahead():
                    self.sweep.end_lane_here(self.sweep.along_of(self.row, self.col))
                    continue
                return step
            self.sweep.advance()
        return self._wall_follow("wander")

    def _along_lane(self) -> bool:
        """Whether the robot heads along its lane, past the lane's first waypoint."""
        sweep = self.sweep
        if sweep is None or not sweep.past_first_waypoint:
            return False
        return (self.heading in (2, 6)) == sweep.rows

    def _new_sweep(self) -> None:
        if self.sweep is not None and self.sweep.done:
            self._sweep_rows = not self._sweep_rows  # a full sweep: change orientation
        bounds = self.bounds or Bounds(*self._bbox)
        corner = bounds.nearest_corner(self.row, self.col)
        self.sweep = Sweep(
            bounds,
            corner,
            rows=self._sweep_rows,
            spacing=self.spacing,
            half_width=self.half_width,
            step=self.waypoint_step,
            shared=self.shared_lanes(),
        )
        self._waypoint = None

    # -- the watchdog's way out ---------------------------------------------------------------

    def _perturb(self) -> None:
        """Give up the current aim and make a random move out of the loop."""
        self._escalation += 1
        if self.heat_target is not None:
            self.ignored[self.heat_target] = self.steps + 3000
            self.heat_target = None
        self._heat_ignore_until = self.steps + 40
        if self.carrying:
            target = self._nearest(self.goal_cells[self.carrying])
            if target is not None:
                self.ignored[target] = self.steps + 300
        if self.sweep is not None and not self.sweep.done:
            self.sweep.advance()
        side = TURN_LEFT if self.rng.random() < 0.5 else TURN_RIGHT
        quarters = int(self.rng.integers(1, 4))
        moves = 3 + 2 * min(self._escalation, 5)
        self._queue = [FORWARD] * moves + [side] * (2 * quarters)
        self._perturbing = True
