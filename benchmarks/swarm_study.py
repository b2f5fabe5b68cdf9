"""Wall and CPU time of the swarm study (experiments/specs/swarm_study.toml) on 2 cores.

Runs ``stigmergy sweep`` on the spec into a fresh results folder with two worker
processes, then prints its wall time, the CPU time of the whole run (the sweep and its
workers), and the seconds its episodes took per team size and policy, from the stored
records::

    python benchmarks/swarm_study.py [--workers 2] [--results /tmp/swarm-study]

The compiled episode loops are compiled once per version of the code and kept on disk;
run the script twice to see the time of a study on a warm cache.
"""

from __future__ import annotations

import argparse
import resource
import shutil
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

SPEC = Path(__file__).resolve().parents[1] / "experiments" / "specs" / "swarm_study.toml"


def run_sweep(results: Path, workers: int) -> tuple[float, float]:
    """Wall seconds and CPU seconds (user + system, every process) of one sweep."""
    shutil.rmtree(results, ignore_errors=True)
    command = [sys.executable, "-m", "experiments.cli", "sweep", str(SPEC), "--results",
               str(results), "--workers", str(workers), "--no-progress"]  # fmt: skip
    started = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, usage.ru_utime + usage.ru_stime


def episode_seconds(results: Path) -> dict[tuple[str, int], tuple[int, float, int]]:
    """(policy, robots) → (episodes, seconds, completed) of the stored records."""
    from experiments.studies.store import ResultStore

    table: dict[tuple[str, int], list[float]] = defaultdict(lambda: [0, 0.0, 0])
    with ResultStore(results) as store:
        for record in store.records().values():
            row = table[(record.team[0]["policy"], record.n_robots)]
            row[0] += 1
            row[1] += record.wall_time_s
            row[2] += record.completed
    return {key: tuple(value) for key, value in sorted(table.items())}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--results", type=Path, default=Path("/tmp/swarm-study"))
    args = parser.parse_args(argv)
    wall, cpu = run_sweep(args.results, args.workers)
    print(f"swarm study: {wall:.0f} s wall, {cpu:.0f} CPU-s on {args.workers} workers "
          f"(≈ {cpu / args.workers:.0f} s on {args.workers} idle cores)")  # fmt: skip
    print("| policy | robots | episodes | episode seconds (sum) | completed |")
    print("|---|---:|---:|---:|---:|")
    for (policy, robots), (count, seconds, done) in episode_seconds(args.results).items():
        print(f"| {policy} | {robots} | {count} | {seconds:.1f} | {done} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
