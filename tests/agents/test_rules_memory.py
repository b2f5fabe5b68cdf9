"""What a robot remembers (:mod:`agents.rules.memory`): the loop watchdog's counts."""

from __future__ import annotations

import pytest

from agents.reactive import ReactivePolicy
from agents.rules import memory as mem

from .conftest import call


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
