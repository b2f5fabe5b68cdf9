"""The same study on a real Dask LocalCluster (loopback only) gives the same records as a
local run, also when a worker is killed mid-sweep."""

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest
from experiment_helpers import GATE, SLOW_SPEC, WANDER, stored_count, within

from experiments.cli import main
from experiments.studies import backends
from experiments.studies.execute import run_study
from experiments.studies.spec import Study, load_study
from experiments.studies.store import ResultStore

GATED = "experiment_helpers:Gated"

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "resumable.toml"
    path.write_text(SLOW_SPEC, encoding="utf-8")
    return load_study(path)


@pytest.fixture(scope="module")
def local_records(study, tmp_path_factory):
    with ResultStore(tmp_path_factory.mktemp("local")) as store:
        run_study(study, store, workers=1, progress=False)
        return store.records()


@pytest.fixture
def cluster():
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",  # the HTTP server listens even without a dashboard
    ) as local_cluster:
        yield local_cluster


def test_dask_cluster_gives_the_local_records(study, local_records, cluster, tmp_path):
    with ResultStore(tmp_path) as store:
        summary = run_study(study, store, scheduler=cluster.scheduler_address, progress=False)
        assert (summary.ran, summary.failures) == (len(study.trials()), [])
        assert store.records() == local_records


def test_a_worker_killed_mid_episode_loses_nothing(study, tmp_path, monkeypatch):
    gated = Study(
        **{
            **study.__dict__,
            "points": tuple(
                replace(p, team=tuple(s | {"policy": GATED} for s in p.team)) for p in study.points
            ),
        }
    )
    with ResultStore(tmp_path / "local") as store:  # before the gate exists: never held
        run_study(gated, store, workers=1, progress=False)
        local_records = store.records()
    # The gate holds the fifth episode to start on its worker: the kill lands mid-episode.
    gate = tmp_path / "gate"
    gate.mkdir()
    (gate / "after").write_text("4")
    monkeypatch.setenv(GATE, str(gate))  # inherited by the cluster's worker processes
    killed = {}

    def kill_the_held_worker():
        deadline = time.monotonic() + 60
        while not (gate / "held").exists() or not (gate / "held").read_text():
            if time.monotonic() > deadline:
                return
            time.sleep(0.02)
        pid = int((gate / "held").read_text())
        killed["stored"] = stored_count(tmp_path / "results.sqlite")
        os.kill(pid, signal.SIGKILL)  # a worker process of the cluster this test started
        killed["pid"] = pid

    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as gated_cluster, ResultStore(tmp_path) as store:  # fmt: skip
        killer = threading.Thread(target=kill_the_held_worker)
        killer.start()
        summary = run_study(gated, store, scheduler=gated_cluster.scheduler_address,
                            progress=False)  # fmt: skip
        killer.join()
        assert "pid" in killed and killed["stored"] < len(study.trials())
        assert (summary.ran, summary.failures) == (len(study.trials()), [])
        assert store.records() == local_records


# --- faults: each ends within a stated bound, with one line, keeping what is stored -----

#: Seconds within which each faulty run below must end (the backend's timeouts are set
#: to 2 s for them; connecting to a dead address takes CONNECT_TIMEOUT_S, 5 s).
BOUND_S = 60
#: The folder of the experiments' test helpers.
HELPERS = Path(__file__).resolve().parents[1]


@pytest.fixture
def short_timeouts(monkeypatch):
    monkeypatch.setattr(backends, "NO_WORKER_TIMEOUT_S", 2.0)
    monkeypatch.setattr(backends, "SCHEDULER_GRACE_S", 2.0)


def stored_first_replicate(study, results):
    """Store the study's first replicate locally; returns how many episodes that is."""
    first = Study(**{**study.__dict__, "replicates": 1})
    with ResultStore(results) as store:
        run_study(first, store, workers=1, progress=False)
        return len(store)


def test_a_cluster_whose_workers_are_all_closed_stops_the_run(
    study, cluster, tmp_path, short_timeouts
):
    kept = stored_first_replicate(study, tmp_path)
    cluster.scale(0)
    deadline = time.monotonic() + 30
    while cluster.scheduler.workers and time.monotonic() < deadline:
        time.sleep(0.05)
    with ResultStore(tmp_path) as store:
        summary = within(BOUND_S, lambda: run_study(
            study, store, scheduler=cluster.scheduler_address, progress=False))  # fmt: skip
        assert summary.stopped.startswith(
            f"no worker left: the Dask scheduler at {cluster.scheduler_address} has had no "
            "worker for 2 s"
        )
        assert (summary.skipped, summary.ran, len(store)) == (kept, 0, kept)


def test_workers_that_cannot_import_the_project_stop_the_run(study, tmp_path, short_timeouts):
    kept = stored_first_replicate(study, tmp_path)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address="127.0.0.1:0", preload=[str(HELPERS / "dask_without_project.py")],
    ) as without_project, ResultStore(tmp_path) as store:  # fmt: skip
        summary = within(BOUND_S, lambda: run_study(
            study, store, scheduler=without_project.scheduler_address, progress=False))  # fmt: skip
        assert "install stigmergy on every worker" in summary.stopped
        assert (summary.ran, summary.failures, len(store)) == (0, [], kept)


def free_port():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_a_dead_scheduler_address_is_one_line_quickly(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SLOW_SPEC, encoding="utf-8")
    address = f"tcp://127.0.0.1:{free_port()}"
    started = time.monotonic()
    code = main(["sweep", str(spec), "--scheduler", address, "--results", str(tmp_path / "r")])
    elapsed = time.monotonic() - started
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith(
        f"stigmergy sweep: error: cannot reach the Dask scheduler at {address}"
    )
    assert elapsed < backends.CONNECT_TIMEOUT_S + 20
    assert not (tmp_path / "r").exists()  # refused before the results folder is made


@contextlib.contextmanager
def processes(tmp_path, worker_options=("--nworkers", "1")):
    """A scheduler and one worker as processes of their own (either can be killed or
    stopped): ``(address, scheduler, worker, gate)``; the worker's episodes pass the gate
    of experiment_helpers.Gated after two episodes."""
    gate = tmp_path / "gate"
    gate.mkdir()
    (gate / "after").write_text("2")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", str(port), "--dashboard-address", "127.0.0.1:0"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
         *worker_options, "--dashboard-address", "127.0.0.1:0", "--host", "127.0.0.1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=os.environ | {GATE: str(gate)},
    )  # fmt: skip
    try:
        with distributed.Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(1, timeout=30)
        yield address, scheduler, worker, gate
    finally:
        (gate / "open").touch()
        worker.send_signal(signal.SIGCONT)  # if a test stopped it
        for process in (worker, scheduler):  # processes this helper started
            process.kill()
            process.wait(timeout=30)


@pytest.fixture
def scheduler_process(tmp_path):
    """:func:`processes`: ``(address, scheduler, gate)``."""
    with processes(tmp_path) as (address, scheduler, _, gate):
        yield address, scheduler, gate


def sweep_to_the_gate(tmp_path, address, gate, stored=0, *, process=False):
    """Start ``stigmergy sweep`` of the gated spec on ``address`` in a thread (or, with
    ``process``, as a process of its own: a Popen is returned), and return
    ``(run, outcome)`` once an episode is held at the gate and ``stored`` are stored
    (``outcome["code"]`` is the exit status once the thread ends)."""
    spec = tmp_path / "spec.toml"
    spec.write_text(SLOW_SPEC.replace(WANDER, GATED), encoding="utf-8")
    # the gate counts the episodes that start: no re-runs of the reproducibility check
    argv = ["sweep", str(spec), "--scheduler", address, "--results", str(tmp_path / "r"),
            "--no-snapshot", "--verify", "0"]  # fmt: skip
    outcome = {}
    if process:
        command = "import sys; from experiments.cli import main; sys.exit(main(sys.argv[1:]))"
        run = subprocess.Popen([sys.executable, "-c", command, *argv], text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    else:
        run = threading.Thread(target=lambda: outcome.update(code=main(argv)), daemon=True)
        run.start()
    deadline = time.monotonic() + BOUND_S
    database = tmp_path / "r" / "results.sqlite"
    while not (gate / "held").exists() or (stored and stored_count(database) < stored):
        assert time.monotonic() < deadline, "the sweep never reached its gate"
        time.sleep(0.02)
    return run, outcome


def test_a_scheduler_killed_mid_sweep_is_one_line(scheduler_process, tmp_path):
    """The sweep runs as a process of its own, so that what Dask's loggers write to its
    stderr (the client's failed reconnects, their CancelledError) is seen too."""
    address, scheduler, gate = scheduler_process
    run, _ = sweep_to_the_gate(tmp_path, address, gate, stored=2, process=True)
    scheduler.kill()  # the scheduler process this test started
    _, err = run.communicate(timeout=BOUND_S)
    assert run.returncode == 1, err
    assert [line for line in err.splitlines() if line.strip()] == [
        f"stopped: lost the Dask scheduler at {address}; start it again and run again; "
        "finished episodes are stored"
    ]
    assert stored_count(tmp_path / "r" / "results.sqlite") == 2


def test_a_frozen_worker_is_taken_off_and_the_sweep_ends_in_bounded_time(
    tmp_path, capsys, short_timeouts, monkeypatch, recwarn
):
    """A worker stopped by SIGSTOP mid-episode sends no heartbeat: the sweep takes it off
    the scheduler after FROZEN_WORKER_S, and, with no other worker, ends in one line
    instead of waiting until the worker is resumed."""
    monkeypatch.setattr(backends, "FROZEN_WORKER_S", 3.0)
    # no nanny: the process to stop is the worker itself
    with processes(tmp_path, ("--no-nanny",)) as (address, _, worker, gate):
        run, outcome = sweep_to_the_gate(tmp_path, address, gate)
        worker.send_signal(signal.SIGSTOP)
        run.join(BOUND_S)
        assert not run.is_alive(), f"still waiting {BOUND_S} s after the worker froze"
        err = capsys.readouterr().err
        assert outcome["code"] == 1, err
        warned = [str(w.message) for w in recwarn]
        assert any("has sent no heartbeat for 3 s; taken off the scheduler" in w for w in warned)
        assert "stopped: no worker left" in err and "Traceback" not in err
        assert stored_count(tmp_path / "r" / "results.sqlite") == 2
