"""Shared small worlds and studies: every episode here takes milliseconds."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Worker processes (spawned pools, Dask workers, the CLI in a subprocess) must import the
# project even when it is run from a source tree that is not installed.
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p
)

#: A 4×4 arena with one resource: random robots finish some episodes and not others.
TINY_WORLD = {
    "width": 4,
    "height": 4,
    "n_type_a": 1,
    "n_type_b": 0,
    "n_obstacles": 0,
    "goal_length": 2,
    "max_cycles": 400,
}

#: A 20×20 arena, few resources: episodes of a few hundred steps.
SMALL_WORLD = {
    "width": 20,
    "height": 20,
    "n_type_a": 3,
    "n_type_b": 2,
    "n_obstacles": 1,
    "goal_length": 4,
    "max_cycles": 300,
}


def tiny_study_table(**changes) -> dict:
    """A study of random teams of 1 and 2 robots on the tiny world, 3 seeds each."""
    table = {
        "name": "tiny",
        "root_seed": 11,
        "replicates": 3,
        "baseline": {"n_robots": 1},
        "world": dict(TINY_WORLD),
        "team": "random",
        "grid": {"n_robots": [1, 2]},
    }
    return table | changes


@pytest.fixture
def tiny_table() -> dict:
    return tiny_study_table()
