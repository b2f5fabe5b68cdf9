"""A study's stored run in a form small enough to keep in the repository.

A results folder holds every step of every episode (tens of megabytes); the
documentation's tables need each episode's figures only. An archive keeps the study as
it was stored (its spec, seeds and code fingerprint), each stored episode's row of
:func:`experiments.analysis.tables.episode_frame`, and when and by which release and
commit the episodes ran. From it :meth:`Archive.results` gives the same tables
``stigmergy report`` prints from the results folder.
"""

from __future__ import annotations

import gzip
import json
import math
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from experiments.analysis.tables import Results, load
from experiments.episodes.episode import code_version
from experiments.studies.spec import Study
from experiments.studies.store import ResultStore

#: Where archives live, relative to the repository's root.
FOLDER = Path("docs/data/results")
SUFFIX = ".json.gz"
#: Columns of the episode frame left out: machine time is not a result.
LEFT_OUT = ("wall_time_s",)


@dataclass(frozen=True)
class Archive:
    """A study's stored run, reduced to each episode's figures.

    Attributes:
        spec: The spec file the study was run from, relative to the repository's root.
        study: The study as stored.
        episodes: One row per stored episode (as :func:`~experiments.analysis.tables.load`).
        missing: Episodes of the study that were not stored.
        run: ``started_at`` and ``last_run_at`` (UTC), ``version`` (the package's),
            ``commit`` (of the code run, if known) and ``episode_time_s`` (the episodes'
            total time, for scale).
    """

    spec: str
    study: Study
    episodes: pd.DataFrame
    missing: int
    run: dict[str, Any]

    def results(self) -> Results:
        """The study's results, without the episodes' step-by-step records."""
        return Results(self.study, self.episodes, {}, self.missing)

    @property
    def name(self) -> str:
        return Path(self.spec).stem


def capture(results: Path, spec: Path, root: Path, *, commit: str | None = None) -> Archive:
    """The archive of the latest study stored in ``results``, run from ``spec``."""
    full = load(results)
    with ResultStore(results, read_only=True) as store:
        (row,) = [s for s in store.studies() if s["study_id"] == full.study.study_id]
    versions = {code_version()}
    run = {
        "started_at": row["started_at"],
        "last_run_at": row["last_run_at"],
        "version": versions.pop(),
        "commit": commit or _commit(root),
        "episode_time_s": round(float(full.episodes["wall_time_s"].sum()), 1)
        if len(full.episodes)
        else 0.0,
    }
    frame = full.episodes.drop(columns=[c for c in LEFT_OUT if c in full.episodes])
    relative = spec.resolve().relative_to(root.resolve()).as_posix()
    return Archive(relative, full.study, frame, full.missing, run)


def write(archive: Archive, root: Path) -> Path:
    """Write ``archive`` to ``docs/data/results/<spec name>.json.gz``; returns the path.

    The file's bytes depend only on the archive (no time stamp in the gzip header)."""
    path = root / FOLDER / f"{archive.name}{SUFFIX}"
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {
        "spec": archive.spec,
        "study": archive.study.to_dict(),
        "missing": archive.missing,
        "run": archive.run,
        "columns": list(archive.episodes.columns),
        "rows": [[_plain(v) for v in row] for row in archive.episodes.itertuples(index=False)],
    }
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)
    path.write_bytes(gzip.compress(text.encode("utf-8"), mtime=0))
    return path


def read(path: Path) -> Archive:
    """The archive stored at ``path``."""
    try:
        data = json.loads(gzip.decompress(path.read_bytes()))
        frame = pd.DataFrame(data["rows"], columns=data["columns"])
        return Archive(
            data["spec"], Study.from_dict(data["study"]), frame, data["missing"], data["run"]
        )
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: not a results archive ({error})") from None


def archives(root: Path) -> dict[str, Archive]:
    """Every archive of the repository by its spec's name."""
    found = {}
    for path in sorted((root / FOLDER).glob(f"*{SUFFIX}")):
        archive = read(path)
        found[archive.name] = archive
    return found


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def _commit(root: Path) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=10, check=True,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None


def spec_changes(stored: Study, current: Study) -> list[str]:
    """Where a stored study differs from what its spec describes now, the code it ran
    aside (every code change moves the fingerprint): ``[]`` when the spec still holds."""
    changes: list[str] = []
    _differences(_without_code(stored.to_dict()), _without_code(current.to_dict()), "", changes)
    return [change for change in changes if not _added_at_default(change, current)]


def _added_at_default(change: str, current: Study) -> bool:
    """A world field added to the code after the run, at its default value, which is the
    behaviour the run had: ``/points[3]/config/pheromone_noise only now``."""
    from stigmergy.config import ForagingConfig

    found = re.fullmatch(r"/points\[(\d+)\]/config/(\w+) only now", change)
    if not found:
        return False
    index, name = int(found[1]), found[2]
    default = getattr(ForagingConfig(), name, _MISSING)
    return current.points[index].config.get(name, _MISSING) == default


_MISSING = object()


def _without_code(study: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in study.items() if k != "code"}


def _differences(old: Any, new: Any, where: str, changes: list[str]) -> None:
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new), key=str):
            if key not in old or key not in new:
                side = "now" if key not in old else "when run"
                changes.append(f"{where}/{key} only {side}")
            else:
                _differences(old[key], new[key], f"{where}/{key}", changes)
    elif isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            _differences(a, b, f"{where}[{i}]", changes)
    elif old != new:
        changes.append(f"{where or '/'}: {old!r} when run, {new!r} now")
