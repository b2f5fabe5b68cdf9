"""The ``stigmergy`` command: a dispatcher over subcommands, one module each.

A subcommand module in :mod:`experiments.commands` defines ``register(subparsers)``,
which adds its parser and sets ``handler`` (a function ``(args) -> exit code``). A new
subcommand is a new module named in :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from experiments.episodes.episode import code_version
from experiments.episodes.policy_errors import ctrl_c

COMMANDS = (
    "experiments.commands.run",
    "experiments.commands.scale",
    "experiments.commands.sweep",
    "experiments.commands.report",
    "experiments.commands.play",
    "experiments.commands.bench",
    "experiments.commands.docs",
)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (``--help`` shows the usage)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="stigmergy",
        description="Foraging robot swarms coordinating through virtual pheromones.",
    )
    parser.add_argument("--version", action="version", version=f"stigmergy {code_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    # Policy specs such as ``my_policies:Straight`` name modules of the directory the
    # command runs in, as with ``python -m``; a console script does not search it.
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    parser = build_parser()
    args = parser.parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        if hasattr(signal, "SIGXFSZ"):
            # past a file-size limit (ulimit -f) a write fails with an error to report in
            # one line, rather than the signal killing the process without a word
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    previous = signal.getsignal(signal.SIGINT)
    main_thread = threading.current_thread() is threading.main_thread()
    if previous is signal.default_int_handler and main_thread:
        # Ctrl-C as before, noted, so that a policy's own KeyboardInterrupt is a failure
        signal.signal(signal.SIGINT, ctrl_c)
    terminations = {}
    if main_thread:
        # `kill` and a closed terminal end any command with one line (a sweep handles
        # them itself, keeping what it stored)
        for name in ("SIGTERM", "SIGHUP"):
            number = getattr(signal, name, None)
            if number is not None and signal.getsignal(number) is signal.SIG_DFL:
                terminations[number] = signal.signal(number, _terminated)
    try:
        return int(args.handler(args) or 0)
    except BrokenPipeError:  # e.g. `stigmergy report … | head`: the reader left
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except user_errors() as error:
        print(f"stigmergy {args.command}: error: {one_line(error)}", file=sys.stderr)
        return 2
    except Terminated as stop:
        print(f"stigmergy {args.command}: stopped by {stop.name}", file=sys.stderr)
        return 128 + stop.number
    except KeyboardInterrupt:  # Ctrl-C outside a sweep (a sweep stops by itself)
        print(f"stigmergy {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is signal.default_int_handler and signal.getsignal(signal.SIGINT) is ctrl_c:
            signal.signal(signal.SIGINT, previous)
        for number, handler in terminations.items():
            signal.signal(number, handler)


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived while a command ran (no KeyboardInterrupt, which a
    policy's code may raise itself, and no Exception, which a policy's failure is)."""

    def __init__(self, number: int) -> None:
        self.number, self.name = number, signal.Signals(number).name
        super().__init__(self.name)


def _terminated(number: int, frame: object) -> None:
    raise Terminated(number)


def user_errors() -> tuple[type[BaseException], ...]:
    """What a user's mistake (or a fault of their machine) raises: shown in one line."""
    from experiments.episodes.episode import PolicyError
    from experiments.studies.backends import BackendLost
    from experiments.studies.store import StoreError

    return (ValueError, TypeError, KeyError, OSError, StoreError, BackendLost, PolicyError)


def one_line(error: BaseException) -> str:
    """The message of ``error`` in one line, naming the file of an OSError."""
    if isinstance(error, KeyError) and error.args:
        text = str(error.args[0])
    elif isinstance(error, OSError) and error.strerror:
        text = f"{error.filename}: {error.strerror}" if error.filename else error.strerror
    else:
        text = str(error) or type(error).__name__
    lines = text.strip().splitlines()
    return lines[0] if lines else type(error).__name__


if __name__ == "__main__":
    sys.exit(main())
