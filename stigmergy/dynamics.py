"""How actions change the world: motion, conflicts, grabbing, dropping, delivering.

One step, for all robots at once (:func:`apply_motions`):

* turns change the heading by 45°;
* a forward move succeeds when the cell ahead is neither solid nor occupied at
  the start of the step; robots aiming at the same free cell are settled by a
  random priority drawn from the episode's tie-break stream, the highest wins.
  A robot cannot step into a cell vacated in the same step, so two robots never
  share or swap cells;
* a robot that carries nothing grabs the resource lying under it, if any;
* a robot that carries drops its load: on the goal of the load's type, while that
  type is a target, the resource is delivered (reward +1); elsewhere it is left on
  the floor, unless a resource already lies there (then the drop does nothing).

Type A is always a target; with ``collect_type_b`` type B becomes one once every
type A has been delivered.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stigmergy.config import ForagingConfig
from stigmergy.constants import HEADINGS, N_HEADINGS, Item, Motion, ResourceStatus
from stigmergy.counters import GOAL_CROWD_RADIUS, N_COUNTERS, Counter
from stigmergy.sensors import laser_on_robot
from stigmergy.types import WorldLayout, WorldState


class StepEvents(NamedTuple):
    """What happened in one step (a named tuple: it is made every step).

    Attributes:
        rewards: (n,) float32 — +1 per target delivered by each robot.
        floor_changed: whether a resource left or reached the floor (the heat
            field must be recomputed).
        deliveries: targets delivered in the step.
        delivered: (n,) int64 — the item type each robot delivered (0: none); read-only.
        floor_events: (n,) int64 — -1 where a robot took a resource off the floor, +1
            where it left one there, 0 elsewhere; read-only.
    """

    rewards: np.ndarray
    floor_changed: bool
    deliveries: int
    delivered: np.ndarray
    floor_events: np.ndarray


def initial_state(layout: WorldLayout) -> WorldState:
    """A fresh state from a layout; the heat field is left at zero for the caller."""
    shape = layout.shape
    n_robots, n_resources = len(layout.robot_pos), len(layout.resource_pos)
    resource_at = np.full(shape, -1, dtype=np.int64)
    resource_at[layout.resource_pos[:, 0], layout.resource_pos[:, 1]] = np.arange(n_resources)
    occupancy = np.full(shape, -1, dtype=np.int64)
    occupancy[layout.robot_pos[:, 0], layout.robot_pos[:, 1]] = np.arange(n_robots)
    return WorldState(
        solid=layout.solid,
        goal=layout.goal,
        resource_type=layout.resource_type.copy(),
        resource_status=np.full(n_resources, ResourceStatus.ON_FLOOR, dtype=np.int8),
        resource_at=resource_at,
        robot_pos=layout.robot_pos.copy(),
        robot_heading=layout.robot_heading.copy(),
        robot_load=np.full(n_robots, -1, dtype=np.int64),
        occupancy=occupancy,
        heat=np.zeros(shape),
        pheromone=np.zeros((n_robots, *shape), dtype=np.float32),
        blocked=np.zeros(n_robots, dtype=bool),
        counters=np.zeros((n_robots, N_COUNTERS), dtype=np.int64),
        odometry=np.zeros((n_robots, 2), dtype=np.int64),
        works_for=np.full(n_robots, NEVER_FAILS, dtype=np.int64),
    )


#: ``works_for`` of a robot that does not fail.
NEVER_FAILS = np.iinfo(np.int64).max


def draw_failures(config: ForagingConfig, rng: np.random.Generator, n_robots: int) -> np.ndarray:
    """(n,) int64 ``works_for`` of each robot at reset, from the episode's failure stream:
    a robot fails with probability ``failure_fraction``, after working the steps before
    one drawn uniformly from 1 … ``failure_window``. Nothing is drawn without failures."""
    works_for = np.full(n_robots, NEVER_FAILS, dtype=np.int64)
    if config.failure_fraction > 0:
        fails = rng.random(n_robots) < config.failure_fraction
        step = rng.integers(1, config.failure_window + 1, size=n_robots)
        works_for[fails] = step[fails] - 1
    return works_for


def hold_failed(
    state: WorldState, motion: np.ndarray, deposit_level: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The motions and deposit levels the world takes this step: a failed robot's are
    STAY and 0, whatever it chose; every working robot's count of steps left goes down."""
    failed = state.works_for <= 0
    state.works_for -= ~failed
    if not failed.any():
        return motion, deposit_level
    return np.where(failed, Motion.STAY, motion), np.where(failed, 0, deposit_level)


def record_odometry(
    state: WorldState, motion: np.ndarray, drift: float, rng: np.random.Generator
) -> None:
    """Add this step's forward moves to the robots' odometry, in place.

    A robot that moved records its step along its heading; with probability ``drift``
    the step is recorded turned 45° to a random side (half each way), so the odometry
    takes an error of one cell across its way. With ``drift`` > 0 one number is drawn
    from the odometry stream per robot and step, moved or not; without, none.
    """
    moved = (motion == Motion.FORWARD) & ~state.blocked
    heading = state.robot_heading
    if drift > 0:
        u = rng.random(len(moved))
        heading = heading + np.where(u < drift / 2, -1, np.where(u < drift, 1, 0))
    state.odometry += HEADINGS[heading % N_HEADINGS] * moved[:, None]


def type_b_is_target(state: WorldState, config: ForagingConfig) -> bool:
    """Whether type B counts as a target now (staged collection)."""
    return config.collect_type_b and state.delivered(Item.TYPE_A) == config.n_type_a


def targets_left(state: WorldState, config: ForagingConfig) -> int:
    delivered = state.delivered(Item.TYPE_A)
    if config.collect_type_b:
        delivered += state.delivered(Item.TYPE_B)
    return config.n_targets - delivered


def apply_motions(
    state: WorldState, config: ForagingConfig, motion: np.ndarray, rng: np.random.Generator
) -> StepEvents:
    """Apply one motion per robot, in place.

    Args:
        state: The world, changed in place.
        config: Its parameters.
        motion: (n,) int64 — a :class:`~stigmergy.constants.Motion` per robot.
        rng: The tie-break stream; drawn from only when two robots aim at one cell.
    """
    n = len(state.robot_pos)
    delivered, floor_events = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    _turn(state, motion)
    _move_forward(state, motion == Motion.FORWARD, rng)
    _grab(state, motion == Motion.GRAB, floor_events)
    rewards = _drop(state, config, motion == Motion.DROP, delivered, floor_events)
    state.step += 1
    delivered.flags.writeable = floor_events.flags.writeable = False
    return StepEvents(
        rewards=rewards,
        floor_changed=bool(floor_events.any()),
        deliveries=int(np.count_nonzero(delivered)),
        delivered=delivered,
        floor_events=floor_events,
    )


def _turn(state: WorldState, motion: np.ndarray) -> None:
    change = (motion == Motion.TURN_RIGHT).astype(np.int64) - (motion == Motion.TURN_LEFT)
    state.robot_heading = (state.robot_heading + change) % N_HEADINGS
    state.counters[:, Counter.TURNS] += change != 0


def _move_forward(state: WorldState, forward: np.ndarray, rng: np.random.Generator) -> None:
    width = state.solid.shape[1]
    target = state.robot_pos + HEADINGS[state.robot_heading]
    rows, cols = target[:, 0], target[:, 1]
    free = forward & ~state.solid[rows, cols] & (state.occupancy[rows, cols] < 0)
    movers = np.flatnonzero(free)
    if len(movers) > 1:
        key = rows[movers] * width + cols[movers]
        unique, counts = np.unique(key, return_counts=True)
        if (counts > 1).any():
            priority = rng.permutation(len(state.robot_pos))[movers]
            order = np.lexsort((-priority, key))  # by cell, then highest priority first
            first = np.ones(len(order), dtype=bool)
            first[1:] = key[order][1:] != key[order][:-1]
            movers = np.sort(movers[order[first]])
    moved = np.zeros_like(forward)
    moved[movers] = True
    old = state.robot_pos[movers]
    state.occupancy[old[:, 0], old[:, 1]] = -1
    state.robot_pos[movers] = target[movers]
    state.occupancy[target[movers, 0], target[movers, 1]] = movers
    state.blocked = forward & ~moved
    state.counters[:, Counter.MOVES] += moved
    state.counters[:, Counter.BLOCKED_MOVES] += state.blocked


def _grab(state: WorldState, grab: np.ndarray, floor_events: np.ndarray) -> None:
    rows, cols = state.robot_pos[:, 0], state.robot_pos[:, 1]
    lying = state.resource_at[rows, cols]
    takers = np.flatnonzero(grab & (state.robot_load < 0) & (lying >= 0))
    if len(takers) == 0:
        return
    taken = lying[takers]
    state.robot_load[takers] = taken
    state.resource_status[taken] = ResourceStatus.CARRIED
    state.resource_at[rows[takers], cols[takers]] = -1
    state.counters[takers, Counter.GRABS] += 1
    floor_events[takers] = -1


def _drop(
    state: WorldState,
    config: ForagingConfig,
    drop: np.ndarray,
    delivered: np.ndarray,
    floor_events: np.ndarray,
) -> np.ndarray:
    rewards = np.zeros(len(state.robot_pos), dtype=np.float32)
    droppers = np.flatnonzero(drop & (state.robot_load >= 0))
    if len(droppers) == 0:
        return rewards
    load = state.robot_load[droppers]
    kind = state.resource_type[load].astype(np.int64)
    rows, cols = state.robot_pos[droppers, 0], state.robot_pos[droppers, 1]
    target_kind = (kind == Item.TYPE_A) | ((kind == Item.TYPE_B) & type_b_is_target(state, config))
    deliver = target_kind & (state.goal[rows, cols] == kind)
    leave = ~deliver & (state.resource_at[rows, cols] < 0)
    done = deliver | leave

    state.resource_status[load[deliver]] = ResourceStatus.DELIVERED
    state.resource_status[load[leave]] = ResourceStatus.ON_FLOOR
    state.resource_at[rows[leave], cols[leave]] = load[leave]
    state.robot_load[droppers[done]] = -1
    state.counters[droppers[done], Counter.DROPS] += 1
    # Deliveries by type: column DELIVERIES_A for type A, the next one for type B.
    column = Counter.DELIVERIES_A + kind[deliver] - Item.TYPE_A
    np.add.at(state.counters, (droppers[deliver], column), 1)
    rewards[droppers[deliver]] = 1.0
    delivered[droppers[deliver]] = kind[deliver]
    floor_events[droppers[leave]] = 1
    return rewards


def near_goal_mask(goal: np.ndarray, radius: int = GOAL_CROWD_RADIUS) -> np.ndarray:
    """(H, W) bool — cells within ``radius`` (Chebyshev distance) of a goal cell."""
    height, width = goal.shape
    # A Chebyshev square is a row window times a column window: dilate along each axis.
    padded = np.zeros((height + 2 * radius, width + 2 * radius), dtype=bool)
    padded[radius : radius + height, radius : radius + width] = goal != 0
    rows = padded[:height, :].copy()
    for d_row in range(1, 2 * radius + 1):
        rows |= padded[d_row : d_row + height, :]
    near = rows[:, :width].copy()
    for d_col in range(1, 2 * radius + 1):
        near |= rows[:, d_col : d_col + width]
    return near


def count_interference(
    state: WorldState, config: ForagingConfig, motion: np.ndarray, near_goal: np.ndarray
) -> None:
    """Add this step's interference counts, in place, after the motions of the step.

    A refused forward move is blocked by a wall when the cell ahead is solid, by a robot
    otherwise (one stood there, or won it); a robot waits when its motion is STAY; its
    laser is on a robot when the first thing within range ahead is a robot; it crowds
    the goal when it ends the step on a cell of ``near_goal``.

    Args:
        state: The world after the step's motions.
        config: Its parameters (the laser's range).
        motion: (n,) int64 — the step's motions.
        near_goal: (H, W) bool — :func:`near_goal_mask` of the layout's goal.
    """
    rows, cols = state.robot_pos[:, 0], state.robot_pos[:, 1]
    ahead = state.robot_pos + HEADINGS[state.robot_heading]
    wall = state.solid[ahead[:, 0], ahead[:, 1]]
    counters = state.counters
    counters[:, Counter.BLOCKED_BY_WALL] += state.blocked & wall
    counters[:, Counter.BLOCKED_BY_ROBOT] += state.blocked & ~wall
    counters[:, Counter.WAITS] += motion == Motion.STAY
    counters[:, Counter.LASER_ON_ROBOT] += laser_on_robot(state, config.laser_range)
    counters[:, Counter.NEAR_GOAL] += near_goal[rows, cols]
