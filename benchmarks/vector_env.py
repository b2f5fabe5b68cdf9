"""Many worlds in one step, side by side in one run: µs per agent-step of the vector env
(one ``step`` call per step from Python), of batched envs stepped in a Python loop over
worlds, and — with ``--rivals-python`` — of Jumanji's LevelBasedForaging and VMAS's
discovery (benchmarks/rivals.py, in an environment of their own); and the TorchRL path's
agent-steps per CPU-second, beside TorchRL's ``PettingZooWrapper`` over the parallel env.

    python benchmarks/vector_env.py --rivals-python rivals/bin/python \
        --json docs/data/benchmarks/vector_env.json

Worlds of 24×24 cells with one obstacle, random actions (deposits included), no episode
end within the timing. Each figure is the best of ``--repeats`` timings of ``--steps``
steps: these machines are shared, so compare the rows of one run, as ratios.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import stigmergy

WORLD = dict(width=24, height=24, n_obstacles=1, max_cycles=10**6)


def best_of(repeats: int, run) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        run()
        times.append(time.perf_counter() - started)
    return min(times)


def vector_us(worlds: int, robots: int, steps: int, repeats: int, threads: int | None) -> float:
    env = stigmergy.vector_env(worlds, n_robots=robots, threads=threads, **WORLD)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(env.n_actions, size=(steps, env.num_envs))
    env.step(actions[0])

    def run() -> None:
        for k in range(steps):
            env.step(actions[k])

    return best_of(repeats, run) / steps / env.num_envs * 1e6


def batched_us(worlds: int, robots: int, steps: int, repeats: int) -> float:
    envs = [stigmergy.batched_env(n_robots=robots, **WORLD) for _ in range(worlds)]
    for seed, env in enumerate(envs):
        env.reset(seed=seed)
    actions = np.random.default_rng(0).integers(envs[0].n_actions, size=(steps, worlds, robots))

    def run() -> None:
        for k in range(steps):
            for w, env in enumerate(envs):
                env.step(actions[k, w])

    return best_of(repeats, run) / steps / (worlds * robots) * 1e6


def torchrl_rates(robots: int, steps: int) -> dict[str, float]:
    """Agent-steps per CPU-second through the TorchRL env (1 and 16 worlds, one thread)
    and through TorchRL's PettingZooWrapper over the parallel env (one world)."""
    from torchrl.envs import PettingZooWrapper

    rates = {}
    for worlds in (1, 16):
        env = stigmergy.torchrl_env(worlds, n_robots=robots, threads=1, **WORLD)
        env.rollout(3)
        started = time.process_time()
        env.rollout(steps, break_when_any_done=False)
        rates[f"torchrl_env, {worlds} world(s)"] = worlds * robots * steps / (
            time.process_time() - started
        )
    wrapped = PettingZooWrapper(
        stigmergy.parallel_env(n_robots=robots, observation_form="flat", **WORLD),
        use_mask=True,
    )
    wrapped.rollout(3)
    short = max(steps // 10, 10)
    started = time.process_time()
    wrapped.rollout(short, break_when_any_done=False)
    rates["PettingZooWrapper(parallel_env), 1 world"] = robots * short / (
        time.process_time() - started
    )
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, nargs="+", default=[1, 64])
    parser.add_argument("--robots", type=int, nargs="+", default=[4, 16])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rivals-python", type=Path, help="a Python with jax, jumanji, vmas")
    parser.add_argument("--json", type=Path, help="also store the run in this file")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()

    rows: dict[str, dict[str, float]] = {}
    for worlds in args.worlds:
        for robots in args.robots:
            label = f"{worlds} × {robots}"
            few = max(args.steps // (4 if worlds > 8 else 1), 20)
            rows[label] = {
                "vector_env": vector_us(worlds, robots, args.steps, args.repeats, None),
                "vector_env, threads=1": vector_us(worlds, robots, args.steps, args.repeats, 1),
                "batched_env, loop over worlds": batched_us(worlds, robots, few, args.repeats),
            }
    versions: dict = {}
    if args.rivals_python:
        command = [str(args.rivals_python), str(Path(__file__).with_name("rivals.py")),
                   "--worlds", *map(str, args.worlds), "--agents", *map(str, args.robots)]
        rivals = json.loads(subprocess.run(command, check=True, capture_output=True,
                                           text=True).stdout.strip().splitlines()[-1])
        versions = rivals["versions"]
        for name, label in (("jumanji", "Jumanji LevelBasedForaging, jit+vmap+scan"),
                            ("vmas", "VMAS discovery, torch CPU, 1 thread")):
            for key, value in rivals[name].items():
                worlds, robots = key.split("x")
                rows[f"{worlds} × {robots}"][label] = value
    rates = torchrl_rates(16, args.steps)

    names = list(dict.fromkeys(name for row in rows.values() for name in row))
    print("µs per agent-step (worlds × agents); lower is faster")
    print("| env | " + " | ".join(rows) + " |")
    print("|---|" + "---|" * len(rows))
    for name in names:
        cells = [f"{rows[label][name]:.2f}" if name in rows[label] else "" for label in rows]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if versions:
        print("rivals: " + ", ".join(f"{k} {v}" for k, v in versions.items() if v))
    print("\nagent-steps per CPU-second at 16 robots; higher is faster")
    for name, rate in rates.items():
        print(f"| {name} | {rate:,.0f} |")
    if args.json:
        write_run(args.json, "vector_env", {
            "world": WORLD, "steps": args.steps, "repeats": args.repeats, "torchrl_robots": 16,
            "us_per_agent_step": rows, "torchrl_agent_steps_per_cpu_s": rates,
            "rivals_versions": versions,
        }, meta=meta)  # fmt: skip
    sys.stdout.flush()


if __name__ == "__main__":
    main()
