"""What a policy's decisions cost, per robot-step: for one robot at a time, for a team
in one call, and inside a compiled loop.

:func:`time_decisions` records the observations of one seeded episode of the paper's
world driven by the ``reactive`` policy, one robot at a time, then times three ways of
making the same decisions on them (each starting from a fresh reset with the same
generators, so each makes exactly the recorded decisions, which it checks):

* ``per robot`` — one policy per robot (:class:`~agents.batch.OneRobot` around the
  compiled policy), ``act`` per robot, as the per-robot path and the play window call it;
* ``batch`` — :class:`~agents.reactive.ReactivePolicy` for the team, one ``act_batch``
  call a step from Python;
* ``compiled loop`` — its compiled step (``kernel()``) called for every step from one
  compiled loop, as a whole episode run in compiled code calls it.

The env's own step (the PettingZoo path) is timed while recording, for scale. Times are
CPU times of this process, which a shared machine inflates less than wall-clock times.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

import agents
import stigmergy
from agents.reactive import ReactivePolicy
from experiments.episodes.seeds import policy_rng
from stigmergy.knowledge import Knowledge
from stigmergy.sensor_table import SENSORS

#: The observation keys a compiled step reads, in its order (the sensor table's).
READ_KEYS = tuple(sensor.name for sensor in SENSORS)


@dataclass(frozen=True)
class DecisionTimes:
    """µs per robot-step of each way of deciding, on ``steps`` steps of ``robots`` robots."""

    robots: int
    steps: int
    env: float
    per_robot: float
    batch: float
    compiled_loop: float


@dataclass
class _Recording:
    ids: tuple[str, ...]
    spaces: tuple[Any, Any]
    knowledge: list[Knowledge]
    per_robot: list[list[dict[str, np.ndarray]]]  # [step][robot] observation
    stacked: list[dict[str, np.ndarray]]  # [step] (n, ...) arrays
    actions: np.ndarray  # (steps, n) int64
    env_seconds: float


def _record(world: dict[str, Any], params: dict[str, Any], seed: int, steps: int) -> _Recording:
    env = stigmergy.parallel_env(**world)
    observations, _ = env.reset(seed=seed)
    ids = tuple(env.possible_agents)
    knowledge = [env.knowledge] * len(ids)
    spaces = (env.observation_space(ids[0]), env.action_space(ids[0]))
    policies = _per_robot_team(ids, spaces, knowledge, params, seed)
    per_robot, stacked, actions, env_seconds = [], [], [], 0.0
    for _ in range(steps):
        rows = [{key: observations[rid][key] for key in READ_KEYS} for rid in ids]
        per_robot.append(rows)
        stacked.append({key: np.stack([row[key] for row in rows]) for key in READ_KEYS})
        chosen = [policy.act(row) for policy, row in zip(policies, rows, strict=True)]
        actions.append(chosen)
        started = time.process_time()
        observations, *_ = env.step(dict(zip(ids, chosen, strict=True)))
        env_seconds += time.process_time() - started
        if not env.agents:
            break
    env.close()
    return _Recording(
        ids, spaces, knowledge, per_robot, stacked, np.array(actions, dtype=np.int64), env_seconds
    )


def _per_robot_team(ids, spaces, knowledge, params, seed) -> list[Any]:
    """One policy per robot: each the compiled policy driving its robot alone."""
    team = []
    for index, robot_id in enumerate(ids):
        policy = agents.make("reactive", **params)
        policy.reset(robot_id, *spaces, policy_rng(seed, index), knowledge[index])
        team.append(policy)
    return team


def _batch(recording: _Recording, params: dict[str, Any], seed: int) -> ReactivePolicy:
    batch = ReactivePolicy(**params)
    rngs = [policy_rng(seed, index) for index in range(len(recording.ids))]
    batch.reset(recording.ids, *recording.spaces, rngs, recording.knowledge)
    return batch


@njit
def _decide_all_steps(function, state, laser, colour, thermal, heading, carrying, blocked,
                      stage, own, others, odometry, actions, codes):  # fmt: skip
    """Every recorded step's decisions in one compiled loop, on (steps, n, ...) arrays of
    the built-in sensors' readings, in the order of the sensor table; returns the
    policy's last state."""
    for t in range(laser.shape[0]):
        readings = (laser[t], colour[t], thermal[t], heading[t], carrying[t], blocked[t],
                    stage[t], own[t], others[t], odometry[t])  # fmt: skip
        state = function(state, readings, actions[t], codes[t])
    return state


def time_decisions(
    robots: int, side: int = 50, steps: int = 500, seed: int = 0, params: dict | None = None
) -> DecisionTimes:
    """µs per robot-step of the ways of deciding (module docstring), on the paper's world
    scaled to ``side × side`` with ``robots`` robots, over the first ``steps`` steps.

    Raises:
        AssertionError: if a way decides differently from the per-robot policies.
    """
    params = params or {}
    world = {"n_robots": robots, "width": side, "height": side, "max_cycles": 10**9}
    recording = _record(world, params, seed, steps)
    done = len(recording.stacked)
    robot_steps = done * robots

    team = _per_robot_team(recording.ids, recording.spaces, recording.knowledge, params, seed)
    started = time.process_time()
    for rows in recording.per_robot:
        for policy, row in zip(team, rows, strict=True):
            policy.act(row)
    per_robot = time.process_time() - started

    batch = _batch(recording, params, seed)
    batch.act_batch(recording.stacked[0])  # compile (or load) before timing
    batch = _batch(recording, params, seed)
    decided = np.empty_like(recording.actions)
    started = time.process_time()
    for t, observation in enumerate(recording.stacked):
        decided[t] = batch.act_batch(observation)
    batched = time.process_time() - started
    assert np.array_equal(decided, recording.actions), "act_batch decided differently"

    columns = [np.stack([obs[key] for obs in recording.stacked]) for key in READ_KEYS]
    codes = np.empty_like(recording.actions)
    warm = _batch(recording, params, seed)
    _decide_all_steps(*warm.kernel(), *(c[:1] for c in columns), decided[:1], codes[:1])
    function, state = _batch(recording, params, seed).kernel()
    started = time.process_time()
    _decide_all_steps(function, state, *columns, decided, codes)
    looped = time.process_time() - started
    assert np.array_equal(decided, recording.actions), "the compiled loop decided differently"

    per = 1e6 / robot_steps
    return DecisionTimes(
        robots, done, recording.env_seconds * per, per_robot * per, batched * per, looped * per
    )
