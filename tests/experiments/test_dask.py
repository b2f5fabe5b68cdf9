"""The same study on a real Dask LocalCluster (loopback only) gives the same records as a
local run, also when a worker is killed mid-sweep."""

import os
import signal
import threading
import time

import pytest
from experiment_helpers import SLOW_SPEC, stored_count

from experiments.execute import run_study
from experiments.spec import load_study
from experiments.store import ResultStore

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
        dashboard_address=None,
    ) as local_cluster:
        yield local_cluster


def test_dask_cluster_gives_the_local_records(study, local_records, cluster, tmp_path):
    with ResultStore(tmp_path) as store:
        summary = run_study(study, store, scheduler=cluster.scheduler_address, progress=False)
        assert (summary.ran, summary.failures) == (len(study.trials()), [])
        assert store.records() == local_records


def test_a_worker_killed_mid_sweep_loses_nothing(study, local_records, cluster, tmp_path):
    killed = {}

    def kill_a_worker_part_way():
        deadline = time.monotonic() + 60
        while stored_count(tmp_path / "results.sqlite") < 4 and time.monotonic() < deadline:
            time.sleep(0.02)
        with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
            address, pid = sorted(client.run(os.getpid).items())[0]
            killed["at"] = stored_count(tmp_path / "results.sqlite")
            os.kill(pid, signal.SIGKILL)  # a worker process of the cluster this test started
            killed["pid"] = pid

    killer = threading.Thread(target=kill_a_worker_part_way)
    killer.start()
    with ResultStore(tmp_path) as store:
        summary = run_study(study, store, scheduler=cluster.scheduler_address, progress=False)
        killer.join()
        assert "pid" in killed and 4 <= killed["at"] < len(study.trials())
        assert summary.failures == []
        assert store.records() == local_records
