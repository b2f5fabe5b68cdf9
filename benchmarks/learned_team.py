"""µs per robot-decision of the ``learned`` policy: one robot at a time, or the team in
one forward pass.

A PPO model with SB3's default MLP (64 × 64, tanh) is trained for a few hundred steps on
a team of the paper's world (``stigmergy.team_vec_env``); what it learned does not
matter here, only the network's size. An episode of ``--robots`` robots driven by it is
recorded, then the same decisions are made on the recorded observations two ways, each
from generators seeded alike, and checked equal:

* ``per robot`` — one :class:`~agents.learned.LearnedPolicy` per robot, ``act`` for each
  robot every step (the per-robot path);
* ``team`` — one :class:`~agents.learned.LearnedBatch`, one ``act_batch`` a step.

Each figure is the best of ``--repeats`` passes over the recording, CPU time of this
process::

    python benchmarks/learned_team.py --robots 64
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import stigmergy
from agents.learned import LearnedBatch, LearnedPolicy


def train_model(path: Path, seed: int = 0) -> Path:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = stigmergy.team_vec_env(1, n_robots=4, max_cycles=200)
    PPO("MlpPolicy", env, n_steps=64, batch_size=128, n_epochs=1, seed=seed,
        device="cpu").learn(256).save(path)  # fmt: skip
    return path


def record(model: Path, robots: int, steps: int, seed: int) -> list[dict[str, np.ndarray]]:
    """The observation batches of ``steps`` steps of a learned team."""
    env = stigmergy.batched_env(n_robots=robots)
    observations, _ = env.reset(seed=seed)
    team = LearnedBatch(model=str(model))
    team.reset(env.robot_ids, env.observation_space, env.action_space,
               rngs(robots), [env.knowledge] * robots)  # fmt: skip
    recorded = []
    while len(recorded) < steps and not env.episode_over:
        recorded.append(observations)
        observations, *_ = env.step(team.act_batch(observations))
    return recorded


def rngs(n: int) -> list[np.random.Generator]:
    return [np.random.default_rng(i) for i in range(n)]


def per_robot(model: Path, recorded: list[dict[str, np.ndarray]]) -> tuple[float, np.ndarray]:
    env = stigmergy.batched_env(n_robots=len(recorded[0]["laser"]))
    env.reset(seed=0)
    policies = [LearnedPolicy(model=str(model)) for _ in env.robot_ids]
    for i, (policy, rng) in enumerate(zip(policies, rngs(len(policies)), strict=True)):
        policy.reset(env.robot_ids[i], env.observation_space, env.action_space, rng,
                     env.knowledge)  # fmt: skip
    rows = [[{k: v[i] for k, v in batch.items()} for i in range(len(policies))]
            for batch in recorded]  # fmt: skip
    started = time.process_time()
    actions = [[policy.act(row) for policy, row in zip(policies, step, strict=True)]
               for step in rows]  # fmt: skip
    return time.process_time() - started, np.asarray(actions)


def team(model: Path, recorded: list[dict[str, np.ndarray]]) -> tuple[float, np.ndarray]:
    n = len(recorded[0]["laser"])
    env = stigmergy.batched_env(n_robots=n)
    env.reset(seed=0)
    policy = LearnedBatch(model=str(model))
    policy.reset(env.robot_ids, env.observation_space, env.action_space, rngs(n),
                 [env.knowledge] * n)  # fmt: skip
    started = time.process_time()
    actions = [policy.act_batch(batch) for batch in recorded]
    return time.process_time() - started, np.asarray(actions)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--robots", type=int, default=64)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        model = train_model(Path(folder) / "ppo.zip")
        recorded = record(model, args.robots, args.steps, seed=1)
        decisions = len(recorded) * args.robots
        best = {"per robot": np.inf, "team": np.inf}
        for _ in range(args.repeats):
            for name, run in (("per robot", per_robot), ("team", team)):
                seconds, actions = run(model, recorded)
                best[name] = min(best[name], seconds)
                if name == "per robot":
                    reference = actions
                elif not np.array_equal(actions, reference):
                    raise SystemExit("the team form chose other actions than the per-robot one")
    print(f"learned, {args.robots} robots, {len(recorded)} steps (best of {args.repeats}):")
    for name, seconds in best.items():
        print(f"  {name:<10} {seconds / decisions * 1e6:7.1f} µs per robot-decision")
    print(f"  speed-up   {best['per robot'] / best['team']:7.1f}×")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
