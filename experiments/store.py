"""The durable store of finished episodes: one SQLite file per results folder.

Each episode is committed in its own transaction the moment it finishes, under the
stable key of its configuration and seed (:func:`experiments.episode.episode_key`), so a
run killed at any instant loses only the episodes still running, and a restart skips
every key already stored. A study's membership — which (point, replicate) it needs and
under which key — is stored too: tables and plots read exactly the study's episodes and
never records of another configuration that share the folder.

Only the coordinating process writes; workers return records to it.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from experiments.canonical import canonical_json
from experiments.episode import EpisodeRecord
from experiments.spec import Study

DATABASE_NAME = "results.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS episodes (
    key TEXT PRIMARY KEY,
    record TEXT NOT NULL,       -- EpisodeRecord.to_dict() as canonical JSON, wall time excluded
    wall_time_s REAL NOT NULL,  -- kept apart: not a result, never compared
    finished_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS studies (
    study_id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    spec TEXT NOT NULL,
    started_at TEXT NOT NULL,
    last_run_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS members (
    study_id TEXT NOT NULL REFERENCES studies(study_id),
    label TEXT NOT NULL,
    replicate INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    key TEXT NOT NULL,
    PRIMARY KEY (study_id, label, replicate)
);
"""


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def database_path(results: str | Path) -> Path:
    """The SQLite file of a results folder (or the file itself when given one)."""
    path = Path(results)
    return path if path.suffix == ".sqlite" else path / DATABASE_NAME


class ResultStore:
    """Episodes and studies of one results folder.

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, results: str | Path, *, create: bool = True) -> None:
        self.path = database_path(results)
        if not self.path.exists() and not create:
            raise FileNotFoundError(f"{self.path}: no results stored there")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        # WAL keeps readers (a `report` during a run) off the writer's back; FULL sync
        # makes each committed episode survive a power cut, not only a killed process.
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.executescript(_SCHEMA)

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # --- episodes -------------------------------------------------------------------

    def add(self, record: EpisodeRecord) -> bool:
        """Commit one finished episode; returns False if its key was already stored."""
        data = record.to_dict()
        wall_time = data.pop("wall_time_s")
        with self._transaction():
            cursor = self._db.execute(
                "INSERT OR IGNORE INTO episodes VALUES (?, ?, ?, ?)",
                (record.key, canonical_json(data), wall_time, _now()),
            )
        return cursor.rowcount == 1

    def stored_keys(self, keys: Iterable[str] | None = None) -> set[str]:
        """Keys already stored (among ``keys``, when given)."""
        rows = self._db.execute("SELECT key FROM episodes").fetchall()
        stored = {row[0] for row in rows}
        return stored if keys is None else stored & set(keys)

    def records(self, keys: Iterable[str] | None = None) -> dict[str, EpisodeRecord]:
        """Stored records by key (all of them, or those among ``keys``)."""
        rows = self._db.execute("SELECT key, record, wall_time_s FROM episodes").fetchall()
        wanted = None if keys is None else set(keys)
        return {
            key: EpisodeRecord.from_dict(json.loads(record) | {"wall_time_s": wall_time})
            for key, record, wall_time in rows
            if wanted is None or key in wanted
        }

    def __len__(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]

    # --- studies --------------------------------------------------------------------

    def register(self, study: Study) -> str:
        """Record a study and the episodes it needs; returns its id. Idempotent."""
        study_id = study.study_id
        now = _now()
        with self._transaction():
            self._db.execute(
                "INSERT INTO studies VALUES (?, ?, ?, ?, ?) "
                "ON CONFLICT(study_id) DO UPDATE SET last_run_at = excluded.last_run_at",
                (study_id, study.name, canonical_json(study.to_dict()), now, now),
            )
            self._db.executemany(
                "INSERT OR IGNORE INTO members VALUES (?, ?, ?, ?, ?)",
                [(study_id, t.label, t.replicate, t.seed, t.key) for t in study.trials()],
            )
        return study_id

    def studies(self) -> list[dict[str, Any]]:
        """Stored studies, the most recently run last."""
        rows = self._db.execute(
            "SELECT study_id, name, started_at, last_run_at FROM studies "
            "ORDER BY last_run_at, rowid"
        ).fetchall()
        return [
            dict(zip(("study_id", "name", "started_at", "last_run_at"), r, strict=True))
            for r in rows
        ]

    def study(self, which: str | None = None) -> Study:
        """A stored study by id or name (the latest run of that name); the latest by default."""
        candidates = [
            s for s in self.studies() if which is None or which in (s["study_id"], s["name"])
        ]
        if not candidates:
            known = ", ".join(sorted({s["name"] for s in self.studies()})) or "none"
            raise KeyError(f"{self.path}: no study {which!r}; stored studies: {known}")
        (spec,) = self._db.execute(
            "SELECT spec FROM studies WHERE study_id = ?", (candidates[-1]["study_id"],)
        ).fetchone()
        return Study.from_dict(json.loads(spec))

    def members(self, study: Study) -> list[dict[str, Any]]:
        """The (label, replicate, seed, key) rows of a study, with ``stored`` telling whether
        its episode has finished."""
        rows = self._db.execute(
            "SELECT m.label, m.replicate, m.seed, m.key, e.key IS NOT NULL FROM members m "
            "LEFT JOIN episodes e ON e.key = m.key WHERE m.study_id = ? "
            "ORDER BY m.replicate, m.label",
            (study.study_id,),
        ).fetchall()
        names = ("label", "replicate", "seed", "key", "stored")
        return [dict(zip(names, row[:4] + (bool(row[4]),), strict=True)) for row in rows]

    def _transaction(self) -> _Transaction:
        # The connection is in autocommit mode (isolation_level=None); this wraps an
        # explicit BEGIN IMMEDIATE … COMMIT, or ROLLBACK on error.
        return _Transaction(self._db)


class _Transaction:
    def __init__(self, db: sqlite3.Connection) -> None:
        self._db = db

    def __enter__(self) -> None:
        self._db.execute("BEGIN IMMEDIATE")

    def __exit__(self, exc_type: object, *rest: object) -> None:
        self._db.execute("ROLLBACK" if exc_type else "COMMIT")
