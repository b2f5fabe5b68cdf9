"""Two sweeps of one study into one folder compute each episode once: an episode is claimed
in the store before it runs, another coordinator's live claims are waited for, and the
claims of one that stopped beating lapse, when their episodes are run here. The counts
say who ran what."""

import os
import re
import socket
import subprocess
import sys
import time

from experiment_helpers import EPISODE_LOG, SLOW_SPEC, WANDER

from experiments.episodes.episode import run_episode
from experiments.studies.execute import run_study, run_trial
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore


class OtherFinishesFirst:
    """A runner that, before its first episode, lets another coordinator finish the
    episodes it holds (as a second process would, meanwhile)."""

    def __init__(self, other, trials):
        self.other, self.trials, self.calls = other, trials, []

    def __call__(self, payload):
        if not self.calls:
            for trial in self.trials:
                self.other.add(run_episode(trial.config, trial.team, trial.seed), "other")
        self.calls.append(payload["key"])
        return run_trial(payload)


def test_episodes_another_coordinator_holds_are_waited_for_not_run(tmp_path, tiny_table):
    study = build_study(tiny_table)
    held = study.trials()[:2]
    with ResultStore(tmp_path) as store, ResultStore(tmp_path) as other:
        store.register(study)
        assert other.claim([t.key for t in held], "other", 60)[0] == [t.key for t in held]
        runner = OtherFinishesFirst(other, held)
        summary = run_study(study, store, workers=1, progress=False, runner=runner)
        assert (summary.ran, summary.by_others, summary.skipped, summary.missing) == (4, 2, 0, 0)
        assert set(runner.calls).isdisjoint(t.key for t in held)
        assert len(store) == 6


def test_a_lapsed_claim_of_a_stopped_coordinator_is_run_here(tmp_path, tiny_table):
    study = build_study(tiny_table)
    held = [t.key for t in study.trials()[:3]]
    with ResultStore(tmp_path) as store, ResultStore(tmp_path) as killed:
        store.register(study)
        killed.claim(held, "killed", 60)  # and it never beats again
        started = time.monotonic()
        summary = run_study(study, store, workers=1, progress=False, claim_timeout=1.0)
        assert time.monotonic() - started < 30
        assert (summary.ran, summary.by_others, summary.missing) == (6, 0, 0)
        assert store.stored_keys() >= set(held)


def test_a_long_dead_claim_is_taken_over_at_once(tmp_path, tiny_table):
    study = build_study(tiny_table)
    with ResultStore(tmp_path) as store:
        store.register(study)
        store.claim([t.key for t in study.trials()], "killed", 60)
        store._db.execute("UPDATE claims SET heartbeat = heartbeat - 3600")  # an hour ago
        summary = run_study(study, store, workers=1, progress=False)
        assert (summary.ran, summary.by_others) == (6, 0)
        claims = store._db.execute("SELECT COUNT(*) FROM claims").fetchone()[0]
        assert claims == 0  # finished episodes drop their claims


def test_the_claims_of_a_killed_coordinator_on_this_host_lapse_at_once(tmp_path, tiny_table):
    study = build_study(tiny_table)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # its pid now names no process
    with ResultStore(tmp_path) as store:
        store.register(study)
        store.claim([t.key for t in study.trials()], f"{socket.gethostname()}:{gone.pid}:x", 60)
        started = time.monotonic()
        summary = run_study(study, store, workers=1, progress=False)
        assert (summary.ran, summary.by_others) == (6, 0)
        assert time.monotonic() - started < 30  # not the 60 s of the claim timeout


COUNTS = re.compile(
    r"(\d+) run, (\d+) already stored, (?:(\d+) run by another process, )?0 failed, 0 missing"
)


def test_two_processes_sweeping_one_study_compute_each_episode_once(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SLOW_SPEC.replace(WANDER, "experiment_helpers:Counted"), encoding="utf-8")
    log = tmp_path / "episodes.log"
    # every start of an episode counts here: no re-runs of the reproducibility check
    command = [sys.executable, "-m", "experiments.cli", "sweep", str(spec), "--results",
               str(tmp_path / "out"), "--workers", "1", "--no-snapshot",
               "--verify", "0"]  # fmt: skip
    env = os.environ | {EPISODE_LOG: str(log)}
    sweeps = [
        subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
        for _ in range(2)
    ]
    outputs = [process.communicate(timeout=240)[0].decode() for process in sweeps]
    assert [process.returncode for process in sweeps] == [0, 0], outputs
    total = 32
    assert len(log.read_text().splitlines()) == total  # every episode computed once
    counts = []
    for output in outputs:
        ran, stored, others = COUNTS.search(output).groups()
        counts.append((int(ran), int(stored), int(others or 0)))
    assert sum(ran for ran, _, _ in counts) == total
    assert all(sum(count) == total for count in counts)  # true counts, each adding up
    with ResultStore(tmp_path / "out") as store:
        assert len(store) == total
