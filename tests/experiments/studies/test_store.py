import json
import sqlite3

import pytest
from experiment_helpers import TINY_WORLD, WANDER, tiny_study_table

from experiments.episodes.episode import EpisodeRecord, run_episode
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore


@pytest.fixture(scope="module")
def records():
    return [run_episode(TINY_WORLD | {"n_robots": 2}, WANDER, seed) for seed in range(4)]


def test_added_records_read_back_equal(tmp_path, records):
    with ResultStore(tmp_path) as store:
        for record in records:
            assert store.add(record)
    with ResultStore(tmp_path) as store:
        stored = store.records()
        assert stored == {r.key: r for r in records}
        assert [stored[r.key].wall_time_s for r in records] == [r.wall_time_s for r in records]
        assert len(store) == 4


def test_a_key_is_stored_once(tmp_path, records):
    with ResultStore(tmp_path) as store:
        assert store.add(records[0])
        assert not store.add(records[0])
        assert len(store) == 1


def test_wall_time_is_kept_out_of_the_record_text(tmp_path, records):
    with ResultStore(tmp_path) as store:
        store.add(records[0])
    db = sqlite3.connect(tmp_path / "results.sqlite")
    text, wall_time = db.execute("SELECT record, wall_time_s FROM episodes").fetchone()
    db.close()
    assert "wall_time" not in text
    assert wall_time == records[0].wall_time_s
    assert EpisodeRecord.from_dict(json.loads(text)) == records[0]


def test_store_uses_write_ahead_logging(tmp_path):
    with ResultStore(tmp_path):
        pass
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    db.close()


def test_a_committed_episode_survives_an_unclosed_store(tmp_path, records):
    store = ResultStore(tmp_path)
    store.add(records[1])
    # no close(): a second connection (another process after a crash) sees the commit
    with ResultStore(tmp_path) as other:
        assert other.stored_keys() == {records[1].key}
    store.close()


def test_studies_and_their_members(tmp_path, tiny_table):
    study = build_study(tiny_table)
    other = build_study(tiny_study_table(replicates=1, name="other"))
    with ResultStore(tmp_path) as store:
        store.register(study)
        store.register(other)
        assert [s["name"] for s in store.studies()] == ["tiny", "other"]
        assert store.study().name == "other"
        assert store.study("tiny") == study
        assert store.study(study.study_id) == study
        members = store.members(study)
        assert len(members) == len(study.trials()) == 6
        assert not any(m["stored"] for m in members)
        trial = study.trials()[0]
        store.add(run_episode(trial.config, trial.team, trial.seed))
        stored = [m for m in store.members(study) if m["stored"]]
        assert [(m["label"], m["replicate"]) for m in stored] == [(trial.label, 0)]
        with pytest.raises(KeyError, match="no study 'nope'"):
            store.study("nope")


def test_opening_missing_results_without_create_fails(tmp_path):
    with pytest.raises(FileNotFoundError):
        ResultStore(tmp_path / "nothing", create=False)
