"""Options and steps shared by the subcommands that run studies."""

from __future__ import annotations

import argparse
import os
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

from experiments.spec import Study

EXIT_FAILED = 1
EXIT_INTERRUPTED = 130


def parse_assignment(text: str) -> tuple[str, Any]:
    """``key=value`` with the value read as a TOML literal (``0.5``, ``true``, ``"a"``);
    a bare word that is not a literal is taken as a string."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected key=value")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key.strip(), parsed


def add_world_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--world", type=Path, metavar="FILE.toml", help="TOML table of world parameters"
    )
    parser.add_argument(
        "--set", dest="world_set", type=parse_assignment, action="append", default=[],
        metavar="KEY=VALUE", help="set a world parameter (repeatable), e.g. --set width=30",
    )  # fmt: skip


def add_episode_options(parser: argparse.ArgumentParser) -> None:
    """World, team and seed of one episode: the options of ``run`` and ``play``."""
    add_world_options(parser)
    parser.add_argument(
        "--team", action="append", default=None, metavar="POLICY",
        help="policy of every robot, or repeat once per robot (default: random)",
    )  # fmt: skip
    parser.add_argument(
        "--param", type=parse_assignment, action="append", default=[], metavar="KEY=VALUE",
        help="policy parameter given to every robot's policy (repeatable)",
    )  # fmt: skip
    parser.add_argument("--robots", type=int, default=None, help="team size (sets n_robots)")
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")


def world_params(args: argparse.Namespace) -> dict[str, Any]:
    params: dict[str, Any] = {}
    if args.world:
        with args.world.open("rb") as handle:
            params = tomllib.load(handle)
        params = params.get("world", params)
    return params | dict(args.world_set)


def add_run_options(parser: argparse.ArgumentParser, default_results: str | None) -> None:
    group = parser.add_argument_group("execution")
    group.add_argument(
        "--results", type=Path, default=None,
        help=f"results folder (default: {default_results or 'results/<study name>'})",
    )  # fmt: skip
    group.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: all cores)"
    )
    group.add_argument(
        "--scheduler", default=os.environ.get("DASK_SCHEDULER_ADDRESS"), metavar="ADDRESS",
        help="run on this Dask scheduler (default: $DASK_SCHEDULER_ADDRESS, else locally)",
    )  # fmt: skip
    group.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="show a progress bar (default: only on a terminal)",
    )  # fmt: skip
    group.add_argument(
        "--no-snapshot", dest="snapshot", action="store_false",
        help="skip re-running one episode to draw its pheromone fields",
    )  # fmt: skip


def execute_and_report(study: Study, args: argparse.Namespace, results: Path) -> int:
    """Run what the study lacks, print its tables, write figures and report."""
    # Imported here: pandas and matplotlib are slow to import, and `stigmergy --version`
    # or `stigmergy run` need neither.
    from experiments.precision import run_replicated
    from experiments.report import results_text, write_report
    from experiments.store import ResultStore
    from experiments.tables import load

    started = time.perf_counter()
    with ResultStore(results) as store:
        _, summary = run_replicated(
            study, store, workers=args.workers, scheduler=args.scheduler, progress=args.progress
        )
    elapsed = time.perf_counter() - started
    print(_summary_line(study, summary, elapsed, results))
    loaded = load(results, study.study_id)
    print()
    print(results_text(loaded))
    report = write_report(loaded, results, snapshot=args.snapshot and summary.missing == 0)
    print(f"\nreport: {report}\nfigures: {results / 'figures'}\ntables: {results / 'tables'}")
    for label, seed, error in summary.failures:
        print(f"\nepisode {label!r} seed {seed} failed:\n{error}", file=sys.stderr)
    if summary.interrupted:
        print("interrupted: finished episodes are stored; run again to finish", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_FAILED if summary.failures else 0


def _summary_line(study: Study, summary: Any, elapsed: float, results: Path) -> str:
    from experiments.precision import replication_text

    return (
        f"{study.name}: {summary.total} episodes ({len(study.points)} configurations × "
        f"{replication_text(study)} seeds): {summary.ran} run, {summary.skipped} already stored, "
        f"{len(summary.failures)} failed, {summary.missing} missing; {elapsed:.1f} s; "
        f"results in {results}"
    )
