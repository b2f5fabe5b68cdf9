"""µs per robot-step of the reactive robot's decisions: one robot at a time against a team.

Records the first ``--steps`` steps of a seeded episode of the paper's world for each
team size, then makes the same decisions again three ways and prints their cost per
robot-step (see :mod:`experiments.bench.policy_timing`), with the PettingZoo env's own step
for scale::

    python benchmarks/compiled_policy.py --robots 1 16 64 128 --steps 500
"""

from __future__ import annotations

import argparse

from experiments.bench.policy_timing import time_decisions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[1, 16, 64, 128])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--side", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"reactive on the paper's world scaled to {args.side}×{args.side}, seed {args.seed}; "
          "µs per robot-step")  # fmt: skip
    print("| robots | steps | env step (PettingZoo) | one robot at a time | act_batch | "
          "compiled loop | one ÷ act_batch | one ÷ compiled loop |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for robots in args.robots:
        t = time_decisions(robots, args.side, args.steps, args.seed)
        print(
            f"| {robots} | {t.steps} | {t.env:.2f} | {t.per_robot:.2f} | {t.batch:.3f} | "
            f"{t.compiled_loop:.3f} | {t.per_robot / t.batch:.0f}× | "
            f"{t.per_robot / t.compiled_loop:.0f}× |"
        )


if __name__ == "__main__":
    main()
