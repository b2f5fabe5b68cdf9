"""Side-by-side step and observe times of two installs of stigmergy (A/B).

Runs the same measurement in each interpreter in turn, ``--rounds`` times, and
prints the best time of each and their ratio, so that two versions of the code
are compared on one machine at one moment (shared machines drift by tens of
percent over minutes; alternating rounds spreads that drift over both)::

    python benchmarks/ab_step.py OLD/.venv/bin/python NEW/.venv/bin/python

Each measurement is the CPU time per call of ``World.step`` (all robots stay
put, so no resource moves and the heat is not updated), of ``World.observe`` and of
the PettingZoo ``env.step`` with random motions, best of several repetitions, on the
paper's world with 1, 8 and 64 robots.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

MEASURE = r"""
import json, sys, time
import numpy as np
import stigmergy

def best_of(function, calls, repeats=7):
    best = float("inf")
    for _ in range(repeats):
        started = time.process_time()
        for _ in range(calls):
            function()
        best = min(best, (time.process_time() - started) / calls)
    return best * 1e6

figures = {}
for n, calls in ((1, 3000), (8, 2000), (64, 300)):
    env = stigmergy.parallel_env(n_robots=n, max_cycles=10**9)
    env.reset(seed=1)
    world = env.world
    stay = np.zeros(n, dtype=np.int64)
    figures[n] = {
        "observe": best_of(world.observe, calls),
        "step": best_of(lambda: world.step(stay, stay), calls),
    }
    # The whole PettingZoo step with random motions, from the same reset each time.
    rng = np.random.default_rng(0)
    plan = [dict(zip(env.possible_agents, row.tolist())) for row in rng.integers(0, 6, (calls, n))]
    best = float("inf")
    for _ in range(5):
        env.reset(seed=1)
        started = time.process_time()
        for actions in plan:
            env.step(actions)
        best = min(best, (time.process_time() - started) / calls)
    figures[n]["env.step"] = best * 1e6
print(json.dumps(figures))
"""


def measure(python: str) -> dict[str, dict[str, float]]:
    done = subprocess.run(
        [python, "-c", MEASURE], capture_output=True, text=True, check=True, cwd="/"
    )
    return json.loads(done.stdout)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("python_a", help="interpreter of install A (e.g. the old version)")
    parser.add_argument("python_b", help="interpreter of install B (e.g. the new version)")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    best: dict[str, dict] = {"a": {}, "b": {}}
    for _ in range(args.rounds):
        for side, python in (("a", args.python_a), ("b", args.python_b)):
            for n, parts in measure(python).items():
                for part, micros in parts.items():
                    key = (n, part)
                    best[side][key] = min(best[side].get(key, float("inf")), micros)
    print("| robots | call | A µs | B µs | B / A |")
    print("|---:|---|---:|---:|---:|")
    for key in best["a"]:
        a, b = best["a"][key], best["b"][key]
        print(f"| {key[0]} | {key[1]} | {a:.2f} | {b:.2f} | {b / a:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
