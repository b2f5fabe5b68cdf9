"""How long a fresh process takes to import the project and run its first compiled
episode (four stigmergic robots, 50 steps) with warm caches.

One untimed process first (it fills the caches if they are cold), then ``--runs``
fresh processes, each timing itself; wall seconds::

    python benchmarks/startup.py --runs 5 --json docs/data/benchmarks/startup.json
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


def child() -> None:
    """Time this process's own start: the imports, then the first compiled episode."""
    started = time.perf_counter()
    import stigmergy

    imported = time.perf_counter()
    from experiments.episodes.episode import run_episode

    ready = time.perf_counter()
    config = stigmergy.ForagingConfig(width=20, height=20, n_robots=4, max_cycles=50)
    record = run_episode(config, ({"policy": "stigmergic"},) * 4, 1)
    done = time.perf_counter()
    print(json.dumps({
        "import_stigmergy_s": imported - started, "import_experiments_s": ready - imported,
        "first_episode_s": done - ready, "total_s": done - started, "path": record.path,
    }))  # fmt: skip


def fresh_process() -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--child"], capture_output=True, text=True, check=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed fresh processes")
    parser.add_argument("--json", help="also store the run in this file")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child()
        return
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    fresh_process()  # fills the caches if they were cold
    runs = [fresh_process() for _ in range(args.runs)]
    for run in runs:
        print(
            f"import stigmergy {run['import_stigmergy_s']:.2f} s, experiments "
            f"{run['import_experiments_s']:.2f} s, a 50-step compiled episode "
            f"{run['first_episode_s']:.2f} s ({run['path']} path): {run['total_s']:.2f} s in all"
        )
    if args.json:
        write_run(args.json, "startup", {"episode": "4 stigmergic robots, 20×20, 50 steps",
                                         "runs": runs}, meta=meta)  # fmt: skip


if __name__ == "__main__":
    main()
