"""What a world's step costs inside the vector env, part by part.

The vector env's worlds are stepped in compiled code with no Python between them, so
what bounds its µs per agent-step is the work of each world's step. This benchmark runs
that step's parts over the worlds of a vector env (one thread, as its serial kernel
does), each part alone on the same states and the same random actions, and prints µs
per world-step::

    python benchmarks/vector_parts.py --json docs/data/benchmarks/vector_parts.json

Parts: the whole step and observation; :func:`stigmergy.stepping.step_world`; the
same without the pheromone physics; the physics alone
(:func:`stigmergy.kernels.deposit_and_diffuse`); the robots' motions alone
(:func:`stigmergy.kernels.step_robots`); and the observation alone
(:func:`stigmergy.stepping.observe_world`). Each is the best of ``--repeats`` runs of
``--steps`` steps of every world, from a fresh vector env warmed by ``--warm`` steps.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import stigmergy
from stigmergy import jit_cache, kernels, stepping, vector
from stigmergy.kernels import SensorReadings, StepBuffers, WorldArrays

WORLD = dict(width=24, height=24, n_obstacles=1, max_cycles=10**6)

#: The parts, by the mode number the probe takes.
PARTS = {
    0: "step and observation",
    1: "step_world",
    2: "step_world without the pheromone physics",
    3: "pheromone physics alone",
    4: "robots' motions alone (step_robots)",
    5: "observe_world alone",
}

_PROBE = """
@njit(nogil=True)
def run(mode, actions, motion, level, rewards, fields, spare, parity, physics, rules, world,
        buffers, noise, tables, readings):
    for r in range(actions.shape[0]):
        for b in range(actions.shape[1]):
            for i in range(actions.shape[2]):
                level[b, i], motion[b, i] = divmod(actions[r, b, i], N_MOTIONS)
            phys, rule, arrays, sensing, reading = arguments(b, physics, rules, world, noise,
                                                             readings)
            steps = {buffers}
            if parity[b] == 0:
                now, new = fields[b], spare[b]
            else:
                now, new = spare[b], fields[b]
            if mode == 0 or mode == 1:
                step_world(motion[b], level[b], rewards[b], now, new, phys, rule, arrays, steps)
                parity[b] = 1 - parity[b]
            elif mode == 2:
                step_world(motion[b], level[b], rewards[b], now[:0], new[:0], phys, rule, arrays,
                           steps)
            elif mode == 3:
                physics_step(now, new, phys[0], arrays[6], level[b], phys[5], phys[2], phys[3],
                             phys[4], phys[1])
                parity[b] = 1 - parity[b]
            elif mode == 4:
                robots_step(motion[b], rule[5][:0], False, rewards[b], rule[0], rule[1], {flat})
            if mode == 0:
                observe_world(new, phys[1], sensing, arrays, tables, reading)
            elif mode == 5:
                observe_world(now, phys[1], sensing, arrays, tables, reading)
"""


def probe() -> object:
    """The compiled probe over a vector env's stacked buffers (its own text, with the
    vector env's per-world argument helper)."""
    slots = dict(
        physics=vector._slot("physics", 6, shared=(4, 5)),
        rules=vector._slot("rules", 10, shared=(1, 2, 3, 4, 7, 8, 9)),
        world=vector._slot("world", len(WorldArrays._fields)),
        buffers=vector._slot("buffers", len(StepBuffers._fields)),
        readings=vector._slot("readings", len(SensorReadings._fields)),
    )
    flat = ", ".join(
        [f"arrays[{k}]" for k in range(len(WorldArrays._fields))]
        + [f"steps[{k}]" for k in range(len(StepBuffers._fields))]
    )
    body = vector._VECTOR_KERNELS.format(**slots) + _PROBE.format(
        buffers=slots["buffers"], flat=flat
    )
    names = {
        "physics_step": kernels.deposit_and_diffuse,
        "robots_step": kernels.step_robots,
        "step_world": stepping.step_world,
        "observe_world": stepping.observe_world,
    }
    return jit_cache.compile_module("vector_parts_probe", body, names)


def part_us(module, mode: int, worlds: int, robots: int, steps: int, warm: int,
            repeats: int) -> float:  # fmt: skip
    """Best CPU µs per world-step of part ``mode``."""
    best = float("inf")
    for _ in range(repeats):
        env = stigmergy.vector_env(worlds, n_robots=robots, threads=1, **WORLD)
        env.reset(seed=0)
        warming = np.random.default_rng(1).integers(env.n_actions, size=(warm, env.num_envs))
        for row in warming:
            env.step(row)
        actions = np.random.default_rng(0).integers(env.n_actions, size=(steps, worlds, robots))
        args = (env._motion, env._level, env._rewards, env._fields, env._spare, env._parity,
                env._physics, env._rules, env._world, env._buffers, env._noise, env._tables,
                env._readings)  # fmt: skip
        module.run(mode, actions[:1], *args)  # compiled, and the caches warm
        started = time.process_time()
        module.run(mode, actions, *args)
        best = min(best, time.process_time() - started)
    return best / (steps * worlds) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=64)
    parser.add_argument("--robots", type=int, default=16)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--warm", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, help="also store the run in this file")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    module = probe()
    parts = {
        name: part_us(module, mode, args.worlds, args.robots, args.steps, args.warm,
                      args.repeats)
        for mode, name in PARTS.items()
    }  # fmt: skip
    print(f"µs per world-step, {args.worlds} worlds × {args.robots} robots, one thread")
    for name, us in parts.items():
        print(f"| {name} | {us:.2f} |")
    if args.json:
        write_run(args.json, "vector_parts", {
            "world": WORLD, "worlds": args.worlds, "robots": args.robots, "steps": args.steps,
            "warm": args.warm, "repeats": args.repeats, "us_per_world_step": parts,
        }, meta=meta)  # fmt: skip
    sys.stdout.flush()


if __name__ == "__main__":
    main()
