"""The vector env as a TorchRL environment: B worlds of a team in one ``EnvBase``.

## Description
``stigmergy.torchrl_env(num_worlds=B, **world)`` wraps :mod:`stigmergy.vector` (every
world stepped in one compiled call) in TorchRL's :class:`~torchrl.envs.EnvBase` with
``batch_size=(B,)`` and the robots as TorchRL's multi-agent group ``"agents"`` — the
layout of TorchRL's and BenchMARL's multi-agent envs — so a TorchRL or BenchMARL user
does not pay the per-robot PettingZoo path. It needs ``torchrl`` (``pip install
torchrl``).

## Keys
- ``("agents", "observation")``: ``(B, n, D)`` float32, one robot's vector form
  (``observation_form``, ``"flat"`` by default; :mod:`stigmergy.forms`).
- ``("agents", "action_mask")``: ``(B, n, 6 · n_deposit_levels)`` bool.
- ``("agents", "action")``: ``(B, n)`` int64 action ids (a categorical spec).
- ``("agents", "reward")``: ``(B, n, 1)`` float32.
- ``"done"``, ``"terminated"``, ``"truncated"``: ``(B, 1)`` bool, one per world (a
  world's episode ends for all its robots).

## Resets
TorchRL resets: a world that ended waits, and ``reset`` with a ``"_reset"`` ``(B, 1)``
mask starts the next episode of the worlds it selects, each from its own stream
(:meth:`~stigmergy.vector.VectorForagingEnv.reset_worlds`); a collector does this
itself. ``set_seed(s)`` seeds the next full reset (world ``b`` from
``world_seeds(s, B)[b]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from stigmergy.forms import VECTOR_FORMS
from stigmergy.vector import VectorForagingEnv


class ForagingTorchRLEnv(EnvBase):
    """B worlds of a team as one TorchRL env; see the module docstring.

    Args:
        num_worlds: B.
        observation_form: A vector form (:data:`~stigmergy.forms.VECTOR_FORMS`).
        threads: Threads that step the worlds (:class:`~stigmergy.vector.VectorForagingEnv`).
        **world: The keywords of :func:`stigmergy.batched_env`.
    """

    def __init__(
        self,
        num_worlds: int = 1,
        *,
        observation_form: str = "flat",
        threads: int | None = None,
        **world: Any,
    ) -> None:
        if observation_form not in VECTOR_FORMS:
            raise ValueError(
                f"observation_form={observation_form!r}: the TorchRL env needs a vector form, "
                f"one of {VECTOR_FORMS}"
            )
        self.vector = VectorForagingEnv(
            num_worlds, observation_form=observation_form, threads=threads, autoreset=False,
            **world,
        )  # fmt: skip
        B, n = self.vector.num_worlds, self.vector.n_robots
        super().__init__(batch_size=torch.Size([B]), device="cpu")
        self.n_robots, self.n_actions = n, self.vector.n_actions
        size = self.vector.single_observation_space.shape[0]
        agents = (B, n)
        self.observation_spec = Composite(
            agents=Composite(
                observation=Unbounded(shape=(*agents, size), dtype=torch.float32),
                action_mask=Binary(n=self.n_actions, shape=(*agents, self.n_actions),
                                   dtype=torch.bool),  # fmt: skip
                shape=agents,
            ),
            shape=(B,),
        )
        self.action_spec = Composite(
            agents=Composite(
                action=Categorical(n=self.n_actions, shape=agents, dtype=torch.int64),
                shape=agents,
            ),
            shape=(B,),
        )
        self.reward_spec = Composite(
            agents=Composite(reward=Unbounded(shape=(*agents, 1), dtype=torch.float32),
                             shape=agents),  # fmt: skip
            shape=(B,),
        )
        flag = Categorical(n=2, shape=(B, 1), dtype=torch.bool)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(),
                                   shape=(B,))  # fmt: skip
        self._seed: int | None = None
        self._begun = False

    def _set_seed(self, seed: int | None) -> None:
        self._seed = seed

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        partial = tensordict is not None and "_reset" in tensordict.keys()
        if partial and self._begun:
            which = tensordict["_reset"].reshape(self.vector.num_worlds).numpy()
            observations, _ = self.vector.reset_worlds(which.astype(bool))
        else:
            observations, _ = self.vector.reset(seed=self._seed)
            self._seed, self._begun = None, True
        ended = torch.zeros((self.vector.num_worlds, 1), dtype=torch.bool)
        return self._output(observations, ended, ended, ended.clone())

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict["agents", "action"].reshape(self.vector.num_envs)
        observations, rewards, terminated, truncated, _ = self.vector.step(actions.numpy())
        B, n = self.vector.num_worlds, self.n_robots
        # a world ends for all its robots: its first robot's flags are the world's
        term = torch.from_numpy(terminated.reshape(B, n)[:, :1].copy())
        trunc = torch.from_numpy(truncated.reshape(B, n)[:, :1].copy())
        out = self._output(observations, term | trunc, term, trunc)
        out["agents", "reward"] = torch.from_numpy(rewards.reshape(B, n, 1).copy())
        return out

    def _output(
        self, observations: np.ndarray, done: torch.Tensor, terminated: torch.Tensor,
        truncated: torch.Tensor,
    ) -> TensorDictBase:  # fmt: skip
        B, n = self.vector.num_worlds, self.n_robots
        agents = TensorDict(
            {
                "observation": torch.from_numpy(
                    observations.reshape(B, n, -1).astype(np.float32, copy=False)
                ),
                "action_mask": torch.from_numpy(
                    self.vector.action_masks().reshape(B, n, self.n_actions)
                ),
            },
            batch_size=(B, n),
        )
        return TensorDict(
            {"agents": agents, "done": done, "terminated": terminated, "truncated": truncated},
            batch_size=(B,),
        )
