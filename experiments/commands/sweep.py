"""``stigmergy sweep SPEC.toml``: a batch comparison described by a spec file."""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.commands.common import (
    add_run_options,
    counting_number,
    dry_run,
    execute_and_report,
)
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
        "--dry-run", action="store_true",
        help="validate the spec, list its configurations and count the episodes stored and "
        "still to run; run nothing",
    )  # fmt: skip
    add_run_options(parser, default_results=None)
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    study = load_study(args.spec, replicates=args.replicates, max_episodes=args.max_episodes)
    # A name such as "../x" or "/tmp/x" must not write outside the results folder.
    results = args.results or Path("results") / safe_name(study.name)
    if args.dry_run:
        return dry_run(study, results)
    return execute_and_report(study, args, results)
