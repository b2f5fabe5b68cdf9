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
    capture = parser.add_argument_group(
        "capturing a run", "keep a study's stored run in docs/data/results/ before rewriting"
    )
    capture.add_argument(
        "--capture", type=Path, metavar="RESULTS",
        help="results folder of a finished run of --spec (its latest study is kept)",
    )  # fmt: skip
    capture.add_argument("--spec", type=Path, metavar="SPEC.toml", help="the spec it ran")
    capture.add_argument(
        "--commit", default=None,
        help="the commit whose code ran the episodes (default: the checkout's HEAD)",
    )  # fmt: skip
    capture.add_argument(
        "--figure", action="append", default=[], metavar="NAME",
        help="also copy the run's figures/NAME.png to docs/figures/<spec>-NAME.png (repeatable)",
    )  # fmt: skip
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from experiments.docs.build import ROOT, regenerate

    root = args.root or ROOT
    if not (root / "docs").is_dir() or not (root / "README.md").is_file():
        raise ValueError(f"{root}: not a stigmergy checkout (no README.md and docs/); pass --root")
    if (args.capture is None) != (args.spec is None):
        raise ValueError("--capture RESULTS and --spec SPEC.toml go together")
    if args.capture is not None:
        _capture(args, root)
    stale = regenerate(root, write=not args.check)
    for page in stale:
        verb = "stale" if args.check else "rewritten"
        print(f"{page.page}: {verb}: {', '.join(page.parts)}")
    if not stale:
        print("every generated part is up to date")
    return 1 if stale and args.check else 0


def _capture(args: argparse.Namespace, root: Path) -> None:
    import shutil

    from experiments.docs import archive
    from experiments.studies.spec import load_study

    spec = args.spec.resolve()
    if not spec.is_relative_to(root.resolve()):
        raise ValueError(f"{args.spec}: a spec of the repository at {root} is needed")
    kept = archive.capture(args.capture, spec, root, commit=args.commit)
    current = load_study(spec)
    if archive.spec_changes(kept.study, current):
        raise ValueError(
            f"{args.capture}: its study {kept.study.name!r} is not what {args.spec} "
            f"describes now ({archive.spec_changes(kept.study, current)[0]}); re-run the spec"
        )
    print(f"kept: {archive.write(kept, root).relative_to(root)}")
    for name in args.figure:
        source = args.capture / "figures" / f"{name}.png"
        if not source.is_file():
            raise ValueError(f"{source}: no such figure in the run's report")
        target = root / "docs" / "figures" / f"{kept.name}-{name}.png"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
        print(f"kept: {target.relative_to(root)}")
