"""Options and steps shared by the subcommands that run studies."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

from experiments.studies.spec import (
    DEFAULT_EPISODE_TIME_LIMIT_S,
    MAX_EPISODES,
    Study,
    parse_toml,
    with_line,
)

EXIT_FAILED = 1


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


def counting_number(low: int) -> Any:
    """An argparse type: an integer of at least ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: must be an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value}: must be >= {low}")
        return value

    return parse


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
    parser.add_argument(
        "--robots", type=counting_number(1), default=None, help="team size (sets n_robots)"
    )
    parser.add_argument(
        "--seed", type=counting_number(0), default=0, help="episode seed (default 0)"
    )


def world_params(args: argparse.Namespace) -> dict[str, Any]:
    """The world parameters of ``--world FILE`` and ``--set``, their names and types
    checked: a fault names the file, the line and the key, or the ``--set`` option."""
    params: dict[str, Any] = {}
    if args.world:
        source = f"--world {args.world}"
        try:
            data = args.world.read_bytes()
        except OSError as error:
            raise ValueError(f"{source}: cannot be read: {error.strerror}") from None
        params = parse_toml(data, source)
        params = params.get("world", params)
        if not isinstance(params, dict):
            raise ValueError(f"{source}: [world] must be a table of world parameters")
        _check_world(params, source, data)
    for key, value in args.world_set:
        _check_world({key: value}, "--set", b"")
    return params | dict(args.world_set)


def _check_world(params: dict[str, Any], source: str, data: bytes) -> None:
    """Names and types of world parameters (ranges depend on the whole world: later)."""
    from stigmergy import ForagingConfig
    from stigmergy.config import check_keys

    try:
        check_keys(params, ForagingConfig.field_names(), what="world parameter", source=source)
        defaults = ForagingConfig().to_dict()
        for key, value in params.items():
            _check_type(key, value, type(defaults[key]))
    except (TypeError, ValueError) as error:
        message = str(error)
        message = message if message.startswith(source) else f"{source}: {message}"
        raise ValueError(with_line(message, source, data)) from None


def _check_type(key: str, value: Any, kind: type) -> None:
    if kind is bool and not isinstance(value, bool):
        raise TypeError(f"{key}={value!r}: must be true or false")
    if kind is str and not isinstance(value, str):
        raise TypeError(f"{key}={value!r}: must be a string")
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if kind is int and not (number and isinstance(value, int)):
        raise TypeError(f"{key}={value!r}: must be an integer")
    if kind is float and not number:
        raise TypeError(f"{key}={value!r}: must be a number")


def world_and_team(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """The world parameters and team that the episode options describe (``run``, ``play``)."""
    world = world_params(args)
    if args.robots is not None:
        world["n_robots"] = args.robots
    params = dict(args.param)
    specs = [{"policy": name} | params for name in (args.team or ["random"])]
    if len(specs) > 1:
        world.setdefault("n_robots", len(specs))
    return world, specs if len(specs) > 1 else specs[0]


def positive_seconds(text: str) -> float:
    """A number of seconds ≥ 0 from the command line (0: no limit)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text}: must be a finite number of seconds >= 0")
    return value


def add_run_options(parser: argparse.ArgumentParser, default_results: str | None) -> None:
    group = parser.add_argument_group("execution")
    group.add_argument(
        "--results", type=Path, default=None,
        help=f"results folder (default: {default_results or 'results/<study name>'})",
    )  # fmt: skip
    group.add_argument(
        "--workers", type=counting_number(1), default=None,
        help="local worker processes (default: all cores)",
    )  # fmt: skip
    group.add_argument(
        "--max-episodes", type=counting_number(1), default=MAX_EPISODES, metavar="N",
        help=f"refuse studies of more episodes than this (default {MAX_EPISODES:,})",
    )  # fmt: skip
    group.add_argument(
        "--scheduler", default=os.environ.get("DASK_SCHEDULER_ADDRESS"), metavar="ADDRESS",
        help="run on this Dask scheduler (default: $DASK_SCHEDULER_ADDRESS, else locally)",
    )  # fmt: skip
    group.add_argument(
        "--episode-time-limit", type=positive_seconds, default=None, metavar="SECONDS",
        help="fail an episode that runs longer than this, naming its policy, robot and step "
        "(default: the spec's episode_time_limit, else "
        f"{DEFAULT_EPISODE_TIME_LIMIT_S:g}; 0: none)",
    )  # fmt: skip
    group.add_argument(
        "--verify", type=counting_number(0), default=1, metavar="N",
        help="run the first N episodes of each configuration twice and fail a policy whose "
        "two records differ (default 1; 0: none)",
    )  # fmt: skip
    group.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="show a progress bar (default: only on a terminal)",
    )  # fmt: skip
    group.add_argument(
        "--no-snapshot", dest="snapshot", action="store_false",
        help="skip re-running one episode to draw its pheromone fields",
    )  # fmt: skip


def dry_run(study: Study, results: Path) -> int:
    """Print what a run of ``study`` into ``results`` would do, running nothing: its
    configurations, how many of its episodes are stored there already and how many would
    run."""
    from experiments.studies.execute import pending_trials
    from experiments.studies.precision import replication_text
    from experiments.studies.store import ResultStore

    print(f"{study.name}: {len(study.points)} configurations × {replication_text(study)} seeds")
    for point in study.points:
        print(f"  {point.label}")
    store_file = results / "results.sqlite" if results.is_dir() else results
    if store_file.exists():
        with ResultStore(results, read_only=True) as store:
            pending, total = pending_trials(study, store)
    else:
        pending, total = [], len({trial.key for trial in study.trials()})
        pending = [None] * total
    stored = total - len(pending)
    more = " (then more seeds until the precision is reached)" if study.precision else ""
    print(
        f"{total} episodes: {stored} already stored in {results}, {len(pending)} would run"
        f"{more}; nothing was run (--dry-run)."
    )
    return 0


def execute_and_report(study: Study, args: argparse.Namespace, results: Path) -> int:
    """Run what the study lacks, print its tables, write figures and report."""
    from experiments.studies.execute import stops_ignored
    from experiments.studies.precision import run_replicated
    from experiments.studies.store import ResultStore

    if args.scheduler:
        from experiments.studies.backends import check_scheduler

        check_scheduler(args.scheduler)  # a dead address leaves no results folder behind
    started = time.perf_counter()
    with ResultStore(results) as store:
        limit = args.episode_time_limit
        if limit is None:
            limit = study.episode_time_limit or DEFAULT_EPISODE_TIME_LIMIT_S
        _, summary = run_replicated(
            study, store, workers=args.workers, scheduler=args.scheduler,
            progress=args.progress, episode_time_limit=limit or None, verify=args.verify,
        )  # fmt: skip
    elapsed = time.perf_counter() - started
    # After a stop, what was stored is reported whatever else arrives: a second Ctrl-C or
    # SIGTERM during the report would cut short the line that says how to resume.
    with stops_ignored() if summary.interrupted else contextlib.nullcontext():
        return _report(study, args, results, summary, elapsed)


def _report(
    study: Study, args: argparse.Namespace, results: Path, summary: Any, elapsed: float
) -> int:
    """Print a sweep's tables, write its figures and report, and say how it ended."""
    # Imported here: pandas and matplotlib are slow to import, and `stigmergy --version`
    # or `stigmergy run` need neither.
    from experiments.analysis.tables import load
    from experiments.reports.report import results_text, write_report

    print(_summary_line(study, summary, elapsed, results))
    loaded = load(results, study.study_id)
    print()
    print(results_text(loaded))
    report = write_report(loaded, results, snapshot=args.snapshot and summary.missing == 0)
    print(f"\nreport: {report}\nfigures: {results / 'figures'}\ntables: {results / 'tables'}")
    if summary.failures:
        log = write_failures(summary.failures, results)
        for failure in summary.failures:
            print(
                f"episode {failure.label!r} seed {failure.seed} failed: {failure.message}",
                file=sys.stderr,
            )
        print(f"tracebacks of the failed episodes: {log}", file=sys.stderr)
    if summary.stopped:
        print(f"stopped: {summary.stopped}; finished episodes are stored", file=sys.stderr)
        return EXIT_FAILED
    if summary.interrupted:
        left = summary.missing
        print(f"stopped by {summary.signal}: {summary.skipped + summary.ran + summary.by_others}"
              f" stored, {left} left; run the same command to resume", file=sys.stderr)  # fmt: skip
        return 128 + signal.Signals[summary.signal].value
    return EXIT_FAILED if summary.failures else 0


def write_failures(failures: list[Any], results: Path) -> Path:
    """Append the full tracebacks of failed episodes to ``failures.log`` of the results."""
    log = results / "failures.log"
    stamp = time.strftime("%Y-%m-%d %H:%M:%S")
    with log.open("a", encoding="utf-8") as handle:
        for failure in failures:
            handle.write(
                f"=== {stamp} episode {failure.label!r} seed {failure.seed}: {failure.message}\n"
                f"{failure.error.rstrip()}\n\n"
            )
    return log


def _summary_line(study: Study, summary: Any, elapsed: float, results: Path) -> str:
    from experiments.studies.precision import replication_text

    others = f"{summary.by_others} run by another process, " if summary.by_others else ""
    return (
        f"{study.name}: {summary.total} episodes ({len(study.points)} configurations × "
        f"{replication_text(study)} seeds): {summary.ran} run, {summary.skipped} already "
        f"stored, {others}{len(summary.failures)} failed, {summary.missing} missing; "
        f"{elapsed:.1f} s; "
        f"results in {results}"
    )
