"""How many tests the README's test command runs and how long it takes: runs
``python -m pytest -n 2`` from the repository's root and stores the count and the wall
time (the quick start's second line says them, from this run)::

    python benchmarks/test_suite.py --json docs/data/benchmarks/test_suite.json
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The README's test command, after the install.
COMMAND = ("-m", "pytest", "-n", "2", "-q", "-rfE", "-p", "no:cacheprovider")
#: pytest's last line: "1110 passed, 3 skipped in 530.12s (0:08:50)".
SUMMARY = re.compile(r"(?P<count>\d+) (?P<outcome>passed|failed|skipped|errors?|xfailed|xpassed)")


def summary(output: str) -> dict[str, int]:
    """Outcome counts of pytest's last summary line ("... passed ... in 12.3s")."""
    lines = [
        line for line in output.strip().splitlines()
        if " in " in line and SUMMARY.search(line)
    ]  # fmt: skip
    if not lines:
        raise ValueError("pytest printed no summary line")
    return {m["outcome"]: int(m["count"]) for m in SUMMARY.finditer(lines[-1])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also store the run in this file")
    parser.add_argument("pytest_args", nargs="*", help="extra pytest arguments (e.g. a path)")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, *COMMAND, *args.pytest_args], cwd=ROOT, capture_output=True, text=True
    )
    wall = time.perf_counter() - started
    counts = summary(done.stdout)
    failed = [line for line in done.stdout.splitlines() if line.startswith(("FAILED", "ERROR"))]
    print("\n".join(failed))
    print(f"{counts} in {wall:.0f} s (exit {done.returncode})")
    if args.json:
        write_run(args.json, "test_suite", {"counts": counts, "wall_s": round(wall, 1),
                                            "exit_code": done.returncode}, meta=meta)  # fmt: skip


if __name__ == "__main__":
    main()
