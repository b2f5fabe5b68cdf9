"""The durable store of finished episodes: one SQLite file per results folder.

Each episode is committed in its own transaction the moment it finishes, under the
stable key of its configuration and seed (:func:`experiments.episodes.episode.episode_key`), so a
run killed at any instant loses only the episodes still running, and a restart skips
every key already stored. A study's membership — which (point, replicate) it needs and
under which key — is stored too: tables and plots read exactly the study's episodes and
never records of another configuration that share the folder.

Only coordinating processes write; workers return records to them. Several coordinators
may share a folder: each claims an episode in the ``claims`` table before running it, and
keeps its claims alive with a heartbeat, so an episode is computed once, and the episodes
of a coordinator that died are run by another once their claims go stale — at once when
it ran on the same host and its process is gone.

A database that fails SQLite's integrity check is never written to, and a read-only one
is opened read-only; every such fault is a :class:`StoreError` that names the file and
says what to do.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sqlite3
import time
from collections.abc import Iterable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from experiments.episodes.canonical import canonical_json
from experiments.episodes.episode import EpisodeRecord
from experiments.studies.spec import Study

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
CREATE TABLE IF NOT EXISTS claims (
    key TEXT PRIMARY KEY,       -- an episode some coordinator is running
    owner TEXT NOT NULL,        -- that coordinator (host:pid:random)
    heartbeat REAL NOT NULL     -- its last sign of life, seconds since the epoch
);
"""


class StoreError(Exception):
    """A results database that cannot be used as asked; the message names the file and
    says what to do."""


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def database_path(results: str | Path) -> Path:
    """The SQLite file of a results folder (or the file itself when given one)."""
    path = Path(results)
    return path if path.suffix == ".sqlite" else path / DATABASE_NAME


class ResultStore:
    """Episodes and studies of one results folder.

    Use as a context manager, or call :meth:`close`.

    Args:
        results: The results folder, or its ``results.sqlite``.
        create: Create the folder and database when missing (else FileNotFoundError).
        read_only: Open for reading only (``stigmergy report``); works on read-only
            files and folders.

    Raises:
        StoreError: the path is a file where a folder belongs (or the reverse), the
            database is damaged, or it cannot be written.
    """

    def __init__(
        self, results: str | Path, *, create: bool = True, read_only: bool = False
    ) -> None:
        self.path = database_path(results)
        self.read_only = read_only
        _check_kinds(Path(results), self.path)
        if not self.path.exists() and (read_only or not create):
            raise FileNotFoundError(f"{self.path}: no results stored there")
        if read_only:
            self._db = _connect_read_only(self.path)
            self._check_integrity()
            self._check_tables()
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise StoreError(
                f"{self.path.parent}: cannot create the results folder: {error.strerror}"
            ) from None
        # One thread at a time, not always the one that opened it (a run in a thread).
        self._db = self._open(
            lambda: sqlite3.connect(self.path, timeout=30.0, check_same_thread=False)
        )
        self._check_integrity()  # before the first write, which the pragmas below are
        with self._writing():
            # WAL keeps readers (a `report` during a run) off the writer's back; FULL
            # sync makes each committed episode survive a power cut, not only a kill.
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.executescript(_SCHEMA)

    def _open(self, connect: Any) -> sqlite3.Connection:
        try:
            db = connect()
        except sqlite3.Error as error:
            raise StoreError(f"{self.path}: cannot be opened ({error})") from None
        db.isolation_level = None  # autocommit; _transaction() issues BEGIN … COMMIT
        return db

    def _check_integrity(self) -> None:
        """Raise a StoreError, writing nothing, if SQLite finds the file damaged."""
        try:
            rows = self._db.execute("PRAGMA quick_check").fetchall()
        except sqlite3.DatabaseError as error:
            problem = str(error)
        else:
            problem = "" if rows == [("ok",)] else "; ".join(str(r[0]) for r in rows[:3])
        if problem:
            self._db.close()
            raise StoreError(
                f"{self.path}: damaged ({problem}); it was left as it is: move it away, or "
                "restore a copy, and run again"
            )

    def _check_tables(self) -> None:
        """Raise a StoreError unless the (read-only) file holds a results store's tables:
        an empty file or another program's database is named, not read."""
        tables = {row[0] for row in self._db.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}  # fmt: skip
        if not {"studies", "episodes"} <= tables:
            self._db.close()
            raise StoreError(
                f"{self.path}: not a results store (it has no tables 'studies' and "
                "'episodes'): a `stigmergy sweep` or `scale` writes one"
            )

    @contextlib.contextmanager
    def _writing(self) -> Iterator[None]:
        """Turn SQLite's faults on writing into StoreErrors that say what to do."""
        try:
            yield
        except sqlite3.OperationalError as error:
            text = str(error)
            if "readonly" in text or "read-only" in text:
                raise StoreError(
                    f"{self.path}: read-only: make it (and its folder) writable, or pass "
                    "--results to write elsewhere; `stigmergy report` reads it as it is"
                ) from None
            if "full" in text:
                raise StoreError(
                    f"{self.path}: the disk is full; every episode committed so far is kept: "
                    "free some space and run again"
                ) from None
            raise StoreError(f"{self.path}: cannot be written ({text}){_size_limit()}") from None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # --- episodes -------------------------------------------------------------------

    def add(self, record: EpisodeRecord, owner: str | None = None) -> bool:
        """Commit one finished episode, and drop ``owner``'s claim on it; returns False if
        its key was already stored."""
        data = record.to_dict()
        wall_time = data.pop("wall_time_s")
        with self._transaction():
            cursor = self._db.execute(
                "INSERT OR IGNORE INTO episodes VALUES (?, ?, ?, ?)",
                (record.key, canonical_json(data), wall_time, _now()),
            )
            if owner is not None:
                self._db.execute(
                    "DELETE FROM claims WHERE key = ? AND owner = ?", (record.key, owner)
                )
        return cursor.rowcount == 1

    # --- claims ---------------------------------------------------------------------

    def claim(
        self, keys: Iterable[str], owner: str, stale_after: float
    ) -> tuple[list[str], set[str], set[str]]:
        """Claim episodes for ``owner`` in one transaction.

        Args:
            keys: Episodes ``owner`` means to run.
            owner: The claiming coordinator's id.
            stale_after: Seconds without a heartbeat after which another's claim lapses.

        Returns:
            ``(claimed, stored, taken)``: the keys now claimed by ``owner`` (in order),
            those already stored, and those another live coordinator holds.
        """
        now = time.time()
        claimed, stored, taken = [], set(), set()
        # A lost claim costs one episode run twice, never a result: no fsync for claims.
        self._db.execute("PRAGMA synchronous=NORMAL")
        try:
            with self._transaction():
                for key in keys:
                    if self._db.execute("SELECT 1 FROM episodes WHERE key = ?", (key,)).fetchone():
                        stored.add(key)
                        continue
                    holder = self._db.execute(
                        "SELECT owner, heartbeat FROM claims WHERE key = ?", (key,)
                    ).fetchone()
                    if holder and holder[0] != owner and now - holder[1] < stale_after:
                        if claimer_alive(holder[0]):
                            taken.add(key)
                            continue
                    self._db.execute(
                        "INSERT OR REPLACE INTO claims VALUES (?, ?, ?)", (key, owner, now)
                    )
                    claimed.append(key)
        finally:
            self._db.execute("PRAGMA synchronous=FULL")
        return claimed, stored, taken

    def heartbeat(self, owner: str) -> None:
        """Tell other coordinators that ``owner``'s claims are alive."""
        with self._transaction():
            self._db.execute(
                "UPDATE claims SET heartbeat = ? WHERE owner = ?", (time.time(), owner)
            )

    def release(self, owner: str) -> None:
        """Drop every claim of ``owner`` (its run is over), so nobody waits for them."""
        with self._transaction():
            self._db.execute("DELETE FROM claims WHERE owner = ?", (owner,))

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

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        """An explicit BEGIN IMMEDIATE … COMMIT (ROLLBACK on error) on the autocommit
        connection, its SQLite faults turned into StoreErrors."""
        if self.read_only:
            raise StoreError(f"{self.path}: opened read-only; nothing can be written")
        with self._writing():
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield
            except BaseException:
                with contextlib.suppress(sqlite3.Error):
                    self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")


def claimer_alive(owner: str) -> bool:
    """Whether the coordinator ``owner`` (``host:pid:random``) may still be running: one
    on this host whose process is gone (killed) is not, and its claims lapse at once."""
    host, _, rest = owner.partition(":")
    pid = rest.partition(":")[0]
    if host != socket.gethostname() or not pid.isdigit():
        return True  # another machine's: only its heartbeat tells
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # alive, another user's
    return True


def _check_kinds(results: Path, database: Path) -> None:
    """A results folder that is a file, or a database that is a folder, named as such."""
    if database != results and results.exists() and not results.is_dir():
        raise StoreError(
            f"{results}: a file, not a results folder: pass --results a folder (or a .sqlite file)"
        )
    if database.is_dir():
        raise StoreError(
            f"{database}: a folder where the results database should be a file: move it away"
        )


def _connect_read_only(path: Path) -> sqlite3.Connection:
    """A read-only connection that leaves the folder as it was.

    With no write-ahead log beside the file no writer has it open, and it is read as
    immutable: a plain read-only connection would leave a log and its index behind, and
    cannot open at all in a read-only folder. With a log (a run under way) it is read
    through the log, as an ordinary reader.
    """
    live = path.with_name(path.name + "-wal").exists()
    for mode in ("mode=ro", "immutable=1") if live else ("immutable=1",):
        try:
            uri = f"{path.resolve().as_uri()}?{mode}"
            db = sqlite3.connect(uri, uri=True, timeout=30.0, check_same_thread=False)
            db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
        except sqlite3.OperationalError as error:
            last = error
            continue
        except sqlite3.DatabaseError:
            return db  # damaged: the integrity check says so
        db.isolation_level = None
        return db
    raise StoreError(f"{path}: cannot be opened for reading ({last})")


def _size_limit() -> str:
    """A hint naming this process's file-size limit (``ulimit -f``), if it has one: SQLite
    reports a write past it as a plain I/O error."""
    try:
        import resource
    except ImportError:  # not POSIX
        return ""
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if soft == resource.RLIM_INFINITY:
        return ""
    return f"; this process may write files of at most {soft:,} bytes (ulimit -f): raise it"
