"""What a robot remembers (:mod:`agents.rules.memory`): the loop watchdog's counts and
the memory windows that follow the ground a robot covers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.reactive import ReactivePolicy
from agents.rules import memory as mem
from agents.rules.memory import REACH

from .conftest import call, compiled, run


def _memory(window: int) -> mem.Memory:
    """A robot's memory that knows nothing yet, its watchdog forgetting after ``window``."""
    grids, cells, meta, visits = mem.new_store(1, window)
    return mem.Memory(grids[0], cells[0], meta[0], visits[0])


def test_watchdog_counts_repeated_states_between_progress():
    m = _memory(window=100)
    circle = [(0, 0, 0), (0, 1, 2), (1, 1, 4), (1, 0, 6)]
    fired = [call(mem.watchdog_visit, m, *state, 3, 100) for _ in range(3) for state in circle]
    assert fired.index(True) == 8  # the third visit of the first state
    assert m.meta[mem.WD_DETECTIONS] == 1
    call(mem.watchdog_progress, m)
    assert not any(call(mem.watchdog_visit, m, *state, 3, 100) for state in circle * 2)
    with pytest.raises(ValueError, match="^watchdog_repeats=1: must be >= 2$"):
        ReactivePolicy(watchdog_repeats=1)


def test_watchdog_forgets_visits_older_than_its_window():
    m = _memory(window=8)
    circle = [(0, 0, 0), (0, 1, 2), (1, 1, 4), (1, 0, 6)]
    # Twice round a circle of 4 states fills the window of 8 steps: the count restarts.
    assert not any(call(mem.watchdog_visit, m, *state, 3, 8) for state in circle * 4)
    m = _memory(window=9)
    assert True in [call(mem.watchdog_visit, m, *state, 3, 9) for state in circle * 4]


@settings(max_examples=60, deadline=None)
@given(
    walks=st.lists(
        st.tuples(
            st.integers(0, 2),  # the robot
            st.integers(-40, 40),  # how far it jumps, rows
            st.integers(-40, 40),  # and columns
            st.integers(-REACH, REACH),  # where it writes, around itself
            st.integers(-REACH, REACH),
            st.integers(0, 1),  # which layer
            st.integers(1, 1 << 20),  # what
        ),
        max_size=60,
    ),
    arena=st.sampled_from([None, (20, 30), (120, 90)]),  # its bound, passed or exceeded
)
def test_windows_keep_every_written_cell_as_they_move_and_widen(walks, arena):
    # The model: each robot's writes in a dict (the rules that read and write run as
    # Python here, the window's moves compiled); the store must read back every one and
    # the default elsewhere, however its window moved and every robot's was widened.
    store = mem.new_store(3, window=10, arena=arena)
    position = [[0, 0] for _ in range(3)]
    box = [[0, 0, 0, 0] for _ in range(3)]
    written: list[dict] = [{}, {}, {}]
    for i, jump_row, jump_col, d_row, d_col, layer, value in walks:
        position[i][0] += jump_row
        position[i][1] += jump_col
        row, col = position[i]
        low_row, high_row, low_col, high_col = box[i]
        box[i] = [min(low_row, row), max(high_row, row), min(low_col, col), max(high_col, col)]
        grids, cells, meta, visits = store
        if not mem.has_room(grids, cells, meta, i, row, col):
            grids, cells = mem.make_room(grids, cells, meta, i, *box[i])
            store = (grids, cells, meta, visits)
        assert mem.has_room(*store[:3], i, row, col)
        mem.write(mem.memory_of(store, i), layer, row + d_row, col + d_col, value)
        written[i][(layer, row + d_row, col + d_col)] = value
    for i in range(3):
        m = mem.memory_of(store, i)
        for (layer, row, col), value in written[i].items():
            assert mem.read(m, layer, row, col, -7) == value
        # every other cell the window holds is as never written
        grid, origin = store[0][i], store[2][i, [mem.ORIGIN_ROW, mem.ORIGIN_COL]]
        for layer in range(2):
            for r, c in zip(*np.nonzero(grid[layer] != (0 if layer == 0 else -1)), strict=True):
                assert (layer, int(r + origin[0]), int(c + origin[1])) in written[i]


def test_a_window_grows_no_larger_than_the_ground_its_robot_can_cover():
    """A robot's box of cells lies in the arena (its odometry is exact), so its window,
    which the arena's size bounds, stops there however long the robot forages."""
    episode = run("reactive", seed=4, width=64, height=48, n_robots=2)
    windows = {compiled(policy).state[3][0].shape[2:] for policy in episode.policies.values()}
    assert episode.completed
    assert windows == {(48 + 2 * REACH, 64 + 2 * REACH)}  # each grew, and reached the bound
