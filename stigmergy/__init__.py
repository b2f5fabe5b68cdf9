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
    torchrl_env(num_worlds, **kwargs): the vector env as a TorchRL ``EnvBase``, the robots
        as the multi-agent group ``"agents"`` (:mod:`stigmergy.torchrl_adapter`).
    team_vec_env(n_worlds, **kwargs): every robot of ``n_worlds`` worlds as a
        Stable-Baselines3 ``VecEnv`` (:mod:`stigmergy.vec_env`; the ``rl`` extra).
    ForagingConfig: the frozen, validated parameters behind both.
    gymnasium.make("stigmergy/Foraging-v0"): one robot as a Gymnasium env, with
        ``spec.max_episode_steps`` the world's ``max_cycles`` (20,000). In processes
        that have not imported stigmergy (the workers of ``SubprocVecEnv``), name it as
        ``stigmergy.ENV_ID`` (which imports stigmergy where it is unpickled) or as
        ``"stigmergy:stigmergy/Foraging-v0"`` (Gymnasium imports the module before it looks
        the id up).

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
    "ENV_ID",
    "BatchedForagingEnv",
    "EnvId",
    "ForagingConfig",
    "ForagingParallelEnv",
    "batched_env",
    "env",
    "parallel_env",
    "vector_env",
    "team_vec_env",
    "torchrl_env",
    "__version__",
]


class EnvId(str):
    """A registered env id that registers itself in any process that unpickles it.

    Gymnasium's registry lives in each process, and a worker that starts afresh
    (``SubprocVecEnv`` uses the forkserver or spawn start methods) has not imported
    :mod:`stigmergy`, so a plain ``"stigmergy/Foraging-v0"`` pickled to it is an unknown
    id there (``NamespaceNotFound``). Unpickling an ``EnvId`` imports this package,
    whose import registers the id, before Gymnasium looks it up. Otherwise it is the
    string itself.
    """

    __slots__ = ()


#: ``"stigmergy/Foraging-v0"``, as an :class:`EnvId`.
ENV_ID = EnvId("stigmergy/Foraging-v0")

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


def torchrl_env(num_worlds: int = 1, **kwargs: Any) -> Any:
    """The vector env as a TorchRL ``EnvBase`` (batch ``(num_worlds,)``, the robots as the
    group ``"agents"``); needs torchrl. See :mod:`stigmergy.torchrl_adapter`."""
    from stigmergy.torchrl_adapter import ForagingTorchRLEnv  # imports torchrl

    return ForagingTorchRLEnv(num_worlds, **kwargs)


def env(**kwargs: Any):
    """The foraging world in PettingZoo's AEC form (via ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))


def team_vec_env(n_worlds: int = 1, **kwargs: Any):
    """Every robot of ``n_worlds`` worlds as one Stable-Baselines3 ``VecEnv``, with seeding
    and action masks; the keywords of :func:`parallel_env`. See :mod:`stigmergy.vec_env`."""
    from stigmergy.vec_env import TeamVecEnv  # imports Stable-Baselines3: the rl extra

    return TeamVecEnv(n_worlds, **kwargs)
