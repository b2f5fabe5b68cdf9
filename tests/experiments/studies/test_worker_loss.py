"""A local worker process killed under its episode (SIGKILL), or workers that die as they
start: the run never waits on them. A lost episode is run again by a fresh worker, or
reported failed after its second loss; with no worker able to start, the run stops with one
line. Each ends within a stated bound, and nothing stored is lost.
"""

import sys

from experiment_helpers import KillingRunner, within

from experiments.studies.execute import MAX_ATTEMPTS, run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore

#: Seconds within which each run below must end: spawning two workers and six tiny
#: episodes take a few seconds; a hang would take forever.
BOUND_S = 60


def reference(tmp_path, study):
    with ResultStore(tmp_path / "reference") as store:
        run_study(study, store, workers=1, progress=False)
        return store.records()


def test_a_worker_killed_under_its_episode_is_replaced_and_the_episode_rerun(tmp_path, tiny_table):
    study = build_study(tiny_table)
    victim = study.trials()[2].key
    runner = KillingRunner(victim, tmp_path, times=1)
    with ResultStore(tmp_path / "killed") as store:
        summary = within(BOUND_S, lambda: run_study(
            study, store, workers=2, progress=False, runner=runner))  # fmt: skip
        assert (summary.ran, summary.failures, summary.stopped) == (6, [], "")
        assert len(list(tmp_path.glob("run-*"))) == 1  # it was killed once, then re-run
        assert store.records() == reference(tmp_path, study)


def test_an_episode_that_kills_every_worker_is_reported_failed(tmp_path, tiny_table):
    study = build_study(tiny_table)
    trial = study.trials()[0]
    runner = KillingRunner(trial.key, tmp_path, times=99)
    with ResultStore(tmp_path / "killed") as store:
        summary = within(BOUND_S, lambda: run_study(
            study, store, workers=2, progress=False, runner=runner))  # fmt: skip
        assert summary.ran == 5 and len(store) == 5
        (failure,) = summary.failures
        assert (failure.label, failure.seed) == (trial.label, trial.seed)
        assert failure.message == (
            "its worker process died (killed by SIGKILL, perhaps out of memory) each of the "
            f"{MAX_ATTEMPTS} times it ran"
        )
    assert len(list(tmp_path.glob("run-*"))) == MAX_ATTEMPTS


def test_workers_that_die_as_they_start_stop_the_run_and_keep_what_is_stored(
    tmp_path, tiny_table, monkeypatch
):
    study = build_study(tiny_table)
    first = build_study(tiny_table | {"replicates": 1})
    with ResultStore(tmp_path / "out") as store:
        run_study(first, store, workers=1, progress=False)
    # A runner of a module the spawned workers cannot find: each dies unpickling it.
    (tmp_path / "parent_only.py").write_text(
        "from experiments.studies.execute import run_trial\n"
        "def runner(payload):\n    return run_trial(payload)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    import parent_only

    (tmp_path / "parent_only.py").unlink()  # gone before any worker looks for it

    with ResultStore(tmp_path / "out") as store:
        summary = within(BOUND_S, lambda: run_study(
            study, store, workers=2, progress=False, runner=parent_only.runner))  # fmt: skip
        assert summary.stopped.startswith("no worker left: 3 worker processes in a row died")
        assert "exit code 1" in summary.stopped
        assert (summary.skipped, summary.ran, summary.missing) == (2, 0, 4)
        assert len(store) == 2
    sys.modules.pop("parent_only", None)
