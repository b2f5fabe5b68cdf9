"""The interference counters on hand-built worlds, and the compiled rule equal to the
reference on random states."""

import numpy as np
import pytest

from stigmergy import kernels
from stigmergy.constants import Motion
from stigmergy.counters import Counter
from stigmergy.dynamics import apply_motions, count_interference, initial_state, near_goal_mask
from stigmergy.fixtures import world_from_ascii
from stigmergy.sensors import laser_offsets

F, S = Motion.FORWARD, Motion.STAY

WORLD = """
    ##########
    #>.<.....#
    #......>.#
    #........#
    #....a...#
    #>.......#
    #........#
    #AAAA....#
    ##########
"""


def step(state, config, motion, engine):
    """One step of motions, then the interference rule of one engine."""
    motion = np.asarray(motion, dtype=np.int64)
    apply_motions(state, config, motion, np.random.default_rng(0))
    near = near_goal_mask(state.goal)
    if engine == "reference":
        count_interference(state, config, motion, near)
    else:
        kernels.count_interference(
            state.solid, state.occupancy, state.robot_pos, state.robot_heading, state.blocked,
            motion, near, laser_offsets(config.laser_range), state.counters,
        )  # fmt: skip


@pytest.mark.parametrize("engine", ["reference", "fast"])
def test_each_way_of_getting_in_the_way_is_counted(engine):
    config, layout = world_from_ascii(WORLD, laser_range=4)
    state = initial_state(layout)
    # robot_0 faces robot_1 two cells east; robot_1 faces it back; robot_2 faces the
    # east wall one cell away; robot_3 waits two rows above the goal.
    step(state, config, [F, F, F, S], engine)
    counts = {c.name.lower(): state.counters[:, c].tolist() for c in Counter}
    # robot_0 and robot_1 aim at the one cell between them: one wins, the other is
    # blocked by a robot; robot_2 moves beside the wall; robot_3 waits.
    assert sorted(counts["blocked_by_robot"][:2]) == [0, 1]
    assert counts["blocked_by_wall"] == [0, 0, 0, 0]
    assert counts["waits"] == [0, 0, 0, 1]
    # Now adjacent, robot_0 and robot_1 see each other; robot_2 sees the wall; robot_3
    # sees nothing within 4 cells.
    assert counts["laser_on_robot"] == [1, 1, 0, 0]
    assert counts["near_goal"] == [0, 0, 0, 1]
    step(state, config, [S, S, F, S], engine)  # robot_2 walks into the wall
    assert state.counters[2, Counter.BLOCKED_BY_WALL] == 1
    assert state.counters[2, Counter.BLOCKED_BY_ROBOT] == 0
    counters = state.counters
    either = counters[:, Counter.BLOCKED_BY_ROBOT] + counters[:, Counter.BLOCKED_BY_WALL]
    assert counters[:, Counter.BLOCKED_MOVES].tolist() == either.tolist()


def test_the_goal_neighbourhood_reaches_two_cells():
    goal = np.zeros((7, 7), dtype=np.int8)
    goal[3, 3] = 1
    near = near_goal_mask(goal)
    assert near[1:6, 1:6].all() and near.sum() == 25


def test_the_goal_neighbourhood_is_every_cell_within_the_chebyshev_radius():
    rng = np.random.default_rng(7)
    for _ in range(40):
        height, width = rng.integers(1, 12, size=2)
        goal = (rng.random((height, width)) < 0.08).astype(np.int8)
        radius = int(rng.integers(0, 4))
        cells = np.argwhere(goal != 0)
        grid = np.indices(goal.shape).reshape(2, -1).T
        distance = np.abs(grid[:, None, :] - cells[None, :, :]).max(axis=2)
        expected = (distance <= radius).any(axis=1).reshape(goal.shape)
        np.testing.assert_array_equal(near_goal_mask(goal, radius), expected)


def test_compiled_rule_equals_the_reference_on_random_states():
    rng = np.random.default_rng(4)
    for trial in range(20):
        art = ["#" * 14] + ["#" + "".join(rng.choice(list("....a"), 12)) + "#" for _ in range(10)]
        art += ["#AAAABBB.....#", "#" * 14]
        cells = [(r, c) for r in range(1, 11) for c in range(1, 13) if art[r][c] == "."]
        picks = rng.choice(len(cells), 12, replace=False)
        for index in picks:
            r, c = cells[index]
            art[r] = art[r][:c] + "^>v<"[rng.integers(4)] + art[r][c + 1 :]
        config, layout = world_from_ascii("\n".join(art), laser_range=3)
        states = {e: initial_state(layout) for e in ("reference", "fast")}
        for _ in range(30):
            motion = rng.choice([int(F), int(F), int(S), int(Motion.TURN_LEFT)], 12)
            for engine, state in states.items():
                step(state, config, motion, engine)
        assert np.array_equal(states["reference"].counters, states["fast"].counters), trial
        assert states["reference"].counters[:, Counter.LASER_ON_ROBOT].sum() > 0
