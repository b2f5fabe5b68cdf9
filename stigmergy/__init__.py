"""stigmergy: foraging robot swarms that coordinate through virtual pheromones.

Entry points:
    parallel_env(**kwargs): the PettingZoo parallel environment.
    env(**kwargs): the same world in PettingZoo's AEC form.
    ForagingConfig: the frozen, validated parameters behind both.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from stigmergy.config import ForagingConfig
from stigmergy.env import ForagingParallelEnv

try:
    __version__ = version("stigmergy")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = ["ForagingConfig", "ForagingParallelEnv", "env", "parallel_env", "__version__"]


def parallel_env(**kwargs: Any) -> ForagingParallelEnv:
    """The foraging world as a :class:`pettingzoo.ParallelEnv`; see :mod:`stigmergy.env`."""
    return ForagingParallelEnv(**kwargs)


def env(**kwargs: Any):
    """The foraging world in PettingZoo's AEC form (via ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
