"""``stigmergy sweep SPEC.toml``: a batch comparison described by a spec file."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.commands.common import add_run_options, counting_number, execute_and_report
from experiments.studies.spec import load_study, safe_name


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "sweep", help="run a grid or list of configurations × seeds from a TOML spec",
        description="Run every configuration of SPEC × its replicate seeds (skipping "
        "episodes already stored), compare them with the baseline and write the report. "
        "Example specs: experiments/specs/*.toml.",
    )  # fmt: skip
    parser.add_argument("spec", type=Path, metavar="SPEC.toml")
    parser.add_argument(
        "--replicates", type=counting_number(1), default=None, help="override the spec's"
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="validate the spec and list its configurations"
    )
    add_run_options(parser, default_results=None)
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    study = load_study(args.spec, replicates=args.replicates, max_episodes=args.max_episodes)
    if args.dry_run:
        from experiments.studies.precision import replication_text

        seeds = replication_text(study)
        print(f"{study.name}: {len(study.points)} configurations × {seeds} seeds")
        for point in study.points:
            print(f"  {point.label}")
        return 0
    # A name such as "../x" or "/tmp/x" must not write outside the results folder.
    results = args.results or Path("results") / safe_name(study.name)
    return execute_and_report(study, args, results)
