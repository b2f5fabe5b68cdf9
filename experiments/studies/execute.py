"""Running a study's missing episodes: in this process, on local worker processes, or on Dask.

Whatever the backend (:mod:`experiments.studies.backends`), each worker calls :func:`run_trial`
— which calls :func:`experiments.episodes.episode.run_episode` — and sends the record back; only
coordinating processes write the store, one committed transaction per finished episode.
Episodes already stored are skipped, so a study interrupted by Ctrl-C, SIGKILL or a lost
worker finishes by running it again. Records do not depend on the backend, the number of
workers or the order in which episodes finish.

An episode is claimed in the store before it is handed to a worker, and the claim is
kept alive by a heartbeat: two sweeps of one study into one folder compute each
episode once, and the claims of a coordinator that was killed lapse after
``claim_timeout`` seconds, when another runs its episodes. A worker that dies under its
episode sends it back to be run again (:data:`MAX_ATTEMPTS` times in all, then it is
reported failed); a backend with no worker left stops the run, keeping what is stored.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
import time
import traceback
import uuid
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from experiments.episodes.episode import EpisodeRecord, run_episode
from experiments.episodes.policy_errors import ctrl_c, describe
from experiments.studies.backends import (
    BackendLost,
    DaskBackend,
    PoolBackend,
    Runner,
    SerialBackend,
)
from experiments.studies.spec import Study, Trial
from experiments.studies.store import ResultStore, StoreError

#: Runs of one episode whose worker died under it before it is reported failed.
MAX_ATTEMPTS = 2
#: Seconds without a heartbeat after which another coordinator's claim lapses.
CLAIM_TIMEOUT_S = 60.0
#: Seconds between looks at episodes another coordinator runs.
POLL_S = 0.5


class Failure(NamedTuple):
    """An episode that did not finish: where, and why in one line and in full."""

    label: str
    seed: int
    error: str  # the full traceback, for the log
    message: str  # one line: the policy, robot and step when a policy failed


@dataclass
class RunSummary:
    """What one call of :func:`run_study` did.

    Attributes:
        total: Distinct episodes the study needs.
        skipped: Of those, already stored before this run.
        ran: Finished and stored by this run.
        by_others: Finished by another process sweeping into the same store meanwhile.
        failures: One :class:`Failure` per episode that did not finish.
        interrupted: The run was stopped by Ctrl-C, SIGTERM, SIGHUP or SIGQUIT (finished
            episodes are kept, claims released).
        signal: The signal that stopped it (``"SIGINT"`` for Ctrl-C), or ``""``.
        stopped: Why the backend stopped the run early (no worker left, …), or ``""``.
    """

    total: int = 0
    skipped: int = 0
    ran: int = 0
    by_others: int = 0
    failures: list[Failure] = field(default_factory=list)
    interrupted: bool = False
    signal: str = ""
    stopped: str = ""

    @property
    def missing(self) -> int:
        return self.total - self.skipped - self.ran - self.by_others


class EpisodeTimeLimit(Exception):
    """An episode ran past its time limit (raised where its code was running: in a
    policy, it is named with its robot and step)."""


def trial_payload(
    trial: Trial, time_limit: float | None = None, verify: bool = False
) -> dict[str, Any]:
    """What a worker needs to run a trial: plain data, picklable and small."""
    return {
        "key": trial.key,
        "label": trial.label,
        "seed": trial.seed,
        "config": trial.config,
        "team": list(trial.team),
        "time_limit": time_limit,
        "verify": verify,
    }


class NotReproducible(RuntimeError):
    """Two runs of one episode under one key gave different records."""


def _global_random_state() -> tuple[int, int]:
    """A digest of numpy's and Python's global random states."""
    import random

    _, key, *position = np.random.get_state()  # noqa: NPY002 - read, to find a policy using it
    return hash((key.tobytes(), *position)), hash(random.getstate())


def _reproduced(payload: dict[str, Any], record: Any) -> None:
    """Run the episode of ``payload`` again and raise :class:`NotReproducible`, naming
    its policies and why when that can be told, unless it gives ``record`` again."""
    before = _global_random_state()
    again = run_episode(payload["config"], payload["team"], payload["seed"])
    if again == record:
        return
    names = sorted({str(spec.get("policy", spec)) if isinstance(spec, dict) else str(spec)
                    for spec in payload["team"]})  # fmt: skip
    differs = next(
        (f"{name} {getattr(record, name)} then {getattr(again, name)}"
         for name in ("steps", "delivered", "completed") if getattr(record, name) != getattr(
             again, name)), "their robots' records differ",
    )  # fmt: skip
    why = (
        "it draws from the global random state (np.random or random), not from the "
        "generator each robot is given"
        if _global_random_state() != before
        else "it depends on something besides its seed and observations (time, files, "
        "state kept between episodes)"
    )
    raise NotReproducible(
        f"policy {', '.join(names)} is not reproducible: two runs of this episode under one "
        f"key differ ({differs}); {why}; nothing was stored for it"
    )


@contextlib.contextmanager
def _time_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`EpisodeTimeLimit` in this thread after ``seconds``: by an alarm in a
    process's main thread, elsewhere (a Dask worker's thread) by an exception a timer
    sets for this thread, which lands at its next Python instruction (code stuck in C or
    compiled code is left to the backend's own, harder limit)."""
    if not seconds:
        yield
        return
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "setitimer"
    ):
        with _thread_time_limit(seconds):
            yield
        return

    def expire(number: int, frame: Any) -> None:
        raise EpisodeTimeLimit(f"the episode ran past its time limit of {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@contextlib.contextmanager
def _thread_time_limit(seconds: float) -> Iterator[None]:
    """:func:`_time_limit` for a thread that is not a process's main thread."""
    import ctypes

    class Expired(EpisodeTimeLimit):  # raised by its class: the message is built in
        def __init__(self) -> None:
            super().__init__(f"the episode ran past its time limit of {seconds:g} s")

    Expired.__name__ = Expired.__qualname__ = EpisodeTimeLimit.__name__

    target = ctypes.c_ulong(threading.get_ident())
    set_exception = ctypes.pythonapi.PyThreadState_SetAsyncExc
    lock, done = threading.Lock(), threading.Event()

    def expire() -> None:
        with lock:
            if not done.is_set():
                set_exception(target, ctypes.py_object(Expired))

    timer = threading.Timer(seconds, expire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        with lock:
            done.set()
            timer.cancel()
            set_exception(target, None)  # one set as the episode ended is dropped


def run_trial(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker entry point: run one episode; never raises, so one bad episode stops nothing.

    Returns:
        ``{"key", "record"}`` with the record as a dict, or ``{"key", "error",
        "message"}`` with the traceback and a one-line account of it.
    """
    try:
        with _time_limit(payload.get("time_limit")):
            record = run_episode(payload["config"], payload["team"], payload["seed"])
            if payload.get("verify"):
                _reproduced(payload, record)
        if record.key != payload["key"]:
            raise RuntimeError(
                f"the worker computed key {record.key} for {payload['key']}: "
                "it runs another version of the code"
            )
        return {"key": payload["key"], "record": record.to_dict()}
    except Exception as error:  # noqa: BLE001 - reported to the coordinator with its traceback
        message = describe(error)
        return {"key": payload["key"], "error": traceback.format_exc(), "message": message}


def compile_first(trials: list[Trial]) -> tuple[list[Trial], list[Trial]]:
    """The first trial of each set of policy classes the trials' teams are made of, and
    the others, in order.

    A cold cache compiles each class's team step once, in the process that first runs it;
    running one trial of each on workers of their own before the rest compiles different
    classes side by side instead of the same ones on every worker at once (a study of
    ``reactive``, ``memory_only`` and ``stigmergic`` compiles two: the first two share
    ``ReactivePolicy``).
    """
    firsts: dict[tuple[str, ...], Trial] = {}
    for trial in trials:
        firsts.setdefault(_classes(trial.team), trial)
    chosen = {id(trial) for trial in firsts.values()}
    return list(firsts.values()), [trial for trial in trials if id(trial) not in chosen]


def _classes(team: tuple[dict[str, Any], ...]) -> tuple[str, ...]:
    """The policy classes of a team, by qualified name (a spec that does not resolve
    stands for itself: its trial fails with its own message later)."""
    import agents

    names = set()
    for spec in team:
        try:
            cls = agents.resolve(spec["policy"])
            names.add(f"{cls.__module__}:{cls.__qualname__}")
        except (ValueError, TypeError):
            names.add(repr(spec["policy"]))
    return tuple(sorted(names))


def pending_trials(study: Study, store: ResultStore) -> tuple[list[Trial], int]:
    """The study's distinct episodes not yet stored, and how many distinct ones it has."""
    distinct: dict[str, Trial] = {}
    for trial in study.trials():
        distinct.setdefault(trial.key, trial)
    stored = store.stored_keys(distinct)
    return [t for key, t in distinct.items() if key not in stored], len(distinct)


def run_study(
    study: Study,
    store: ResultStore,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    runner: Runner = run_trial,
    claim_timeout: float = CLAIM_TIMEOUT_S,
    episode_time_limit: float | None = None,
    verify: int = 1,
) -> RunSummary:
    """Run every episode of ``study`` that ``store`` lacks, committing each as it finishes.

    Args:
        study: The study; it is registered in the store first.
        store: Where finished episodes go.
        workers: Local worker processes (default: every core); 1 runs in this process.
            Ignored with ``scheduler``.
        scheduler: Address of a Dask distributed scheduler (``tcp://host:8786``).
        progress: Show a progress bar; ``None`` shows one only on a terminal.
        runner: Picklable function run per trial (tests substitute their own).
        claim_timeout: Seconds after which the claim of a coordinator that stopped
            beating lapses, and this run takes its episodes over.
        episode_time_limit: Seconds after which an episode is failed, or None: the
            worker raises :class:`EpisodeTimeLimit` where the episode's code runs (a
            policy is named with its robot and step); one stuck in compiled code, where
            no Python signal handler runs, is ended with its worker process a little
            later (local and Dask workers; one worker in this process cannot be).
        verify: Episodes of each point (its first ones to run) run twice, their two
            records compared: one that differs fails with one line naming the policy
            (:class:`NotReproducible`) and nothing is stored under its key. 0: none.

    Returns:
        A :class:`RunSummary`; Ctrl-C, SIGTERM, SIGHUP or SIGQUIT end the run early with
        ``interrupted=True`` and ``signal`` naming it, a
        backend with no worker left with ``stopped`` saying so.

    Raises:
        BackendLost: the Dask scheduler cannot be reached.
        StoreError: the store cannot be written (read-only, full disk).
    """
    if workers is not None and workers < 1:
        raise ValueError(f"workers={workers}: must be >= 1")
    store.register(study)
    pending, total = pending_trials(study, store)
    summary = RunSummary(total=total, skipped=total - len(pending))
    if not pending:
        return summary
    owner = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"
    if episode_time_limit is not None and not episode_time_limit > 0:
        raise ValueError(f"episode_time_limit={episode_time_limit}: must be > 0 seconds or None")
    if verify < 0:
        raise ValueError(f"verify={verify}: must be >= 0 episodes per point")
    backend = _backend(workers, scheduler, runner, len(pending), episode_time_limit)
    bar = _progress_bar(len(pending), study.name, progress)
    sweep = _Sweep(store, backend, owner, claim_timeout, summary, bar, episode_time_limit)
    sweep.verified = _first_of_each_point(pending, verify)
    try:
        with _stops_enabled(), _Heartbeat(store.path, owner, claim_timeout / 4):
            firsts, rest = compile_first(pending)
            if len(firsts) > 1 and not isinstance(backend, SerialBackend):
                sweep.run(firsts)  # each compiled on a worker of its own
                pending = rest
            sweep.run(pending)
    except KeyboardInterrupt as stop:
        summary.interrupted = True
        summary.signal = stop.signal if isinstance(stop, Stopped) else "SIGINT"
    except BackendLost as lost:
        summary.stopped = str(lost)
    finally:
        with stops_ignored():  # a second Ctrl-C or SIGTERM does not cut the cleanup short
            backend.close()
            bar.close()
            with contextlib.suppress(StoreError):
                store.release(owner)
    return summary


def _first_of_each_point(trials: list[Trial], count: int) -> set[str]:
    """The keys of the first ``count`` trials of each point among ``trials``."""
    taken: dict[str, int] = {}
    keys = set()
    for trial in trials:
        if taken.get(trial.label, 0) < count:
            taken[trial.label] = taken.get(trial.label, 0) + 1
            keys.add(trial.key)
    return keys


def _backend(
    workers: int | None, scheduler: str | None, runner: Runner, pending: int,
    time_limit: float | None,
) -> Any:  # fmt: skip
    if scheduler:
        return DaskBackend(scheduler, runner, time_limit)
    count = min(workers or os.cpu_count() or 1, pending)
    if count == 1:
        return SerialBackend(runner, time_limit)
    return PoolBackend(count, runner, time_limit)


class _Sweep:
    """The coordinator's loop: claim, hand out, collect, store — and wait for the
    episodes another process holds, taking them over when its claims lapse."""

    def __init__(
        self, store: ResultStore, backend: Any, owner: str, claim_timeout: float,
        summary: RunSummary, bar: Any, time_limit: float | None = None,
    ) -> None:  # fmt: skip
        self.store, self.backend, self.owner = store, backend, owner
        self.time_limit = time_limit
        self.verified: set[str] = set()  # keys of the episodes to run twice
        self.claim_timeout = claim_timeout
        self.summary, self.bar = summary, bar
        self.queue: deque[Trial] = deque()
        self.waiting: dict[str, Trial] = {}  # held by another coordinator
        self.attempts: dict[str, int] = {}
        self.trials: dict[str, Trial] = {}
        self._looked = 0.0

    def run(self, pending: list[Trial]) -> None:
        self.queue.extend(pending)
        self.trials = {trial.key: trial for trial in pending}
        while self.queue or self.backend.busy() or self.waiting:
            if self.queue and self.backend.free():
                self._hand_out()
                continue
            if self.backend.busy():
                for result in self.backend.results(timeout=POLL_S):
                    self._collect(result)
            else:
                time.sleep(POLL_S)
            if self.waiting and time.monotonic() - self._looked >= POLL_S:
                self._look_at_waiting()

    def _hand_out(self) -> None:
        batch = [self.queue.popleft() for _ in range(min(self.backend.free(), len(self.queue)))]
        claimed, stored, taken = self.store.claim(
            [t.key for t in batch], self.owner, self.claim_timeout
        )
        self._done_elsewhere(stored)
        self.waiting.update({key: self.trials[key] for key in taken})
        for key in claimed:
            self.backend.submit(
                trial_payload(self.trials[key], self.time_limit, key in self.verified)
            )

    def _look_at_waiting(self) -> None:
        self._looked = time.monotonic()
        claimed, stored, _ = self.store.claim(list(self.waiting), self.owner, self.claim_timeout)
        self._done_elsewhere(stored)
        for key in [*stored, *claimed]:
            del self.waiting[key]
        self.queue.extendleft(self.trials[key] for key in claimed)  # ours now: lapsed claims

    def _done_elsewhere(self, keys: set[str]) -> None:
        self.summary.by_others += len(keys)
        self.bar.update(len(keys))

    def _collect(self, result: dict[str, Any]) -> None:
        trial = self.trials[result["key"]]
        if "lost" in result:
            tries = self.attempts.get(trial.key, 0) + bool(result.get("charge", True))
            self.attempts[trial.key] = tries
            if tries < MAX_ATTEMPTS:
                self.queue.appendleft(trial)  # run again, by the next free worker
                return
            message = f"{result['lost']} each of the {tries} times it ran"
            self.summary.failures.append(Failure(trial.label, trial.seed, message, message))
        elif "error" in result:
            message = result.get("message") or result["error"].strip().splitlines()[-1]
            self.summary.failures.append(Failure(trial.label, trial.seed, result["error"], message))
        else:
            with _stops_deferred():
                self.store.add(EpisodeRecord.from_dict(result["record"]), self.owner)
            self.summary.ran += 1
        self.bar.update(1)


class _Heartbeat:
    """A thread that keeps a coordinator's claims alive, through a connection of its own,
    while its episodes run (an episode may well outlast the claim timeout)."""

    def __init__(self, database: Path, owner: str, every: float) -> None:
        self._database, self._owner, self._every = database, owner, every
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="stigmergy-heartbeat", daemon=True)

    def __enter__(self) -> _Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def _beat(self) -> None:
        with contextlib.suppress(StoreError), ResultStore(self._database) as store:
            while not self._stop.wait(self._every):
                with contextlib.suppress(StoreError):
                    store.heartbeat(self._owner)


#: The signals that stop a sweep cleanly: its finished episodes kept, its claims
#: released, its workers ended (SIGQUIT too, which would otherwise dump core and leave
#: the claims to lapse).
STOP_SIGNALS = tuple(
    getattr(signal, name)
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT")
    if hasattr(signal, name)
)


class Stopped(KeyboardInterrupt):
    """A stop signal other than Ctrl-C arrived; ``signal`` names it."""

    def __init__(self, number: int) -> None:
        super().__init__(signal.Signals(number).name)
        self.signal = signal.Signals(number).name


def _raise_stopped(number: int, frame: Any) -> None:
    raise Stopped(number)


@contextlib.contextmanager
def _stops_enabled() -> Iterator[None]:
    """Let Ctrl-C, SIGTERM, SIGHUP and SIGQUIT stop the run (:data:`STOP_SIGNALS`), even in a
    process started with them ignored or blocked: both are inherited from the parent
    across exec, and Python then installs no KeyboardInterrupt handler, so the run would
    go on to its end (or, for SIGTERM, die without releasing its claims)."""
    block = getattr(signal, "pthread_sigmask", None)  # POSIX only
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handlers = {
        number: signal.signal(number, ctrl_c if number == signal.SIGINT else _raise_stopped)
        for number in STOP_SIGNALS
    }
    previous = block(signal.SIG_UNBLOCK, set(STOP_SIGNALS)) if block is not None else None
    try:
        yield
    finally:
        for number, handler in handlers.items():
            signal.signal(number, handler)
        if previous is not None:
            block(signal.SIG_SETMASK, previous)


@contextlib.contextmanager
def stops_ignored() -> Iterator[None]:
    """Ignore the stop signals (a stop is under way) until the block ends."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handlers = {number: signal.signal(number, signal.SIG_IGN) for number in STOP_SIGNALS}
    try:
        yield
    finally:
        for number, handler in handlers.items():
            signal.signal(number, handler)


@contextlib.contextmanager
def _stops_deferred() -> Iterator[None]:
    """Hold the stop signals back while an episode is committed, so they land after."""
    block = getattr(signal, "pthread_sigmask", None)  # POSIX only
    if block is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = block(signal.SIG_BLOCK, set(STOP_SIGNALS))
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, previous)


def _progress_bar(total: int, name: str, progress: bool | None) -> Any:
    from tqdm.auto import tqdm

    return tqdm(
        total=total, desc=name, unit="episode", disable=None if progress is None else not progress
    )
