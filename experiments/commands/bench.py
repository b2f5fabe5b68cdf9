"""``stigmergy bench``: the simulator's speed, measured side by side in one run."""

from __future__ import annotations

import argparse
import datetime
import json
import re
from pathlib import Path

from experiments.bench.bench import BenchResult, format_table, run_bench, to_json
from experiments.bench.record import metadata, write_run

BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bench", help="measure steps per second, the pheromone update and other envs",
        description="Measure the env (1–256 robots, 50×50 and 200×200), the policies, the "
        "pheromone update against a copy of its arrays, the API floor and — when installed "
        "— PettingZoo's pursuit and MAgent2, all in one run.",
    )  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="a smoke run of a few seconds")
    parser.add_argument("--no-others", action="store_true", help="skip pursuit and MAgent2")
    parser.add_argument("--json", action="store_true", help="print the measurements as JSON")
    parser.add_argument(
        "--out", type=Path, metavar="FILE",
        help="also store the run (measurements, command, date, versions, commit) in FILE, "
        "e.g. docs/data/benchmarks/bench.json, which BENCHMARKS.md is generated from",
    )  # fmt: skip
    parser.add_argument(
        "--write", type=Path, metavar="FILE",
        help="also write the table between the bench markers of FILE",
    )  # fmt: skip
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    meta = metadata() if args.out else None
    result = run_bench(quick=args.quick, others=not args.no_others)
    if args.out:
        store(args.out, result, meta=meta)
    if args.json:
        print(to_json(result))
        return 0
    table = format_table(result)
    facts = summary_lines(result)
    print(table)
    print()
    print("\n".join(facts))
    if args.write:
        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
        block = (
            f"{BEGIN}\nMeasured {stamp} on {result.facts['machine']}.\n\n{table}\n\n"
            + "\n".join(f"- {line}" for line in facts)
            + f"\n{END}"
        )
        write_block(args.write, block)
        print(f"\nwrote the table into {args.write}")
    return 0


def summary_lines(result) -> list[str]:
    lines = []
    facts = result.facts
    if "exponent_robots" in facts:
        lines.append(f"step time grows with robots as n^{facts['exponent_robots']:.2f} (8 → 256)")
    if "exponent_cells" in facts:
        lines.append(f"step time grows with cells as cells^{facts['exponent_cells']:.2f}")
    if "memory" in facts:
        memory = facts["memory"]
        lines.append(
            f"peak resident size, 256 robots on 200×200: {memory['peak_mb']:.0f} MB "
            f"(pheromone arrays {memory['pheromone_mb']:.0f} MB; budget "
            f"{2 * memory['pheromone_mb'] + 150:.0f} MB)"
        )
    return lines


def write_block(path: Path, block: str) -> None:
    text = path.read_text() if path.exists() else ""
    if BEGIN in text and END in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)


def store(path: Path, result: BenchResult, *, meta: dict) -> None:
    """Write a run of the bench as a stored run (see :mod:`experiments.bench.record`)."""
    write_run(path, "bench", json.loads(to_json(result)), meta=meta)
