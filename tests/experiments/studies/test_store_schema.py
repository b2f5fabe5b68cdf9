"""A store written before a counter was added still loads, reports and resumes: the old
episodes lack the counter (it reads NaN there) and the report says which."""

import json
import math
import sqlite3

from experiment_helpers import tiny_study_table

from experiments.analysis import tables
from experiments.reports.report import absent_counters_text, write_report
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore
from stigmergy.counters import COUNTERS

DROPPED = "waits"  # as if the store predated this counter


def _write_old_store(folder):
    """Run a small study, then strip DROPPED from every stored robot record, as a store
    written by the code before that counter existed would hold them."""
    study = build_study(tiny_study_table())
    with ResultStore(folder) as store:
        run_study(study, store, workers=1, progress=False)
    db = sqlite3.connect(folder / "results.sqlite")
    rows = db.execute("SELECT key, record FROM episodes").fetchall()
    for key, text in rows:
        data = json.loads(text)
        for robot in data["robots"]:
            del robot[DROPPED]
        db.execute("UPDATE episodes SET record = ? WHERE key = ?", (json.dumps(data), key))
    db.commit()
    db.close()
    return study, len(rows)


def test_old_records_load_with_the_new_counter_absent(tmp_path):
    study, stored = _write_old_store(tmp_path)
    with ResultStore(tmp_path) as store:
        records = store.records()
    assert len(records) == stored > 0
    for record in records.values():
        assert record.absent_counters == (DROPPED,)
        assert math.isnan(record.total(DROPPED))
        assert math.isnan(record.metrics()[DROPPED]) and math.isnan(record.metrics()["waits_share"])
        assert record.total("moves") >= 0  # the counters it has read as before
        assert set(record.robots[0].counters) == set(COUNTERS) - {DROPPED}


def test_the_report_of_an_old_store_names_the_absent_counter(tmp_path):
    study, stored = _write_old_store(tmp_path)
    results = tables.load(tmp_path)
    text = absent_counters_text(results)
    assert f"`{DROPPED}` ({stored} of {stored} episodes)" in text
    report = write_report(results, tmp_path / "report", snapshot=False).read_text()
    assert text in report


def test_an_old_store_resumes(tmp_path):
    study, stored = _write_old_store(tmp_path)
    grown = build_study(tiny_study_table(replicates=4))
    with ResultStore(tmp_path) as store:
        summary = run_study(grown, store, workers=1, progress=False)
        records = store.records()
    assert summary.ran == len(grown.trials()) - stored > 0
    new = [r for r in records.values() if not r.absent_counters]
    assert len(new) == summary.ran and all(not math.isnan(r.total(DROPPED)) for r in new)

