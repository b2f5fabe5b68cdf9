"""Whole compiled episodes of two checkouts, side by side: µs per robot-step of the
compiled loop (``simulate(..., path="compiled")``) for each team, in alternating
processes with each checkout first on the path, the best of each::

    git worktree add /tmp/before <commit>
    python benchmarks/ab_compiled.py /tmp/before . --rounds 3

Each process compiles what it needs first (not timed; caches of its own), then times
``--repeats`` episodes of each team on 50×50 with 64 robots (``--robots``) by CPU time.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

TEAMS = ("reactive", "stigmergic", "random")

TIMING = """
import json, sys, time
from experiments.episodes.episode import simulate

robots, repeats, teams = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3].split(",")
world = {"n_robots": robots, "width": 50, "height": 50, "max_cycles": 1500}
out = {}
for team in teams:
    simulate(world, team, 0, path="compiled")  # compiled and loaded, not timed
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        record, _ = simulate(world, team, 0, path="compiled")
        best = min(best, (time.process_time() - start) / (record.steps * robots) * 1e6)
    out[team] = best
print(json.dumps(out))
"""


def measure(
    root: Path, caches: Path, robots: int, repeats: int, teams: list[str]
) -> dict[str, float]:
    environment = dict(
        os.environ, PYTHONPATH=str(root.resolve()),
        NUMBA_CACHE_DIR=str(caches / "numba"), STIGMERGY_CACHE=str(caches / "stigmergy"),
    )  # fmt: skip
    result = subprocess.run(
        [sys.executable, "-c", TIMING, str(robots), str(repeats), ",".join(teams)],
        capture_output=True, text=True, env=environment, cwd=caches, timeout=1800,
    )  # fmt: skip
    if result.returncode != 0:
        raise SystemExit(f"{root}: {result.stderr[-2000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--robots", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--teams", nargs="+", default=list(TEAMS))
    args = parser.parse_args()
    best: dict[str, dict[str, float]] = {"before": {}, "after": {}}
    with tempfile.TemporaryDirectory() as folder:
        for side in best:
            (Path(folder) / side).mkdir()
        for _ in range(args.rounds):
            for side in best:
                root = args.before if side == "before" else args.after
                times = measure(root, Path(folder) / side, args.robots, args.repeats, args.teams)
                for team, value in times.items():
                    best[side][team] = min(best[side].get(team, float("inf")), value)
    print(f"{args.robots} robots on 50×50, compiled loop, best of {args.rounds} rounds × "
          f"{args.repeats} episodes, CPU µs per robot-step")  # fmt: skip
    print("| team | before | after | after / before |")
    print("|---|---:|---:|---:|")
    for team in args.teams:
        before, after = best["before"][team], best["after"][team]
        print(f"| {team} | {before:.3f} | {after:.3f} | {after / before:.3f} |")


if __name__ == "__main__":
    main()
