"""Whole ``stigmergic`` episodes, per-robot PettingZoo path against the compiled loop.

One seeded episode of the default world with the clustered layout for each team size,
run on both paths; prints each path's wall time, µs per robot-step and whether the two
records are equal (they must be: the compiled robot is the Python one's exact twin)::

    python benchmarks/compiled_stigmergic.py --robots 1 16 64 256
    python benchmarks/compiled_stigmergic.py --robots 64 --ablation   # the ablation's world
"""

from __future__ import annotations

import argparse

from experiments.episodes.episode import simulate

#: The world of experiments/specs/ablation.toml.
ABLATION_WORLD = {"max_cycles": 20000, "diffusion_rate": 0.0, "evaporation_rate": 0.005}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[1, 16, 64, 256])
    parser.add_argument("--policy", default="stigmergic")
    parser.add_argument("--layout", default="clustered")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ablation", action="store_true",
                        help="the world of experiments/specs/ablation.toml")  # fmt: skip
    args = parser.parse_args()
    physics = ABLATION_WORLD if args.ablation else {}
    simulate({"n_robots": 2, "max_cycles": 5}, args.policy, 0, path="compiled")  # compile
    name = "the ablation's world" if args.ablation else "default world"
    print(f"{args.policy}, {name}, {args.layout} layout, seed {args.seed}")
    print("| robots | steps | per-robot path s | compiled path s | per-robot µs/robot-step | "
          "compiled µs/robot-step | speed-up | records |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|---:|---:|---|")
    for n in args.robots:
        world = {**physics, "n_robots": n, "layout": args.layout}
        reference, env = simulate(world, args.policy, args.seed, path="per_robot")
        env.close()
        record, env = simulate(world, args.policy, args.seed, path="compiled")
        env.close()
        robot_steps = reference.steps * n
        slow, fast = reference.wall_time_s, record.wall_time_s
        print(
            f"| {n} | {reference.steps} | {slow:.2f} | {fast:.3f} | "
            f"{slow / robot_steps * 1e6:.1f} | {fast / robot_steps * 1e6:.2f} | "
            f"{slow / fast:.0f}× | {'equal' if record == reference else 'DIFFER'} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
