"""Faults of the results store — a damaged, read-only or misplaced database, a full disk —
end in one line that names the file and says what to do. A database that fails its
integrity check is never written to (its bytes are compared before and after), and
``stigmergy report`` works on read-only results.
"""

import contextlib
import errno
import os
import shutil
import sqlite3
import subprocess

import pytest
from experiment_helpers import tiny_study_table

from experiments.cli import main
from experiments.reports import report as report_module
from experiments.studies import store as store_module
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore, StoreError

SPEC = "tiny.toml"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A results folder with a finished tiny study, and its spec file."""
    folder = tmp_path_factory.mktemp("finished")
    table = tiny_study_table()
    with ResultStore(folder / "results") as store:
        run_study(build_study(table), store, workers=1, progress=False)
    spec = folder / SPEC
    world = "\n".join(f"{k} = {v}" for k, v in table["world"].items())
    spec.write_text(
        f'name = "tiny"\nroot_seed = 11\nreplicates = 3\nteam = "{table["team"]}"\n'
        f"baseline = {{ n_robots = 1 }}\n[world]\n{world}\n[grid]\nn_robots = [1, 2]\n",
        encoding="utf-8",
    )
    return folder


@pytest.fixture
def results(finished, tmp_path):
    """A copy of the finished results, to damage."""
    shutil.copytree(finished / "results", tmp_path / "results")
    return tmp_path / "results"


def cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err.strip().splitlines()


def sweep(finished, results):
    return ["sweep", str(finished / SPEC), "--results", str(results), "--workers", "1",
            "--no-snapshot"]  # fmt: skip


def damage(database, how):
    data = bytearray(database.read_bytes())
    if how == "truncated":
        data = data[: len(data) // 2 + 100]
    elif how == "corrupted":
        page = 4096
        data[page : 3 * page] = os.urandom(2 * page)  # the schema's and the records' pages
    else:  # random
        data = bytearray(os.urandom(len(data)))
    database.write_bytes(bytes(data))
    return bytes(data)


@pytest.mark.parametrize("how", ["truncated", "corrupted", "random"])
def test_a_damaged_database_is_named_and_never_written(finished, results, how, capsys):
    database = results / "results.sqlite"
    damaged = damage(database, how)
    for argv in (sweep(finished, results), ["report", str(results)]):
        code, _, lines = cli(argv, capsys)
        assert code == 2 and len(lines) == 1, lines
        assert f"{database}: damaged (" in lines[0]
        assert "it was left as it is: move it away" in lines[0]
        assert database.read_bytes() == damaged
        assert not (results / "results.sqlite-wal").exists()


def test_a_folder_where_the_database_should_be_is_named(tmp_path, capsys):
    (tmp_path / "results.sqlite").mkdir()
    code, _, lines = cli(["report", str(tmp_path)], capsys)
    assert code == 2 and lines == [
        f"stigmergy report: error: {tmp_path / 'results.sqlite'}: a folder where the results "
        "database should be a file: move it away"
    ]


@contextlib.contextmanager
def read_only(*paths):
    """Make ``paths`` read-only, also to root (which ignores permission bits): with
    ``chattr +i`` where the file system allows it."""
    modes = [p.stat().st_mode for p in paths]
    for path in paths:
        path.chmod(0o555 if path.is_dir() else 0o444)
    immutable = os.geteuid() == 0
    if immutable:
        done = subprocess.run(["chattr", "+i", *map(str, paths)], capture_output=True)
        if done.returncode != 0:
            for path, mode in zip(paths, modes, strict=True):
                path.chmod(mode)
            pytest.skip(f"running as root and chattr +i is refused: {done.stderr.decode()}")
    try:
        yield
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", *map(str, paths)], check=True)
        for path, mode in zip(paths, modes, strict=True):
            path.chmod(mode)


def test_a_read_only_database_is_named_and_still_reported(finished, results, capsys, tmp_path):
    database = results / "results.sqlite"
    before = database.read_bytes()
    more = sweep(finished, results) + ["--replicates", "4"]  # new episodes to store
    with read_only(database):
        code, _, lines = cli(more, capsys)
        assert code == 2 and len(lines) == 1, lines
        assert f"{database}: read-only: make it (and its folder) writable" in lines[0]
        code, out, lines = cli(["report", str(results)], capsys)
        assert code == 0 and lines == []
        assert "n_robots=2" in out and (results / "report.md").exists()
    assert database.read_bytes() == before


def test_report_reads_a_read_only_folder_and_writes_elsewhere(finished, results, capsys, tmp_path):
    database = results / "results.sqlite"
    before = {p.name: p.read_bytes() for p in results.iterdir() if p.is_file()}
    with read_only(database, results):
        code, out, lines = cli(["report", str(results), "--out", str(tmp_path / "out")], capsys)
        assert code == 0 and lines == []
        assert "n_robots=2" in out and (tmp_path / "out" / "report.md").exists()
        code, _, lines = cli(["report", str(results)], capsys)  # nowhere to write its figures
        assert code == 2 and len(lines) == 1, lines
        assert "cannot write the figures and report there" in lines[0]
        assert lines[0].endswith("pass --out DIR to write them elsewhere")
    assert {p.name: p.read_bytes() for p in results.iterdir() if p.is_file()} == before


class FillingStore(ResultStore):
    """A store whose disk fills after ``room`` more pages (SQLite's own SQLITE_FULL)."""

    room = 2

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if not self.read_only:
            (pages,) = self._db.execute("PRAGMA page_count").fetchone()
            self._db.execute(f"PRAGMA max_page_count = {pages + self.room}")


def test_a_full_disk_during_episodes_stops_the_run_and_keeps_what_is_stored(tmp_path):
    study = build_study(tiny_study_table(replicates=30))
    with FillingStore(tmp_path) as store, pytest.raises(StoreError) as raised:
        run_study(study, store, workers=1, progress=False)
    assert str(raised.value) == (
        f"{tmp_path / 'results.sqlite'}: the disk is full; every episode committed so far is "
        "kept: free some space and run again"
    )
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA quick_check").fetchone() == ("ok",)
    (kept,) = db.execute("SELECT COUNT(*) FROM episodes").fetchone()
    db.close()
    assert 0 < kept < len(study.trials())
    with ResultStore(tmp_path) as store:  # the kept episodes read back, and a rerun finishes
        summary = run_study(study, store, workers=1, progress=False)
        assert (summary.skipped, summary.ran) == (kept, len(study.trials()) - kept)


def test_a_full_disk_on_the_command_line_is_one_line(finished, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(store_module, "ResultStore", FillingStore)
    code, _, lines = cli(sweep(finished, tmp_path) + ["--replicates", "30"], capsys)
    assert code == 2 and lines == [
        f"stigmergy sweep: error: {tmp_path / 'results.sqlite'}: the disk is full; every "
        "episode committed so far is kept: free some space and run again"
    ]


def test_a_full_disk_during_the_report_is_one_line(finished, results, capsys, monkeypatch):
    figures = results / "figures"

    def no_space(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(figures / "scaling.png"))

    monkeypatch.setattr(report_module, "write_figures", no_space)
    before = (results / "results.sqlite").read_bytes()
    code, _, lines = cli(["report", str(results)], capsys)
    assert code == 2 and lines == [
        f"stigmergy report: error: {figures / 'scaling.png'}: No space left on device"
    ]
    assert (results / "results.sqlite").read_bytes() == before


def test_a_file_size_limit_is_named_in_one_line(tmp_path):
    """Past ``ulimit -f`` the kernel would kill the process with SIGXFSZ, without a word;
    the command line reports the failed write and names the limit instead."""
    import resource
    import sys

    spec = tmp_path / "spec.toml"
    spec.write_text('name = "limited"\nreplicates = 3\nteam = "random"\n[world]\nwidth = 12\n'
                    "height = 12\nn_obstacles = 0\nmax_cycles = 200\n")  # fmt: skip

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    result = subprocess.run(
        [sys.executable, "-m", "experiments.cli", "sweep", str(spec), "--results",
         str(tmp_path / "out"), "--workers", "1", "--no-snapshot"],
        preexec_fn=limit, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert lines[0].startswith("stigmergy sweep: error: ")
    assert "this process may write files of at most 20,000 bytes (ulimit -f)" in lines[0]
