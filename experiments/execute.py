"""Running a study's missing episodes: in this process, on a local process pool, or on Dask.

Whatever the backend, each worker calls :func:`run_trial` — which calls
:func:`experiments.episode.run_episode` — and sends the record back; only this process
writes the store, one committed transaction per finished episode. Episodes already
stored are skipped, so a study interrupted by Ctrl-C, SIGKILL or a lost worker finishes
by running it again. Records do not depend on the backend, the number of workers or the
order in which episodes finish.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from experiments.episode import EpisodeRecord, run_episode
from experiments.spec import Study, Trial
from experiments.store import ResultStore

Runner = Callable[[dict[str, Any]], dict[str, Any]]


@dataclass
class RunSummary:
    """What one call of :func:`run_study` did.

    Attributes:
        total: Distinct episodes the study needs.
        skipped: Of those, already stored before this run.
        ran: Finished and stored by this run.
        failures: ``(trial label, seed, traceback)`` of each episode that raised.
        interrupted: The run was stopped by Ctrl-C (finished episodes are kept).
    """

    total: int = 0
    skipped: int = 0
    ran: int = 0
    failures: list[tuple[str, int, str]] = field(default_factory=list)
    interrupted: bool = False

    @property
    def missing(self) -> int:
        return self.total - self.skipped - self.ran


def trial_payload(trial: Trial) -> dict[str, Any]:
    """What a worker needs to run a trial: plain data, picklable and small."""
    return {
        "key": trial.key,
        "label": trial.label,
        "seed": trial.seed,
        "config": trial.config,
        "team": list(trial.team),
    }


def run_trial(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker entry point: run one episode; never raises, so one bad episode stops nothing.

    Returns:
        ``{"key", "record"}`` with the record as a dict, or ``{"key", "error"}``.
    """
    try:
        record = run_episode(payload["config"], payload["team"], payload["seed"])
        if record.key != payload["key"]:
            raise RuntimeError(
                f"the worker computed key {record.key} for {payload['key']}: "
                "it runs another version of the code"
            )
        return {"key": payload["key"], "record": record.to_dict()}
    except Exception:  # noqa: BLE001 - reported to the coordinator with its traceback
        return {"key": payload["key"], "error": traceback.format_exc()}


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

    Returns:
        A :class:`RunSummary`; Ctrl-C ends the run early with ``interrupted=True``.
    """
    if workers is not None and workers < 1:
        raise ValueError(f"workers={workers}: must be >= 1")
    store.register(study)
    pending, total = pending_trials(study, store)
    summary = RunSummary(total=total, skipped=total - len(pending))
    if not pending:
        return summary
    by_key = {trial.key: trial for trial in pending}
    payloads = [trial_payload(trial) for trial in pending]
    if scheduler:
        results = _dask_results(payloads, scheduler, runner)
    elif (workers or os.cpu_count() or 1) == 1:
        results = map(runner, payloads)
    else:
        results = _pool_results(
            payloads, min(workers or os.cpu_count() or 1, len(payloads)), runner
        )
    bar = _progress_bar(len(pending), study.name, progress)
    try:
        for result in results:
            trial = by_key[result["key"]]
            if "error" in result:
                summary.failures.append((trial.label, trial.seed, result["error"]))
            else:
                with _ctrl_c_deferred():
                    store.add(EpisodeRecord.from_dict(result["record"]))
                summary.ran += 1
            bar.update(1)
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()  # ends the backend's generator: terminates the pool, cancels Dask tasks
        bar.close()
    return summary


@contextlib.contextmanager
def _ctrl_c_deferred() -> Iterator[None]:
    """Hold Ctrl-C back while an episode is committed, so it lands after the commit."""
    block = getattr(signal, "pthread_sigmask", None)  # POSIX only
    if block is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = block(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, previous)


def _progress_bar(total: int, name: str, progress: bool | None) -> Any:
    from tqdm.auto import tqdm

    return tqdm(
        total=total, desc=name, unit="episode", disable=None if progress is None else not progress
    )


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; the coordinator alone decides what stops.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _pool_results(payloads: list[dict[str, Any]], workers: int, runner: Runner) -> Iterator[dict]:
    # A spawn context of our own: no global set_start_method, and no fork of a process
    # that may hold threads (tqdm, Dask) or an open SQLite handle.
    context = multiprocessing.get_context("spawn")
    pool = context.Pool(workers, initializer=_ignore_sigint)
    try:
        yield from pool.imap_unordered(runner, payloads, chunksize=1)
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def _dask_results(payloads: list[dict[str, Any]], address: str, runner: Runner) -> Iterator[dict]:
    try:
        from distributed import Client, as_completed
    except ImportError as error:
        raise RuntimeError("--scheduler needs Dask: pip install 'stigmergy[dask]'") from error
    client = Client(address, set_as_default=False)
    futures = []
    try:
        futures = [
            client.submit(runner, payload, key=f"stigmergy-episode-{payload['key']}")
            for payload in payloads
        ]
        for future in as_completed(futures, loop=client.loop):
            try:
                yield future.result()
            except Exception:  # noqa: BLE001 - e.g. KilledWorker after repeated worker deaths
                yield {"key": _payload_key(future.key), "error": traceback.format_exc()}
    finally:
        client.cancel(futures)
        client.close()


def _payload_key(dask_key: str) -> str:
    return dask_key.removeprefix("stigmergy-episode-")
