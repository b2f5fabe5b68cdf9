"""A study's archive gives the tables of the run it keeps, and refuses what it is not."""

import gzip
from pathlib import Path

import pytest

from experiments.analysis.tables import load
from experiments.docs import archive
from experiments.reports.report import results_text
from experiments.studies.execute import run_study
from experiments.studies.spec import load_study
from experiments.studies.store import ResultStore

SPEC = """
name = "tiny"
root_seed = 11
replicates = 3
baseline = {n_robots = 1}
team = "random"

[world]
width = 6
height = 6
n_type_a = 1
n_type_b = 0
n_obstacles = 0
goal_length = 2
max_cycles = 300

[grid]
n_robots = [1, 2]
"""


@pytest.fixture(scope="module")
def ran(tmp_path_factory) -> tuple[Path, Path, Path]:
    """A repository-like root with the spec, and the results folder of its run."""
    root = tmp_path_factory.mktemp("repo")
    spec = root / "experiments" / "specs" / "tiny.toml"
    spec.parent.mkdir(parents=True)
    spec.write_text(SPEC)
    results = root / "results"
    with ResultStore(results) as store:
        run_study(load_study(spec), store, workers=1, progress=False)
    return root, spec, results


def test_an_archive_gives_the_tables_of_the_results_folder_it_was_taken_from(ran):
    root, spec, results = ran
    path = archive.write(archive.capture(results, spec, root, commit="abc"), root)
    assert path == root / "docs/data/results/tiny.json.gz"
    kept = archive.read(path)
    assert kept.spec == "experiments/specs/tiny.toml" and kept.run["commit"] == "abc"
    assert len(kept.episodes) == 6 and kept.missing == 0
    assert results_text(kept.results()) == results_text(load(results))


def test_an_archive_is_the_same_bytes_when_written_again(ran):
    root, spec, results = ran
    first = archive.write(archive.capture(results, spec, root, commit="abc"), root).read_bytes()
    second = archive.write(archive.capture(results, spec, root, commit="abc"), root).read_bytes()
    assert first == second


def test_a_spec_edited_after_its_run_no_longer_describes_it(ran):
    root, spec, results = ran
    kept = archive.capture(results, spec, root)
    assert archive.spec_changes(kept.study, load_study(spec)) == []
    edited = root / "edited.toml"
    edited.write_text(SPEC.replace("replicates = 3", "replicates = 4"))
    changes = archive.spec_changes(kept.study, load_study(edited))
    assert changes == ["/replicates: 3 when run, 4 now"]


def test_a_file_that_is_not_an_archive_is_named(tmp_path):
    bad = tmp_path / "x.json.gz"
    bad.write_bytes(gzip.compress(b'{"spec": 1}'))
    with pytest.raises(ValueError, match=r"x\.json\.gz: not a results archive"):
        archive.read(bad)
