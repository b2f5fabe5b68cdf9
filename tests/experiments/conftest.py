"""Fixtures of the experiments' tests; shared worlds and policies are in experiment_helpers."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

# Tests import experiment_helpers, and so must worker processes (spawned pools, Dask
# workers, the CLI run as a subprocess), also from a source tree that is not installed.
sys.path.insert(0, str(HERE))
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (str(REPO), str(HERE), os.environ.get("PYTHONPATH", "")) if p
)

from experiment_helpers import tiny_study_table  # noqa: E402


@pytest.fixture
def tiny_table() -> dict:
    return tiny_study_table()
