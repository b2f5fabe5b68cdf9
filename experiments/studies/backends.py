"""Where episodes run: in this process, on local worker processes, or on Dask.

A backend takes trial payloads (:func:`experiments.studies.execute.trial_payload`) with
:meth:`submit` while :meth:`free` says it has room, and hands back what finished with
:meth:`results`, waiting at most a given time so that the coordinator stays in charge:
a result is ``{"key", "record"}``, ``{"key", "error", "message"}`` for an episode that
raised, or ``{"key", "lost", "charge"}`` for one whose worker died under it (``charge``
is false when the worker died before it could start anything, so the episode is not to
blame). A backend that cannot go on at all — no worker left, the scheduler gone,
workers that cannot import the project — raises :class:`BackendLost`, whose message is
the one line to show.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import queue
import signal
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

Runner = Callable[[dict[str, Any]], dict[str, Any]]

#: Worker processes in a row that may die before they start; then the pool gives up.
STARTUP_DEATHS = 3
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT_S = 5.0
#: Seconds a Dask cluster may have no worker (or the client no scheduler) before the run
#: stops; long enough for a worker to be restarted.
NO_WORKER_TIMEOUT_S = 30.0
#: Seconds without a heartbeat after which a Dask worker counts as frozen (stopped by
#: SIGSTOP, a suspended machine): the run takes it off the scheduler, whose own limit
#: (``worker-ttl``) is minutes, so that its episodes run elsewhere.
FROZEN_WORKER_S = 60.0
SCHEDULER_GRACE_S = 10.0


class BackendLost(Exception):
    """The backend cannot run anything more; the message says why, in one line."""


class SerialBackend:
    """Each episode in this process, one at a time (``workers=1``), on a thread of its
    own, so that the coordinator's thread stays free to answer a stop signal and to keep
    the time limit while the episode runs (a thread stuck in compiled code answers
    neither).

    An episode that runs :data:`HARD_LIMIT_GRACE` past ``time_limit`` is failed with one
    line and left behind: a thread cannot be stopped, so it runs on, on a daemon thread,
    until the process ends (local workers end theirs). What the runner itself raises
    that is not an Exception (the KeyboardInterrupt of a test's runner) is raised again
    in the coordinator's thread.
    """

    def __init__(self, runner: Runner, time_limit: float | None = None) -> None:
        self._runner = runner
        self._time_limit = time_limit
        self._done: queue.Queue[tuple[int, Any]] = queue.Queue()
        self._running: tuple[int, str, float] | None = None  # (ticket, key, started)
        self._ticket = 0

    def free(self) -> int:
        return 0 if self._running else 1

    def busy(self) -> int:
        return 1 if self._running else 0

    def submit(self, payload: dict[str, Any]) -> None:
        self._ticket += 1
        ticket = self._ticket

        def run() -> None:
            try:
                outcome: Any = self._runner(payload)
            except BaseException as error:  # noqa: BLE001 - handed to the coordinator
                outcome = error
            self._done.put((ticket, outcome))

        self._running = (ticket, payload["key"], time.monotonic())
        threading.Thread(target=run, daemon=True, name="stigmergy-episode").start()

    def results(self, timeout: float) -> list[dict[str, Any]]:
        deadline = time.monotonic() + timeout
        while self._running is not None:
            ticket, key, started = self._running
            try:
                done, outcome = self._done.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                limit = self._time_limit
                if limit is not None and time.monotonic() - started > limit + HARD_LIMIT_GRACE:
                    self._running = None
                    message = OVERDUE.format(
                        limit=limit, worker="it runs on in this process (--workers 1) until "
                        "the sweep ends: with local workers it is ended at once",
                    )  # fmt: skip
                    return [{"key": key, "error": message, "message": message}]
                return []
            if done != ticket:
                continue  # an episode left behind at its limit, which ended after all
            self._running = None
            if isinstance(outcome, BaseException):
                if isinstance(outcome, Exception):
                    message = _first_line(outcome)
                    trace = "".join(traceback.format_exception(outcome))
                    return [{"key": key, "error": trace, "message": message}]
                raise outcome
            return [outcome]
        return []

    def close(self) -> None:
        self._running = None


#: Seconds past the time limit after which a worker whose episode did not stop is ended.
HARD_LIMIT_GRACE = 5.0
#: How an episode that did not stop at its limit is failed (``{limit}``, ``{worker}``).
OVERDUE = ("the episode ran past its time limit of {limit:g} s and did not stop (compiled "
           "code that never returns, or a policy that caught the alarm); {worker}")  # fmt: skip


@dataclass
class _Worker:
    process: Any  # multiprocessing.Process of the spawn context
    connection: Connection
    key: str | None = None  # the episode it runs
    ready: bool = False  # it has started and said so
    since: float = 0.0  # time.monotonic() when its episode started (handed out, or ready)


class PoolBackend:
    """Worker processes of our own, one pipe each, watched through their sentinels.

    A worker killed under its episode (SIGKILL, out of memory) is noticed at once: its
    episode comes back as lost and a new worker takes its place.

    A worker whose episode runs :data:`HARD_LIMIT_GRACE` past ``time_limit`` (its own
    alarm did not stop it: compiled code that never returns, a policy that swallows the
    alarm) is ended and replaced, and its episode fails with one line.

    Args:
        workers: Worker processes.
        runner: Picklable function run per payload.
        time_limit: Seconds an episode may run, or None.
    """

    def __init__(self, workers: int, runner: Runner, time_limit: float | None = None) -> None:
        self._time_limit = time_limit
        # A spawn context of our own: no global set_start_method, and no fork of a
        # process that may hold threads (tqdm, Dask) or an open SQLite handle.
        self._context = multiprocessing.get_context("spawn")
        self._runner = runner
        self._startup_deaths = 0
        self._workers = [self._start() for _ in range(workers)]

    def _start(self) -> _Worker:
        mine, theirs = self._context.Pipe()
        process = self._context.Process(
            target=_serve, args=(theirs, self._runner), daemon=True, name="stigmergy-worker"
        )
        process.start()
        theirs.close()
        return _Worker(process, mine)

    def free(self) -> int:
        return sum(worker.key is None for worker in self._workers)

    def busy(self) -> int:
        return len(self._workers) - self.free()

    def submit(self, payload: dict[str, Any]) -> None:
        index = next(i for i, worker in enumerate(self._workers) if worker.key is None)
        worker = self._workers[index]
        try:
            worker.connection.send(payload)
        except OSError:  # it died idle; a new one takes the episode
            self._replace(index)
            worker = self._workers[index]
            worker.connection.send(payload)
        worker.key, worker.since = payload["key"], time.monotonic()

    def results(self, timeout: float) -> list[dict[str, Any]]:
        busy = [w for w in self._workers if w.key is not None]
        waitables = [w.connection for w in busy] + [w.process.sentinel for w in busy]
        wait(waitables, timeout)
        finished = []
        for index, worker in enumerate(self._workers):
            if worker.key is None:
                continue
            message = self._receive(worker)
            if message is not None:
                finished.append(message)
                worker.key = None
            elif not worker.process.is_alive():
                finished.append(self._lost(index))
            elif self._overdue(worker):
                finished.append(self._stop_overdue(index))
        return finished

    def _overdue(self, worker: _Worker) -> bool:
        if self._time_limit is None or not worker.ready:  # a worker still starting up
            return False
        return time.monotonic() - worker.since > self._time_limit + HARD_LIMIT_GRACE

    def _stop_overdue(self, index: int) -> dict[str, Any]:
        worker = self._workers[index]
        worker.process.kill()
        worker.process.join()
        message = OVERDUE.format(limit=self._time_limit,
                                 worker="its worker was ended and replaced")  # fmt: skip
        result = {"key": worker.key, "error": message, "message": message}
        self._replace(index)
        return result

    def _receive(self, worker: _Worker) -> dict[str, Any] | None:
        """The worker's result, if it sent one (its 'ready' note is read on the way)."""
        with contextlib.suppress(EOFError, OSError):
            while worker.connection.poll():
                message = worker.connection.recv()
                if "ready" in message:
                    worker.ready = True
                    worker.since = time.monotonic()  # its episode's clock starts now
                    self._startup_deaths = 0
                    continue
                return message
        return None

    def _lost(self, index: int) -> dict[str, Any]:
        worker = self._workers[index]
        worker.process.join()
        reason = f"its worker process died ({exit_reason(worker.process.exitcode)})"
        lost = {"key": worker.key, "lost": reason, "charge": worker.ready}
        if not worker.ready:
            self._startup_deaths += 1
            if self._startup_deaths >= STARTUP_DEATHS:
                raise BackendLost(
                    f"no worker left: {self._startup_deaths} worker processes in a row died "
                    f"as they started ({exit_reason(worker.process.exitcode)}); is the project "
                    "importable (pip install -e .)?"
                )
        self._replace(index)
        return lost

    def _replace(self, index: int) -> None:
        self._workers[index].connection.close()
        self._workers[index] = self._start()

    def close(self) -> None:
        for worker in self._workers:
            with contextlib.suppress(OSError):
                if worker.key is None:
                    worker.connection.send(None)  # an idle worker leaves by itself
        deadline = time.monotonic() + 2.0
        for worker in self._workers:
            if worker.key is not None:
                worker.process.terminate()  # a running episode is dropped, not waited on
            worker.process.join(max(deadline - time.monotonic(), 0.0))
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join()
            worker.connection.close()


def _serve(connection: Connection, runner: Runner) -> None:
    """A pool worker: run each payload it is sent until told to stop (``None``)."""
    # Ctrl-C and Ctrl-\ reach the whole process group; the coordinator alone decides
    # what stops (and ends its workers itself).
    for name in ("SIGINT", "SIGQUIT"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    connection.send({"ready": True})
    while True:
        try:
            payload = connection.recv()
        except EOFError:  # the coordinator is gone
            return
        if payload is None:
            return
        try:
            result = runner(payload)
        except BaseException as error:  # noqa: BLE001 - reported like any failed episode
            # (no Ctrl-C reaches a worker: a KeyboardInterrupt or SystemExit is the code's)
            result = {
                "key": payload["key"],
                "error": traceback.format_exc(),
                "message": _first_line(error),
            }
        connection.send(result)


def exit_reason(code: int | None) -> str:
    """A process's exit code in words: ``"killed by SIGKILL"``, ``"exit code 1"``."""
    if code is not None and code < 0:
        with contextlib.suppress(ValueError):
            name = signal.Signals(-code).name
            hint = ", perhaps out of memory" if name == "SIGKILL" else ""
            return f"killed by {name}{hint}"
    return f"exit code {code}"


class DaskBackend:
    """Episodes as tasks of a Dask distributed scheduler.

    Dask re-runs a task whose worker died (and fails it with ``KilledWorker`` after
    repeated deaths). This backend adds what Dask leaves to its client: it stops, with
    one line, when the scheduler cannot be reached or is lost, when no worker is left
    for :data:`NO_WORKER_TIMEOUT_S`, and when workers cannot import the project.
    """

    def __init__(self, address: str, runner: Runner, time_limit: float | None = None) -> None:
        try:
            from distributed import Client
        except ImportError as error:
            raise BackendLost("--scheduler needs Dask: pip install 'stigmergy[dask]'") from error
        self.address = address
        self._runner = runner
        self._time_limit = time_limit
        self._given_up_seen = 0  # events of TIME_LIMIT_TOPIC already read
        self._futures: dict[str, Any] = {}  # Dask key → future
        self._done: queue.Queue[Any] = queue.Queue()  # futures as they finish
        self._quiet = contextlib.ExitStack()
        self._quiet.enter_context(_quiet_dask())
        try:
            _check_address(address)  # a client that fails to parse it fails again as it is freed
            self._client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as error:
            self._quiet.close()
            raise BackendLost(
                f"cannot reach the Dask scheduler at {address} within {CONNECT_TIMEOUT_S:g} s "
                f"({_first_line(error)}): is it running, and is the address right?"
            ) from None
        self._down_since: float | None = None
        self._warned: set[str] = set()

    def free(self) -> int:
        return 1 << 30  # the scheduler queues; claims are held by the heartbeat

    def busy(self) -> int:
        return len(self._futures)

    def submit(self, payload: dict[str, Any]) -> None:
        key = f"stigmergy-episode-{payload['key']}"
        if self._time_limit is None:
            future = self._client.submit(self._runner, payload, key=key, pure=False)
        else:
            future = self._client.submit(
                run_bounded, self._runner, payload, self._time_limit, HARD_LIMIT_GRACE,
                key=key, pure=False,
            )  # fmt: skip
        self._futures[key] = future
        future.add_done_callback(self._done.put)  # called in the client's thread

    def results(self, timeout: float) -> list[dict[str, Any]]:
        done = []
        with contextlib.suppress(queue.Empty):
            done.append(self._done.get(timeout=timeout))
            while True:
                done.append(self._done.get_nowait())
        finished = [self._outcome(f) for f in done if self._futures.pop(f.key, None) is not None]
        self._check_alive()
        return finished + self._given_up()

    def _given_up(self) -> list[dict[str, Any]]:
        """The episodes whose workers reported them past the hard time limit (see
        :func:`run_bounded`), failed and cancelled so that Dask does not run them again."""
        if self._time_limit is None or not self._futures:
            return []
        try:
            events = self._client.sync(
                self._client.scheduler.events, topic=TIME_LIMIT_TOPIC,
                callback_timeout=CONNECT_TIMEOUT_S,
            )  # fmt: skip
        except Exception:  # noqa: BLE001 - asked again on the next call
            return []
        fresh, self._given_up_seen = list(events)[self._given_up_seen :], len(events)
        failed = []
        for _, event in fresh:
            future = self._futures.pop(f"stigmergy-episode-{event['key']}", None)
            if future is not None:
                with contextlib.suppress(Exception):
                    self._client.cancel([future])
                failed.append(
                    {"key": event["key"], "error": event["message"], "message": event["message"]}
                )
        return failed

    def _outcome(self, future: Any) -> dict[str, Any]:
        from distributed import KilledWorker

        key = str(future.key).removeprefix("stigmergy-episode-")
        if future.status == "finished":
            return future.result()
        if future.status != "error":  # cancelled: the scheduler forgot it
            raise BackendLost(self._lost_scheduler())
        error = future.exception()
        if isinstance(error, ImportError):
            raise BackendLost(
                f"the Dask workers at {self.address} cannot import the project "
                f"({type(error).__name__}: {error}): install stigmergy on every worker"
            )
        if isinstance(error, KilledWorker):
            message = "its Dask workers died each time they ran it (KilledWorker)"
        else:
            message = f"{type(error).__name__}: {error}"
        trace = "".join(traceback.format_exception(error))
        return {"key": key, "error": trace, "message": message}

    def _check_alive(self) -> None:
        now = time.monotonic()
        if self._client.status != "running":
            if self._down_since is None:
                self._down_since = now
            if now - self._down_since > SCHEDULER_GRACE_S:
                raise BackendLost(self._lost_scheduler())
            return
        try:
            identity = self._client.sync(
                self._client.scheduler.identity, n_workers=-1, callback_timeout=CONNECT_TIMEOUT_S
            )
            workers = identity.get("workers", {})
        except Exception:  # noqa: BLE001 - an unanswered query counts as no worker
            workers = {}
        workers = self._without_frozen(workers)
        if workers:
            self._down_since = None
            return
        if self._down_since is None:
            self._down_since = now
        if now - self._down_since > NO_WORKER_TIMEOUT_S:
            raise BackendLost(
                f"no worker left: the Dask scheduler at {self.address} has had no worker for "
                f"{NO_WORKER_TIMEOUT_S:g} s (a worker that cannot import the project leaves as "
                "it is handed an episode: install stigmergy on every worker); run again then"
            )

    def _without_frozen(self, workers: dict[str, Any]) -> dict[str, Any]:
        """``workers`` but those silent for :data:`FROZEN_WORKER_S`, which are taken off
        the scheduler (their episodes go back to its queue), with one warning each."""
        now = time.time()  # the scheduler's clock: last_seen is its time.time()
        frozen = [address for address, info in workers.items()
                  if now - info.get("last_seen", now) > FROZEN_WORKER_S]  # fmt: skip
        for address in frozen:
            with contextlib.suppress(Exception):
                self._client.run_on_scheduler(_remove_worker, address=address)
                if address not in self._warned:
                    self._warned.add(address)
                    warnings.warn(
                        f"the Dask worker {address} has sent no heartbeat for "
                        f"{FROZEN_WORKER_S:g} s; taken off the scheduler, its episodes run "
                        "elsewhere",
                        stacklevel=2,
                    )
        return {address: info for address, info in workers.items() if address not in frozen}

    def _lost_scheduler(self) -> str:
        return f"lost the Dask scheduler at {self.address}; start it again and run again"

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._client.cancel(list(self._futures.values()))
        with contextlib.suppress(Exception):
            self._client.close(timeout=5)
        self._quiet.close()


#: The Dask event topic on which a worker reports an episode it gave up on.
TIME_LIMIT_TOPIC = "stigmergy-time-limit"
#: Seconds a Dask worker waits between reporting an episode it gave up on and ending
#: itself: time for the coordinator to cancel the episode, which Dask would otherwise
#: run again on another worker.
GIVE_UP_DELAY_S = 3.0


def run_bounded(runner: Runner, payload: dict[str, Any], limit: float, grace: float) -> Any:
    """Run on a Dask worker: ``runner(payload)``, whose own limit raises in its Python
    code; if it has not returned ``grace`` seconds after ``limit`` (stuck in compiled code,
    or it caught the exception), the worker reports the episode and ends its process,
    the only way to stop a thread; a nanny starts a new one."""
    from distributed import get_worker

    worker = get_worker()
    timer = threading.Timer(limit + grace, _give_up, args=(worker, payload["key"], limit))
    timer.daemon = True
    timer.start()
    try:
        return runner(payload)
    finally:
        timer.cancel()


def _give_up(worker: Any, key: str, limit: float) -> None:
    message = OVERDUE.format(
        limit=limit, worker="its Dask worker ended itself (a nanny starts a new one)"
    )
    with contextlib.suppress(Exception):
        worker.log_event(TIME_LIMIT_TOPIC, {"key": key, "message": message})
    time.sleep(GIVE_UP_DELAY_S)
    os._exit(70)


async def _remove_worker(dask_scheduler: Any, address: str) -> None:
    """Run on the scheduler: forget a frozen worker, as its ``worker-ttl`` would."""
    await dask_scheduler.remove_worker(address=address, stimulus_id="stigmergy-frozen-worker")


def _check_address(address: str) -> None:
    """Raise ValueError (Dask's own message) unless ``address`` reads as an address with
    a port (``tcp://host:8786``, ``host:8786``)."""
    from distributed.comm.addressing import parse_address, parse_host_port

    scheme, location = parse_address(address)
    if scheme in ("tcp", "tls", "ws", "wss"):
        parse_host_port(location)


def check_scheduler(address: str) -> None:
    """Raise :class:`BackendLost` in one line unless a Dask scheduler answers at
    ``address`` within :data:`CONNECT_TIMEOUT_S`; called before anything is created."""
    DaskBackend(address, runner=None).close()  # type: ignore[arg-type]


@contextlib.contextmanager
def _quiet_dask() -> Iterator[None]:
    """Silence Dask's logging of connection failures: the run reports them in one line."""
    prefixes = ("distributed", "tornado", "asyncio")
    # Dask's logging config gives some of its loggers levels of their own
    # ("distributed.client": warning), which the parent's level does not override.
    names = [name for name in logging.root.manager.loggerDict
             if name.split(".")[0] in prefixes]  # fmt: skip
    loggers = [logging.getLogger(name) for name in {*prefixes, *names}]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__
