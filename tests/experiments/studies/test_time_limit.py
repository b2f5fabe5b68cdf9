"""An episode that runs past its time limit fails in one line, naming its policy, robot
and step, and the sweep goes on: on local workers, in this process, and when the policy
swallows the alarm (its worker is ended and replaced)."""

from __future__ import annotations

import time
import tomllib

import pytest
from experiment_helpers import TINY_WORLD, WANDER

from experiments.studies import backends
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore


def study(policy: str, extra: str = "", max_cycles: int = 500):
    world = TINY_WORLD | {"max_cycles": max_cycles}
    world = "\n".join(f"{k} = {v}" for k, v in world.items())
    text = (
        f'name = "bounded"\nreplicates = 2\nteam = "{WANDER}"\nbaseline = "good"\n{extra}'
        f"[world]\n{world}\n"
        f'[[variants]]\nname = "good"\n[[variants]]\nname = "bad"\n'
        f'team = "experiment_helpers:{policy}"\n'
    )
    return build_study(tomllib.loads(text), source="bounded.toml")


@pytest.mark.parametrize("workers", [1, 2])
def test_a_slow_policy_is_stopped_at_the_limit_and_named(tmp_path, workers):
    started = time.monotonic()
    with ResultStore(tmp_path) as store:
        summary = run_study(study("Sleeper"), store, workers=workers, progress=False,
                            episode_time_limit=3.0)  # fmt: skip
    assert time.monotonic() - started < 45
    assert summary.ran == 2 and len(summary.failures) == 2  # the good variant ran
    for failure in summary.failures:
        assert failure.message.startswith("PolicyError: policy 'sleeper' of robot_0 at step ")
        assert "EpisodeTimeLimit: the episode ran past its time limit of 3 s" in failure.message
        assert "\n" not in failure.message


def test_a_policy_that_swallows_the_alarm_loses_its_worker_not_the_sweep(tmp_path, monkeypatch):
    monkeypatch.setattr(backends, "HARD_LIMIT_GRACE", 1.0)  # read by the coordinator
    started = time.monotonic()
    with ResultStore(tmp_path) as store:
        summary = run_study(study("Stubborn"), store, workers=2, progress=False,
                            episode_time_limit=3.0)  # fmt: skip
    elapsed = time.monotonic() - started
    assert elapsed < 2 * (3.0 + 1.0) + 30, elapsed
    assert summary.ran == 2 and len(summary.failures) == 2
    assert all(
        f.message.startswith("the episode ran past its time limit of 3 s and did not stop")
        for f in summary.failures
    )


def test_without_a_limit_a_slow_episode_runs_to_its_end(tmp_path):
    with ResultStore(tmp_path) as store:
        summary = run_study(study("Sleeper", max_cycles=12), store, workers=1, progress=False)
    assert summary.ran == 4 and not summary.failures


@pytest.mark.parametrize("value", ["-1", "0", '"long"', "true", "inf"])
def test_a_bad_spec_limit_is_one_line(value):
    with pytest.raises(ValueError, match=r"bounded.toml: episode_time_limit=.*: must be a number"):
        study("Sleeper", f"episode_time_limit = {value}\n")


def test_the_spec_limit_is_kept_and_is_not_part_of_the_study(tmp_path):
    limited, plain = study("Sleeper", "episode_time_limit = 90\n"), study("Sleeper")
    assert limited.episode_time_limit == 90.0 and plain.episode_time_limit is None
    assert limited.study_id == plain.study_id


@pytest.fixture
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address="127.0.0.1:0",  # workers with nannies, which replace them
    ) as cluster:  # fmt: skip
        yield cluster


def test_on_dask_a_slow_policy_is_stopped_in_its_thread_and_named(tmp_path, dask_cluster):
    """A Dask worker runs episodes on threads, where no alarm rings: the limit lands in
    the episode's Python code all the same."""
    started = time.monotonic()
    with ResultStore(tmp_path) as store:
        summary = run_study(study("Sleeper"), store, scheduler=dask_cluster.scheduler_address,
                            progress=False, episode_time_limit=3.0)  # fmt: skip
    assert time.monotonic() - started < 60
    assert summary.ran == 2 and len(summary.failures) == 2
    for failure in summary.failures:
        assert failure.message.startswith("PolicyError: policy 'sleeper' of robot_0 at step ")
        assert "EpisodeTimeLimit: the episode ran past its time limit of 3 s" in failure.message


def test_on_dask_an_episode_that_will_not_stop_ends_its_worker_not_the_sweep(
    tmp_path, dask_cluster, monkeypatch
):
    monkeypatch.setattr(backends, "HARD_LIMIT_GRACE", 1.0)  # sent with each episode
    started = time.monotonic()
    with ResultStore(tmp_path) as store:
        summary = run_study(study("Stubborn"), store, scheduler=dask_cluster.scheduler_address,
                            progress=False, episode_time_limit=3.0)  # fmt: skip
        assert len(store) == 2  # the good variant's episodes
    assert time.monotonic() - started < 90
    assert summary.ran == 2 and len(summary.failures) == 2, summary.failures
    for failure in summary.failures:
        assert failure.message.startswith(
            "the episode ran past its time limit of 3 s and did not stop"
        ), failure.message
        assert failure.message.endswith("its Dask worker ended itself (a nanny starts a new one)")


def test_in_this_process_an_episode_that_will_not_stop_is_failed_and_left_behind(
    tmp_path, monkeypatch
):
    """workers=1: the episode runs on a thread of its own, so the coordinator fails it at
    the limit even though nothing can stop it; the sweep goes on."""
    monkeypatch.setattr(backends, "HARD_LIMIT_GRACE", 1.0)
    started = time.monotonic()
    with ResultStore(tmp_path) as store:
        summary = run_study(study("Stubborn"), store, workers=1, progress=False,
                            episode_time_limit=2.0)  # fmt: skip
        assert len(store) == 2  # the good variant's episodes
    assert time.monotonic() - started < 2 * (2.0 + 1.0) + 30
    assert summary.ran == 2 and len(summary.failures) == 2
    assert all(
        f.message.startswith("the episode ran past its time limit of 2 s and did not stop")
        and "runs on in this process (--workers 1)" in f.message
        for f in summary.failures
    )
