"""Stored benchmark runs: a benchmark's measurements beside what made them.

A run is one JSON object::

    {"benchmark": "startup", "meta": {...}, "results": {...}}

``meta`` holds the command line, the UTC date and time, the host's CPU count and load,
the Python, numpy and numba versions, the project's version and the git commit of the
code measured (and whether its sources differed from that commit). ``results`` is the
benchmark's own summary, small enough to commit: what a table shows, not raw samples.
The documentation's generators (:mod:`experiments.docs.benchmarks`) read these files.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

#: The keys every stored run's ``meta`` carries.
META_KEYS = (
    "command",
    "date_utc",
    "cpu_count",
    "load_average",
    "machine",
    "python",
    "numpy",
    "numba",
    "package_version",
    "commit",
    "sources_modified",
)

#: The folder of the measured code: the checkout that holds the imported packages.
CODE_ROOT = Path(__file__).resolve().parents[2]

#: Where the documentation expects stored runs, under the repository's root.
RUNS = Path("docs") / "data" / "benchmarks"

#: The measured code: the packages and the benchmark scripts (not the docs' generators).
SOURCES = ("stigmergy", "agents", "experiments", "benchmarks", ":(exclude)experiments/docs")


def _git(*arguments: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(CODE_ROOT), *arguments], capture_output=True, text=True,
            check=True, timeout=30,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip()


def command_line(argv: list[str] | None = None) -> str:
    """The command that was run, as a reader would type it from the repository's root."""
    argv = list(sys.argv if argv is None else argv)
    program, arguments = Path(argv[0]), argv[1:]
    if program.name in ("stigmergy", "cli.py", "__main__.py"):
        return shlex.join(["stigmergy", *arguments])
    try:
        shown = str(program.resolve().relative_to(CODE_ROOT))
    except ValueError:
        shown = str(program)
    return shlex.join(["python", shown, *arguments])


def package_version() -> str:
    """The version the measured checkout declares (its ``pyproject.toml``), which an
    installed distribution of another checkout cannot mask; else the installed one's."""
    pyproject = CODE_ROOT / "pyproject.toml"
    if pyproject.is_file():
        with pyproject.open("rb") as file:
            return tomllib.load(file)["project"]["version"]
    from stigmergy import __version__

    return __version__


def metadata(argv: list[str] | None = None) -> dict[str, Any]:
    """What made a run: the command, when, where, and the versions of what it measured."""
    import numba
    import numpy

    modified = _git("status", "--porcelain", "--", *SOURCES)
    return {
        "command": command_line(argv),
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M"),
        "cpu_count": os.cpu_count(),
        "load_average": round(os.getloadavg()[0], 2),
        "machine": platform.machine(),
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "package_version": package_version(),
        "commit": _git("rev-parse", "--short=12", "HEAD"),
        "sources_modified": None if modified is None else bool(modified),
    }


def write_run(
    path: Path | str,
    benchmark: str,
    results: dict[str, Any],
    *,
    meta: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write one run to ``path`` (its folder made if missing); returns what was written.

    ``meta`` is taken at the call unless given: call :func:`metadata` at the start of a
    run to record the load the run started under.
    """
    run = {"benchmark": benchmark, "meta": metadata() if meta is None else meta,
           "results": results}  # fmt: skip
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(run, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return run


def read_run(path: Path | str) -> dict[str, Any]:
    """A stored run, checked to carry its benchmark's name, its metadata and results."""
    path = Path(path)
    run = json.loads(path.read_text(encoding="utf-8"))
    missing = [key for key in ("benchmark", "meta", "results") if key not in run]
    missing += [f"meta.{key}" for key in META_KEYS if key not in run.get("meta", {})]
    if missing:
        raise ValueError(f"{path}: a stored run lacks {', '.join(missing)}")
    return run
