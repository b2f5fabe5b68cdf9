"""``stigmergy report RESULTS``: tables, plots and the report from stored results."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.studies.store import ResultStore


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report", help="tables and plots of stored results, without running anything",
        description="Print the tables of a stored study and rewrite its figures and report.",
    )  # fmt: skip
    parser.add_argument(
        "results", type=Path, metavar="RESULTS", help="results folder (or its results.sqlite)"
    )
    parser.add_argument("--study", default=None, help="study name or id (default: latest run)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default: RESULTS)")
    parser.add_argument("--list", action="store_true", help="list the stored studies")
    parser.add_argument(
        "--snapshot", action="store_true",
        help="also re-run one stored episode to draw its final pheromone fields",
    )  # fmt: skip
    parser.add_argument(
        "--gif", action="store_true",
        help="also film that episode as figures/episode.gif (needs stigmergy[ui])",
    )  # fmt: skip
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from experiments.analysis.tables import load
    from experiments.reports.report import results_text, write_report  # pandas, matplotlib: slow

    if args.list:
        with ResultStore(args.results, read_only=True) as store:
            for study in store.studies():
                print(f"{study['study_id']}  {study['name']}  last run {study['last_run_at']}")
        return 0
    results = load(args.results, args.study)
    print(results_text(results))
    folder = args.results.parent if args.results.suffix == ".sqlite" else args.results
    try:
        path = write_report(results, args.out or folder, snapshot=args.snapshot, gif=args.gif)
    except PermissionError as error:  # read-only results: the tables above are printed
        raise ValueError(
            f"{error.filename}: cannot write the figures and report there ({error.strerror}): "
            "pass --out DIR to write them elsewhere"
        ) from None
    print(f"\nreport: {path}")
    return 0
