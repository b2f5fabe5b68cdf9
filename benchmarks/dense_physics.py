"""The `stigmergy bench` rows that the dense pheromone step moves, without the rest.

Robots that never deposit (``reactive``) leave their fields at zero, and the physics
step skips them; random actions deposit, so every field stays live there. Prints the
compiled reactive episode at 64 robots beside MAgent2 battle (when installed: the
``bench`` extra) and pursuit, the batched and PettingZoo env steps at 64 robots,
reactive compiled episodes on larger arenas (µs per robot-step), the whole reactive
episodes of the paper's world (per-robot path against compiled) and the pheromone
update of a stack whose fields are all live::

    python benchmarks/dense_physics.py --big 256 1024 --side 100 --steps 300 --whole 1 16 128
"""

from __future__ import annotations

import argparse

from experiments.bench.bench import (
    BenchResult,
    Row,
    _fastest_path_episode,
    bench_batched,
    bench_others,
    bench_pheromone,
    bench_swarm_step,
    bench_whole_episodes,
    format_table,
    world_params,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", type=int, nargs="+", default=[256, 1024])
    parser.add_argument("--side", type=int, default=100)
    parser.add_argument("--steps", type=int, default=300, help="steps of the big episodes")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--whole", type=int, nargs="*", default=[1, 16, 128])
    args = parser.parse_args()
    result = BenchResult()
    bench_others(result, 600)  # first: the swarm row states its ratio to MAgent2's
    bench_swarm_step(result, 64, 50, 600)
    bench_batched(result, [64], 600)
    for n in args.big:
        world = dict(world_params(n, args.side), max_cycles=args.steps)
        seconds, record, path = _fastest_path_episode(world, "reactive", 0, args.repeats)
        us = seconds / record.steps * 1e6
        note = f"{us / n:.2f} µs per robot-step; {record.steps} steps"
        label = f"{args.side}×{args.side}"
        result.rows.append(Row(f"env + reactive policy, {path} path", label, n, us, note=note))
    bench_whole_episodes(result, args.whole, args.repeats)
    bench_pheromone(result, [(8, 50), (64, 200)], 600)
    print(format_table(result))


if __name__ == "__main__":
    main()
