"""``stigmergy docs``: rewrite the documentation's generated tables and figures."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "docs", help="rewrite the generated parts of README.md, BENCHMARKS.md and docs/",
        description=(
            "Rewrite every generated part of README.md, BENCHMARKS.md and docs/ (tables of "
            "the code's sensors, counters, controls and settings; results from the stored "
            "runs in docs/data/; benchmark figures from the stored benchmark runs in "
            "docs/data/benchmarks/)."
        ),
    )  # fmt: skip
    parser.add_argument(
        "--root", type=Path, default=None,
        help="the repository (default: the checkout this package was installed from)",
    )  # fmt: skip
    parser.add_argument(
        "--check", action="store_true",
        help="write nothing; exit 1 naming each page whose generated parts are stale",
    )  # fmt: skip
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from experiments.docs.build import ROOT, regenerate

    root = args.root or ROOT
    if not (root / "docs").is_dir() or not (root / "README.md").is_file():
        raise ValueError(f"{root}: not a stigmergy checkout (no README.md and docs/); pass --root")
    stale = regenerate(root, write=not args.check)
    for page in stale:
        verb = "stale" if args.check else "rewritten"
        print(f"{page.page}: {verb}: {', '.join(page.parts)}")
    if not stale:
        print("every generated part is up to date")
    return 1 if stale and args.check else 0
