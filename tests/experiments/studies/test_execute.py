import re

import pytest
from experiment_helpers import WANDER, InterruptingRunner

from experiments.analysis.tables import load
from experiments.studies.execute import pending_trials, run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore


def run(results, table, **options):
    study = build_study(table)
    with ResultStore(results) as store:
        summary = run_study(study, store, progress=False, **options)
        records = store.records(t.key for t in study.trials())
    return study, summary, records


def test_one_and_two_workers_give_the_same_records(tmp_path, tiny_table):
    study, one, serial = run(tmp_path / "one", tiny_table, workers=1)
    _, two, pooled = run(tmp_path / "two", tiny_table, workers=2)
    assert one.ran == two.ran == len(study.trials()) == 6
    assert serial == pooled
    assert set(serial) == {t.key for t in study.trials()}


def test_a_second_run_skips_what_is_stored(tmp_path, tiny_table):
    _, first, records = run(tmp_path, tiny_table, workers=1)
    _, again, records_again = run(tmp_path, tiny_table, workers=1)
    assert (again.ran, again.skipped) == (0, first.ran)
    assert records_again == records


def test_more_replicates_run_only_the_new_seeds(tmp_path, tiny_table):
    run(tmp_path, tiny_table, workers=1)
    study, summary, _ = run(tmp_path, tiny_table | {"replicates": 5}, workers=1)
    assert (summary.skipped, summary.ran) == (6, 4)
    assert len(load(tmp_path, study.study_id).episodes) == 10


def test_results_of_a_changed_configuration_are_never_mixed(tmp_path, tiny_table):
    old, _, _ = run(tmp_path, tiny_table, workers=1)
    changed = tiny_table | {"world": tiny_table["world"] | {"max_cycles": 399}}
    new, summary, _ = run(tmp_path, changed, workers=1)
    assert summary.skipped == 0  # no stored episode has the new configuration
    latest = load(tmp_path)
    assert latest.study == new
    assert set(latest.episodes["key"]) == {t.key for t in new.trials()}
    assert set(load(tmp_path, old.study_id).episodes["key"]) == {t.key for t in old.trials()}
    assert set(latest.episodes["key"]).isdisjoint(load(tmp_path, old.study_id).episodes["key"])


def test_a_failing_episode_is_reported_and_the_others_are_kept(tmp_path, tiny_table):
    table = tiny_table | {
        "variants": [{"name": "good"}, {"name": "bad", "team": "experiment_helpers:Crasher"}],
        "baseline": "good",
    }
    study, summary, records = run(tmp_path, table, workers=2)
    assert summary.ran == 6 and len(summary.failures) == 6
    assert all("this policy always fails" in failure.error for failure in summary.failures)
    assert all(failure.label.startswith("bad") for failure in summary.failures)
    assert {re.sub(r":\d+\)$", ")", f.message) for f in summary.failures} == {
        "PolicyError: policy 'crasher' of robot_0 at step 1: "
        "RuntimeError: this policy always fails (experiment_helpers.py)"
    }
    assert {r.team[0]["policy"] for r in records.values()} == {WANDER}


def test_ctrl_c_keeps_every_finished_episode(tmp_path, tiny_table):
    study = build_study(tiny_table)
    with ResultStore(tmp_path) as store:
        summary = run_study(study, store, workers=1, runner=InterruptingRunner(before=2))
        assert summary.interrupted and summary.ran == 2
        assert len(store) == 2
        pending, total = pending_trials(study, store)
        assert (len(pending), total) == (4, 6)
        rest = run_study(study, store, workers=1, progress=False)
        assert (rest.skipped, rest.ran, rest.interrupted) == (2, 4, False)


@pytest.mark.parametrize("workers", [1, 2])
def test_duplicate_configurations_run_once(tmp_path, tiny_table, workers):
    table = tiny_table | {"variants": [{"name": "a"}, {"name": "b"}], "baseline": "a"}
    study, summary, _ = run(tmp_path, table, workers=workers)
    assert len(study.trials()) == 12 and summary.total == summary.ran == 6
    assert len(load(tmp_path).episodes) == 12  # both variants see the shared episodes


def test_progress_bar_shows_on_request_and_stays_quiet_otherwise(tmp_path, tiny_table, capsys):
    run(tmp_path / "quiet", tiny_table, workers=1)  # progress=False
    assert capsys.readouterr().err == ""
    study = build_study(tiny_table)
    with ResultStore(tmp_path / "loud") as store:
        run_study(study, store, workers=1, progress=True)
    err = capsys.readouterr().err
    assert "tiny" in err and "6/6" in err and "episode" in err
    with ResultStore(tmp_path / "auto") as store:
        run_study(study, store, workers=1)  # progress=None: captured stderr is no terminal
    assert capsys.readouterr().err == ""


def test_a_pool_of_no_workers_is_refused(tmp_path, tiny_table):
    with pytest.raises(ValueError, match="workers=0"):
        run(tmp_path, tiny_table, workers=0)


def test_one_trial_of_each_set_of_policy_classes_runs_first():
    """A cold cache compiles a class once: the first trial of each set of classes goes to a
    worker of its own before the rest (memory_only is reactive's class: no second one)."""
    from types import SimpleNamespace

    from experiments.studies.execute import compile_first

    names = ["reactive", "memory_only", "stigmergic", "reactive", "no_pheromone", "random"]
    trials = [SimpleNamespace(team=({"policy": name}, {"policy": name})) for name in names]
    firsts, rest = compile_first(trials)
    assert [t.team[0]["policy"] for t in firsts] == ["reactive", "stigmergic", "random"]
    assert [t.team[0]["policy"] for t in rest] == ["memory_only", "reactive", "no_pheromone"]
