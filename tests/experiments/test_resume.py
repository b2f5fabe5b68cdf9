"""Killing a sweep — SIGKILL or Ctrl-C — loses no finished episode, and running it again
finishes exactly the rest."""

import os
import signal
import subprocess
import sys
import time

import pytest
from experiment_helpers import SLOW_SPEC, finished_at, stored_count

from experiments.execute import run_study
from experiments.spec import load_study
from experiments.store import ResultStore

TOTAL = 32  # episodes of SLOW_SPEC: 4 team sizes × 8 seeds


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "resumable.toml"
    path.write_text(SLOW_SPEC, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def clean_records(spec_file, tmp_path_factory):
    study = load_study(spec_file)
    with ResultStore(tmp_path_factory.mktemp("clean")) as store:
        summary = run_study(study, store, workers=2, progress=False)
        assert summary.ran == len(study.trials()) == TOTAL
        return store.records()


def sweep(spec_file, results, log):
    command = [sys.executable, "-m", "experiments.cli", "sweep", str(spec_file),
               "--results", str(results), "--workers", "2", "--no-snapshot"]  # fmt: skip
    return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def stop_part_way(process, database, sig, at_least=5, timeout=60.0):
    deadline = time.monotonic() + timeout
    while stored_count(database) < at_least:
        assert process.poll() is None, "the sweep ended before it could be stopped"
        assert time.monotonic() < deadline, "the sweep stored nothing in time"
        time.sleep(0.02)
    os.killpg(process.pid, sig)  # the sweep and its workers: a process group we started
    return process.wait(timeout=60)


def test_sigkill_then_restart_loses_nothing_and_repeats_nothing(spec_file, clean_records, tmp_path):
    database = tmp_path / "results.sqlite"
    with open(tmp_path / "first.log", "w") as log:
        returncode = stop_part_way(sweep(spec_file, tmp_path, log), database, signal.SIGKILL)
    assert returncode == -signal.SIGKILL
    before = finished_at(database)
    assert 5 <= len(before) < TOTAL, "the kill should land part-way through the sweep"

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
    database = tmp_path / "results.sqlite"
    with open(tmp_path / "log", "w") as log:
        returncode = stop_part_way(sweep(spec_file, tmp_path, log), database, signal.SIGINT)
    output = (tmp_path / "log").read_text()
    assert returncode == 130, output
    assert "interrupted: finished episodes are stored" in output
    assert "Traceback" not in output
    with ResultStore(tmp_path) as store:
        kept = store.records()
    assert len(kept) >= 5
    assert all(clean_records[key] == record for key, record in kept.items())
