"""``reactive``: the robot of the Matlab foraging study this project extends (§4, App. A).

The robot senses only its own laser, colour, thermal, compass and load readings,
knows a priori that the goal lies along a wall, and keeps one piece of
deliberative state, as the paper's robot does: its position by dead reckoning.
Each decision reads the observation once, before any rule runs, so no rule acts on
stale readings (the paper's own bug, §6). The rules are written once, compiled, in
:mod:`agents.rules` (one robot's record of named state, :mod:`agents.rules.state`); the
same definition decides for a whole team in the compiled episode loop and for one
robot (:mod:`agents.compiled_policy`).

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
7. ``wander`` — an S-shaped sweep from the nearest corner (:mod:`agents.rules.sweep`).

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
* **Switchable search** (not the paper's; off by default). ``site_fidelity``: after
  each delivery the robot walks back by dead reckoning to the cell of its last grab and
  looks round there (``site_look_turns``) before its search goes on, a private memory
  of the find as in Hecker & Moses' central-place foraging, with no pheromone.
  ``random_walk``: the search is a correlated random walk (on ahead with probability
  ``walk_persistence``, else a 90° turn either way) instead of the sweep; heat is still
  followed and loads are carried home by dead reckoning.
* **Watchdog** (:func:`agents.rules.memory.watchdog_visit`). A state ``(row, col, heading)`` visited
  ``watchdog_repeats`` times without a grab or a drop is a loop. The robot then
  gives up what it was heading for (a heat target, the goal cell, the waypoint),
  turns a random multiple of 90° and moves a few cells, more at each successive
  detection. The loop it meets most is the thermal rule's own: near a known type
  B, noise can push a resource's discounted reading below ``resource_heat``, and
  the column rule's sharp turns then alternate on the spot; in teams, robots
  crowding the goal cause the rest.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.compiled_policy import CompiledPolicy
from agents.params import Param
from agents.params import docstring as params_docstring
from agents.rules import memory
from agents.rules import reactive as rules
from agents.rules.state import REACTIVE_LABELS, ROBOT_SPEC, new_robots
from stigmergy.knowledge import Knowledge

#: The reactive robot's parameters.
PARAMS = (
    Param("watchdog", bool, True, "Detect loops and perturb the robot out of them."),
    Param("watchdog_repeats", int, 4, "Visits of one ``(row, col, heading)`` state, without a "
          "grab or drop, that count as a loop.", low=2),
    Param("watchdog_window", int, 800, "Steps after which the watchdog forgets old visits "
          "(at least ``watchdog_repeats``).", low=2),
    Param("lane_spacing", int, None, "Cells between sweep lanes; None: ``2 · heat_radius "
          "+ 1``.", low=1, optional=True),
    Param("waypoint_step", int, 4, "Cells between waypoints along a lane.", low=1),
    Param("resource_heat", float, 0.89, "Thermal reading taken to mean \"a resource lies "
          "on that cell\".", low=0.0),
    Param("min_heat", float, 0.1, "Total thermal reading below which nothing is sensed.",
          low=0.0),
    Param("heat_patience", int, 12, "Consecutive column-rule decisions before heat without "
          "a target cell is ignored for a while.", low=0),
    Param("wall_wait", int, 1, "Steps to wait at a laser reading of 0 before turning while "
          "following walls.", low=0),
    Param("restart_sweep", bool, True, "After a delivery, start a new sweep from the "
          "nearest corner (the paper); False resumes the interrupted sweep where it was "
          "left, a memory the paper's robot did not have."),
    Param("diagonal", bool, False, "Face and move along the 8 headings, as the paper's "
          "robot did (its turns are 45° units, §6): heat is read on diagonal headings too, "
          "the column rule turns 45° (90° for a sharp turn), and move_to_goal steps "
          "diagonally while both offsets remain. False keeps the robot on cardinal "
          "headings."),
    Param("lap", bool, True, "After finding the goal, follow the walls back to it to learn "
          "the arena (the project's choice); False is the paper's order: on along the "
          "goal's wall to the corner ahead, the arena's a-priori size giving the rest."),
    Param("approach_origin", bool, False, "Carrying, head for the goal's (0, 0), the cell "
          "where the goal was found (the paper); False heads for the nearest known goal "
          "cell."),
    Param("site_fidelity", bool, False, "After a delivery, go back by dead reckoning to the "
          "cell of its last grab and look round there before searching on (Hecker & "
          "Moses' site fidelity, with no pheromone); False searches on from the goal."),
    Param("site_look_turns", int, 6, "Site fidelity: 45° turns of the look round at the "
          "site, the thermal rule watching (the stigmergic robot's at a trail's end).",
          low=0),
    Param("random_walk", bool, False, "Search by a correlated random walk instead of the "
          "sweep: the non-interacting baseline of the density literature; it still "
          "follows heat and carries home by dead reckoning."),
    Param("walk_persistence", float, 0.9, "Random walk: chance at each step of keeping "
          "its heading (else a 90° turn, either way; always at an obstacle).", low=0.0,
          high=1.0),
    Param("hot_cell_target", bool, True, "Take a thermal cell reading at least "
          "``resource_heat`` for a resource and make it a target (the project's choice); "
          "False leaves all the steering to the paper's column rule."),
)  # fmt: skip

#: Parameter fields the rules read that the world decides, set at reset.
DERIVED = (
    ("spacing", np.int64), ("half_width", np.int64), ("heat_radius", np.int64),
    ("heat_turn", np.int64), ("collect_type_b", np.bool_), ("arena_rows", np.int64),
    ("arena_cols", np.int64),
)  # fmt: skip


class ReactivePolicy(CompiledPolicy):
    """The paper's reactive robot; see the module docstring for the rules.

    A subclass changes its rules by replacing hooks (:mod:`agents.rules.reactive`,
    ``hooks = ReactivePolicy.hooks.replace(explore=my_explore)``), adding parameters
    (``params = ReactivePolicy.params + (Param(...),)``) and fields of the robot's
    record (``robot = ReactivePolicy.robot + ((name, dtype),)``); it stays compiled.
    """

    name = "reactive"
    behaviours = REACTIVE_LABELS
    params = PARAMS
    derived = DERIVED
    robot = ROBOT_SPEC
    decide = rules.decide
    hooks = rules.HOOKS
    memory = True
    refcounting = False  # the rules allocate nothing
    override_rule = rules.override

    def validate(self, values: dict[str, Any]) -> None:
        if values["watchdog_window"] < values["watchdog_repeats"]:
            raise ValueError(
                f"watchdog_window={values['watchdog_window']!r}: must be >= watchdog_repeats "
                f"({values['watchdog_repeats']})"
            )

    def derive(self, values: dict[str, Any], knowledge: Knowledge) -> dict[str, Any]:
        radius = knowledge.heat_radius
        return {
            "spacing": values["lane_spacing"] or 2 * radius + 1,
            "half_width": radius,
            "heat_radius": radius,
            "heat_turn": 1 if values["diagonal"] else 2,
            "collect_type_b": knowledge.collect_type_b,
            "arena_rows": knowledge.arena_height,
            "arena_cols": knowledge.arena_width,
        }

    def new_memory(self, n: int, params: np.ndarray, knowledge: Knowledge) -> tuple:
        arena = (knowledge.arena_height, knowledge.arena_width)
        return memory.new_store(n, int(params[0]["watchdog_window"]), arena)

    def on_reset(self) -> None:
        self.robots[:] = new_robots(self.n_robots, self.robots.dtype)

    def memory_view(self, i: int = 0) -> memory.MemoryView:
        """Robot ``i``'s memory, read and written from Python (:class:`~agents.rules.memory.
        MemoryView`: its goal cells, known type B, cells found solid, ignored cells)."""
        robot = self.robots[i]
        box = tuple(int(robot[name]) for name in ("box_row_min", "box_row_max", "box_col_min",
                                                   "box_col_max"))  # fmt: skip
        return memory.MemoryView(self.state[3], i, box, self._replace_store)

    def _replace_store(self, store: tuple) -> None:
        self.state = (*self.state[:3], store)

    @property
    def watchdog_detections(self) -> np.ndarray:
        """(n,) int64 — loops each robot's watchdog has detected this episode."""
        return self.state[3][2][:, memory.WD_DETECTIONS].copy()


ReactivePolicy.__doc__ += "\n" + params_docstring(PARAMS, indent="        ").replace(
    "Args:", "    Args:", 1
)
