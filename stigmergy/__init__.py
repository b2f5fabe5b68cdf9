"""stigmergy: foraging robot swarms that coordinate through virtual pheromones.

Entry points:
    parallel_env(**kwargs): the PettingZoo parallel environment.
    env(**kwargs): the same world in PettingZoo's AEC form.
    batched_env(**kwargs): the same world with one array per quantity for the whole
        team (:mod:`stigmergy.batched`), the fast API.
    vector_env(num_worlds, **kwargs): every robot of many worlds as one Gymnasium vector
        env, all stepped in one compiled call (:mod:`stigmergy.vector`); also
        ``gymnasium.make_vec("stigmergy/Foraging-v0", num_envs=B,
        vectorization_mode="vector_entry_point")``.
    ForagingConfig: the frozen, validated parameters behind both.
    gymnasium.make("stigmergy/Foraging-v0"): one robot as a Gymnasium env, with
        ``spec.max_episode_steps`` the world's ``max_cycles`` (20,000).

Where the installed PettingZoo has a registry (1.28 and later), the same id makes
the parallel and AEC forms: ``pettingzoo.make("parallel", "stigmergy/Foraging-v0")``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

import gymnasium
from pettingzoo.utils.conversions import parallel_to_aec

from stigmergy.batched import BatchedForagingEnv
from stigmergy.config import ForagingConfig
from stigmergy.env import ForagingParallelEnv

try:
    __version__ = version("stigmergy")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = [
    "BatchedForagingEnv",
    "ForagingConfig",
    "ForagingParallelEnv",
    "batched_env",
    "env",
    "parallel_env",
    "vector_env",
    "__version__",
]


ENV_ID = "stigmergy/Foraging-v0"

# The horizon libraries read from the spec is the world's own: the paper's max_cycles.
# ``gymnasium.make(ENV_ID, max_episode_steps=500)`` shortens episodes with a TimeLimit,
# ``max_cycles=500`` in the world itself; both truncate.
gymnasium.register(
    id=ENV_ID,
    entry_point="stigmergy.gym_adapter:SingleRobotEnv",
    vector_entry_point="stigmergy.vector:make_vec",
    max_episode_steps=ForagingConfig().max_cycles,
)
try:  # PettingZoo ≥ 1.28 keeps a registry of its own
    from pettingzoo.env_registry import registration as _pettingzoo_registry
except ImportError:  # older PettingZoo: environments are imported by module
    _pettingzoo_registry = None
else:
    if ENV_ID not in _pettingzoo_registry.parallel_registry:
        _pettingzoo_registry.register("parallel", ENV_ID, entry_point="stigmergy:parallel_env")
        _pettingzoo_registry.register("aec", ENV_ID, entry_point="stigmergy:env")


def parallel_env(**kwargs: Any) -> ForagingParallelEnv:
    """The foraging world as a :class:`pettingzoo.ParallelEnv`; see :mod:`stigmergy.env`."""
    return ForagingParallelEnv(**kwargs)


def batched_env(**kwargs: Any) -> BatchedForagingEnv:
    """The foraging world stepped for all robots at once, in arrays; the keywords of
    :func:`parallel_env`. See :mod:`stigmergy.batched`."""
    return BatchedForagingEnv(**kwargs)


def vector_env(num_worlds: int = 1, **kwargs: Any) -> Any:
    """Every robot of ``num_worlds`` worlds as one Gymnasium vector env, stepped in one
    compiled call; the keywords of :func:`batched_env`. See :mod:`stigmergy.vector`."""
    from stigmergy.vector import VectorForagingEnv

    return VectorForagingEnv(num_worlds, **kwargs)


def env(**kwargs: Any):
    """The foraging world in PettingZoo's AEC form (via ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
