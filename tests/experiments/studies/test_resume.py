"""Killing a sweep — SIGKILL, Ctrl-C, SIGTERM, SIGHUP or SIGQUIT — loses no finished episode, and
running it again finishes exactly the rest; the stop signals end it with one line, its
claims released and no worker left behind.

The kill lands at a known point, whatever the machine's speed: the study's policy is
experiment_helpers.Gated, whose gate holds one episode back once all others have started,
so that at the kill exactly TOTAL - 1 episodes are stored and one is running.
"""

import contextlib
import os
import signal
import subprocess
import sys
import time

import pytest
from experiment_helpers import GATE, SLOW_SPEC, WANDER, finished_at, stored_count

from experiments.studies.execute import run_study
from experiments.studies.spec import load_study
from experiments.studies.store import ResultStore

TOTAL = 32  # episodes of SLOW_SPEC: 4 team sizes × 8 seeds


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "resumable.toml"
    path.write_text(SLOW_SPEC.replace(WANDER, "experiment_helpers:Gated"), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def clean_records(spec_file, tmp_path_factory):
    study = load_study(spec_file)
    with ResultStore(tmp_path_factory.mktemp("clean")) as store:
        summary = run_study(study, store, workers=2, progress=False)
        assert summary.ran == len(study.trials()) == TOTAL
        return store.records()


def _ignore_ctrl_c():
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell does for a background job


def sweep(spec_file, results, log, gate=None, inherit_ignored_ctrl_c=False):
    # every start of an episode counts here: no re-runs of the reproducibility check
    command = [sys.executable, "-m", "experiments.cli", "sweep", str(spec_file),
               "--results", str(results), "--workers", "2", "--no-snapshot",
               "--verify", "0"]  # fmt: skip
    env = os.environ | ({GATE: str(gate)} if gate else {})
    return subprocess.Popen(
        command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, env=env,
        preexec_fn=_ignore_ctrl_c if inherit_ignored_ctrl_c else None,
    )  # fmt: skip


def stop_at_the_gate(
    spec_file, results, log, sig, timeout=120.0, group=True, twice=False, **options
):
    """Run the sweep until TOTAL - 1 episodes are stored and the last is held at the
    gate, then send ``sig`` to the sweep and its workers (to the sweep alone unless
    ``group``; ``twice``: again at once, as an impatient user does); returns the exit
    status, once no process of the sweep is left."""
    gate = results / "gate"
    gate.mkdir()
    (gate / "after").write_text(str(TOTAL - 2))  # the (TOTAL-1)-th to start is held
    process = sweep(spec_file, results, log, gate, **options)
    deadline = time.monotonic() + timeout
    while not (gate / "held").exists() or stored_count(results / "results.sqlite") < TOTAL - 1:
        assert process.poll() is None, "the sweep ended before it reached the gate"
        assert time.monotonic() < deadline, "the sweep did not reach the gate in time"
        time.sleep(0.02)
    if group:
        os.killpg(process.pid, sig)  # the sweep and its workers: a process group we started
    else:
        os.kill(process.pid, sig)  # as `kill PID` does
    if twice:
        time.sleep(0.2)  # the first is being handled: workers ending, claims released
        with contextlib.suppress(ProcessLookupError):
            os.kill(process.pid, sig)
    try:
        returncode = process.wait(timeout=60)
        if sig != signal.SIGKILL:
            deadline = time.monotonic() + 10
            while _group_alive(process.pid):
                assert time.monotonic() < deadline, "a worker of the sweep was left behind"
                time.sleep(0.05)
        return returncode
    finally:
        (gate / "open").touch()  # a worker that outlived the kill goes on, and ends


def _group_alive(group: int) -> bool:
    try:
        os.killpg(group, 0)
    except ProcessLookupError:
        return False
    return True


def claims_left(results) -> int:
    import sqlite3

    with sqlite3.connect(results / "results.sqlite") as connection:
        return connection.execute("SELECT COUNT(*) FROM claims").fetchone()[0]


def test_sigkill_then_restart_loses_nothing_and_repeats_nothing(spec_file, clean_records, tmp_path):
    database = tmp_path / "results.sqlite"
    with open(tmp_path / "first.log", "w") as log:
        returncode = stop_at_the_gate(spec_file, tmp_path, log, signal.SIGKILL)
    assert returncode == -signal.SIGKILL
    before = finished_at(database)
    assert len(before) == TOTAL - 1  # the held episode, and only it, is missing

    with open(tmp_path / "second.log", "w") as log:
        assert sweep(spec_file, tmp_path, log).wait(timeout=120) == 0
    output = (tmp_path / "second.log").read_text()
    assert f"{TOTAL - len(before)} run, {len(before)} already stored, 0 failed, 0 missing" in output
    assert "episode/s" not in output and "\r" not in output  # no progress bar off a terminal

    after = finished_at(database)
    assert {key: after[key] for key in before} == before  # nothing finished was run again
    with ResultStore(tmp_path) as store:
        assert store.records() == clean_records


def test_ctrl_c_stops_cleanly_and_keeps_finished_episodes(spec_file, clean_records, tmp_path):
    with open(tmp_path / "log", "w") as log:
        returncode = stop_at_the_gate(spec_file, tmp_path, log, signal.SIGINT)
    output = (tmp_path / "log").read_text()
    assert returncode == 130, output
    stopped = f"stopped by SIGINT: {TOTAL - 1} stored, 1 left; run the same command to resume"
    assert stopped in output
    assert "Traceback" not in output
    assert f"{TOTAL - 1} run, 0 already stored, 0 failed, 1 missing" in output
    with ResultStore(tmp_path) as store:
        kept = store.records()
    assert len(kept) == TOTAL - 1
    assert all(clean_records[key] == record for key, record in kept.items())


def test_ctrl_c_stops_a_sweep_started_with_ctrl_c_ignored(spec_file, clean_records, tmp_path):
    """A parent's SIG_IGN (or blocked mask) survives exec; the sweep re-enables Ctrl-C."""
    with open(tmp_path / "log", "w") as log:
        returncode = stop_at_the_gate(
            spec_file, tmp_path, log, signal.SIGINT, inherit_ignored_ctrl_c=True
        )
    output = (tmp_path / "log").read_text()
    assert returncode == 130, output
    assert "stopped by SIGINT: " in output


@pytest.mark.parametrize(
    ("sig", "group", "twice"),
    [(signal.SIGTERM, False, False), (signal.SIGHUP, False, False),
     (signal.SIGQUIT, False, False), (signal.SIGQUIT, True, False),
     (signal.SIGTERM, False, True)],  # fmt: skip
)
def test_sigterm_sighup_or_sigquit_stops_cleanly_releases_claims_and_ends_the_workers(
    spec_file, clean_records, tmp_path, sig, group, twice
):
    """Sent to the sweep alone, as ``kill`` and a closed terminal do, the sweep ends its
    workers (one held mid-episode) itself; Ctrl-\\ at a terminal sends SIGQUIT to the
    whole group, and the workers leave it to the sweep."""
    with open(tmp_path / "log", "w") as log:
        returncode = stop_at_the_gate(spec_file, tmp_path, log, sig, group=group, twice=twice)
    output = (tmp_path / "log").read_text()
    assert returncode == 128 + sig, output
    name = signal.Signals(sig).name
    stopped = f"stopped by {name}: {TOTAL - 1} stored, 1 left; run the same command to resume"
    assert stopped in output
    assert "Traceback" not in output
    assert claims_left(tmp_path) == 0
    with ResultStore(tmp_path) as store:
        kept = store.records()
    assert len(kept) == TOTAL - 1  # resuming from here: as after Ctrl-C, tested above
    assert all(clean_records[key] == record for key, record in kept.items())
