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
* **Rich finds only** (``trail_heat``, ``dud_cooldown``; off by default). With
  ``trail_heat`` above 0 the robot reads, the step after a grab, the heat left in its
  thermal window (the grabbed resource gone): at least ``trail_heat`` and it lays its
  strong trail home and follows it back, as before; less, and the find was the last
  there, so it lays travel marks and leads no one back (Hecker & Moses recruit only
  where the find was rich). A recruitment run followed by no grab within
  ``RECRUIT_HORIZON`` steps holds the next recruitment off ``dud_cooldown`` steps
  more. The registry's ``rich_recruitment`` variant switches both on.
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

from agents.params import Param
from agents.params import docstring as params_docstring
from agents.reactive import ReactivePolicy
from agents.rules import stigmergic as rules
from agents.rules.state import LABELS
from stigmergy.knowledge import Knowledge

#: The stigmergic robot's own parameters (beyond the reactive robot's).
OWN_PARAMS = (
    Param("travel_level", int, 1, "Deposit level while searching (0 lays nothing).", low=0),
    Param("trail_level", int, None, "Deposit level while carrying a resource to the goal; "
          "None: the highest level the world offers.", low=0, optional=True),
    Param("sense_pheromone", bool, True, "False reads every pheromone window as empty (the "
          "robot still deposits): the same rules, no pheromone."),
    Param("avoid_own", bool, True, "Finish a sweep lane where its own marks show it swept "
          "before."),
    Param("avoid_others", bool, True, "Finish a sweep lane where the others' marks show it "
          "swept."),
    Param("shared_lanes", bool, True, "Lay sweep lanes from the north or west wall whichever "
          "corner the sweep starts from."),
    Param("follow_trail", bool, True, "Follow its own return trail back after a delivery."),
    Param("recruit", bool, True, "Follow another robot's strong trail outward to its "
          "cluster."),
    Param("avoid_threshold", float, 0.1, "Least pheromone on a cell ahead for it to count as "
          "swept.", low=0.0),
    Param("covered_run", int, 3, "Swept cells in a row along a lane that finish the lane.",
          low=1),
    Param("follow_threshold", float, 0.02, "Least pheromone a cell needs to count as trail.",
          low=0.0),
    Param("follow_ratio", float, 0.5, "Least share of the current cell's pheromone the next "
          "trail cell must hold (lower: follows fainter trails, and strays more).", low=0.0,
          high=1.0),
    Param("recruit_threshold", float, 1.5, "Least of the others' pheromone next to the robot "
          "that counts as a return trail to follow.", low=0.0),
    Param("recruit_cooldown", int, 150, "Steps after a recruitment before the next one.",
          low=0),
    Param("trail_heat", float, 0.0, "Least thermal reading (summed, known type B "
          "discounted) the step after a grab for the robot to lay its strong trail home and "
          "follow it back; below it, travel marks. 0: a trail after every grab.", low=0.0),
    Param("dud_cooldown", int, 0, "Steps more without recruitment after a recruitment "
          "run that led to no grab within RECRUIT_HORIZON steps.", low=0),
    Param("recruit_distance", int, 8, "Least distance (cells, row + column) from the nearest "
          "goal cell at which a trail recruits the robot; nearer, every robot's trail runs "
          "into the goal and the field does not tell one from another.", low=0),
)  # fmt: skip


#: Fields of the robot's record that count its trails and recruitments, with what one
#: count is; each lands in the episode's records (``RobotRecord.policy_counters``).
COUNTERS = (
    ("trails_laid", "strong return trails laid after a grab"),
    ("recruitments", "recruitment runs begun: another robot's trail followed"),
    ("recruit_grabs", f"recruitment runs followed by a grab within {rules.RECRUIT_HORIZON} "
                      "steps of their start"),
    ("recruit_nowhere", f"recruitment runs followed by no grab within "
                        f"{rules.RECRUIT_HORIZON} steps (or superseded by another first)"),
)  # fmt: skip


class StigmergicPolicy(ReactivePolicy):
    """The reactive robot with pheromone trails; see the module docstring."""

    name = "stigmergic"
    behaviours = LABELS
    params = ReactivePolicy.params + OWN_PARAMS
    hooks = rules.HOOKS
    counters = COUNTERS

    def derive(self, values: dict[str, Any], knowledge: Knowledge) -> dict[str, Any]:
        if knowledge.pheromone_radius < 1:
            raise ValueError(
                "stigmergic reads the pheromone next to the robot: pheromone_radius=0 "
                "senses only its own cell (use 1 or more)"
            )
        top = knowledge.n_deposit_levels - 1
        for name in ("travel_level", "trail_level"):
            level = values[name]
            if level is not None and level > top:
                raise ValueError(
                    f"{name}={level}: the world has deposit levels 0…{top} (n_deposit_levels)"
                )
        trail = top if values["trail_level"] is None else values["trail_level"]
        return {**super().derive(values, knowledge), "trail_level": trail}


StigmergicPolicy.__doc__ += "\n" + params_docstring(OWN_PARAMS, indent="        ").replace(
    "Args:", "    Args (beyond the reactive robot's):", 1
)
