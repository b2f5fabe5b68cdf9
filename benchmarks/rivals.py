"""Jumanji's LevelBasedForaging and VMAS's discovery, timed as benchmarks/vector_env.py
times the vector env: µs per agent-step, random actions, B worlds × n agents.

Run with the Python of an environment that holds them (they are no dependency of this
project), e.g.::

    python -m venv rivals && rivals/bin/pip install jax jumanji torch==2.13.0 vmas
    rivals/bin/python benchmarks/rivals.py --worlds 1 64 --agents 4 16

Prints one JSON object: the versions and ``{"jumanji": {"B×n": µs}, "vmas": {...}}``.
Jumanji runs under ``jit`` + ``vmap`` over worlds with a ``lax.scan`` over steps (no
Python per step, its autoreset inside); VMAS on torch's CPU with one thread, one
``step`` call per step from Python, as its users run it.
"""

from __future__ import annotations

import argparse
import json
import time
from importlib.metadata import version

STEPS = 200
REPEATS = 3


def jumanji_us(worlds: int, agents: int, grid: int = 24) -> float:
    import jax
    import jax.numpy as jnp
    from jumanji.environments import LevelBasedForaging
    from jumanji.environments.routing.lbf.generator import RandomGenerator
    from jumanji.wrappers import AutoResetWrapper

    # a local view of radius 2 (fov=grid would make every observation the whole grid)
    generator = RandomGenerator(grid_size=grid, num_agents=agents, num_food=agents, fov=2)
    env = AutoResetWrapper(LevelBasedForaging(generator=generator, time_limit=500))
    n_actions = env.action_spec.num_values.shape[-1] and int(env.action_spec.num_values[0])

    def rollout(key):
        keys = jax.random.split(key, worlds)
        state, _ = jax.vmap(env.reset)(keys)

        def one(carry, step_key):
            state = carry
            actions = jax.random.randint(step_key, (worlds, agents), 0, n_actions)
            state, timestep = jax.vmap(env.step)(state, actions)
            return state, timestep.reward.sum()

        state, rewards = jax.lax.scan(one, state, jax.random.split(key, STEPS))
        return rewards.sum()

    run = jax.jit(rollout)
    run(jax.random.PRNGKey(0)).block_until_ready()  # compile
    best = float("inf")
    for k in range(REPEATS):
        started = time.perf_counter()
        run(jax.random.PRNGKey(k + 1)).block_until_ready()
        best = min(best, time.perf_counter() - started)
    del jnp
    return best / STEPS / (worlds * agents) * 1e6


def vmas_us(worlds: int, agents: int) -> float:
    import torch
    import vmas

    torch.set_num_threads(1)
    env = vmas.make_env("discovery", num_envs=worlds, device="cpu", n_agents=agents,
                        continuous_actions=True, seed=0)  # fmt: skip
    env.reset()
    best = float("inf")
    for _ in range(REPEATS):
        started = time.perf_counter()
        for _ in range(STEPS // 4):
            actions = [env.get_random_action(agent) for agent in env.agents]
            env.step(actions)
        best = min(best, time.perf_counter() - started)
    return best / (STEPS // 4) / (worlds * agents) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, nargs="+", default=[1, 64])
    parser.add_argument("--agents", type=int, nargs="+", default=[4, 16])
    parser.add_argument("--skip-vmas", action="store_true")
    args = parser.parse_args()
    out: dict = {"versions": {}, "jumanji": {}, "vmas": {}}
    for name in ("jax", "jumanji", "vmas", "torch"):
        try:
            out["versions"][name] = version(name)
        except Exception:  # noqa: BLE001 - a rival that is not installed is skipped
            out["versions"][name] = None
    for worlds in args.worlds:
        for agents in args.agents:
            label = f"{worlds}x{agents}"
            if out["versions"]["jumanji"]:
                out["jumanji"][label] = jumanji_us(worlds, agents)
            if out["versions"]["vmas"] and not args.skip_vmas and worlds > 1:
                out["vmas"][label] = vmas_us(worlds, agents)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
