"""Whole ``stigmergic`` episodes, per-robot PettingZoo path against the compiled loop.

One seeded episode of the default world with each layout (clustered by default) and team size,
run on both paths; prints each path's wall time, µs per robot-step and whether the two
records are equal (they must be: the compiled robot is the Python one's exact twin)::

    python benchmarks/compiled_stigmergic.py --robots 1 16 64 256
    python benchmarks/compiled_stigmergic.py --layout clustered uniform \
        --json docs/data/benchmarks/compiled_stigmergic.json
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
    parser.add_argument("--layout", nargs="+", default=["clustered"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ablation", action="store_true",
                        help="the world of experiments/specs/ablation.toml")  # fmt: skip
    parser.add_argument("--json", help="also store the run in this file")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    physics = ABLATION_WORLD if args.ablation else {}
    simulate({"n_robots": 2, "max_cycles": 5}, args.policy, 0, path="compiled")  # compile
    name = "the ablation's world" if args.ablation else "default world"
    rows = []
    for layout in args.layout:
        print(f"{args.policy}, {name}, {layout} layout, seed {args.seed}")
        print("| robots | steps | per-robot path s | compiled path s | per-robot µs/robot-step | "
              "compiled µs/robot-step | speed-up | records |")  # fmt: skip
        print("|---:|---:|---:|---:|---:|---:|---:|---|")
        for n in args.robots:
            world = {**physics, "n_robots": n, "layout": layout}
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
            rows.append({"layout": layout, "robots": n, "steps": reference.steps,
                         "per_robot_s": slow, "compiled_s": fast,
                         "records_equal": record == reference})  # fmt: skip
    if args.json:
        write_run(args.json, "compiled_stigmergic", {
            "policy": args.policy, "world": name, "seed": args.seed, "rows": rows,
        }, meta=meta)  # fmt: skip


if __name__ == "__main__":
    main()
