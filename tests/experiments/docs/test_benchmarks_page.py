"""BENCHMARKS.md is written from the stored benchmark runs, and types no figure itself."""

from __future__ import annotations

import json
import sys

import pytest

from experiments.bench.record import META_KEYS, RUNS, read_run, write_run
from experiments.docs import benchmarks
from experiments.docs.blocks import parts, typed_figures
from experiments.docs.build import ROOT, regenerate
from experiments.docs.markdown import at_least, at_most

PAGE = ROOT / "BENCHMARKS.md"


def test_the_generated_parts_equal_what_the_stored_runs_give():
    stale = [s for s in regenerate(ROOT, write=False) if s.page.name == "BENCHMARKS.md"]
    assert stale == [], f"run `stigmergy docs`: stale parts {stale}"


def test_every_part_of_the_page_has_a_generator_and_a_stored_run_with_its_metadata():
    names = [name for name, _ in parts(PAGE.read_text(encoding="utf-8"))]
    assert names, "BENCHMARKS.md has no generated parts"
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    quick = [name for name, _ in parts(readme) if name in benchmarks.GENERATORS]
    assert set(names) | set(quick) == set(benchmarks.GENERATORS) == set(benchmarks.RUNS_OF)
    names += quick
    for name in names:
        for run_name in benchmarks.RUNS_OF[name]:
            run = read_run(ROOT / RUNS / f"{run_name}.json")  # raises if metadata is missing
            assert run["benchmark"] == run_name
            assert run["meta"]["commit"], f"{run_name}: no commit recorded"
            assert run["meta"]["command"].startswith(("python ", "stigmergy ")), run_name


def test_the_page_types_no_figure_outside_its_generated_parts_and_code_blocks():
    assert typed_figures(PAGE.read_text(encoding="utf-8")) == []


def test_each_part_states_the_run_it_comes_from():
    bodies = dict(parts(PAGE.read_text(encoding="utf-8")))
    for name, body in bodies.items():
        runs = [read_run(ROOT / RUNS / f"{r}.json") for r in benchmarks.RUNS_OF[name]]
        assert any(run["meta"]["date_utc"] in body for run in runs), name


def test_a_stored_run_carries_its_metadata_and_a_run_without_it_is_refused(tmp_path):
    path = tmp_path / "deep" / "run.json"
    written = write_run(path, "tiny", {"us": 1.5})
    stored = read_run(path)
    assert stored == written and stored["results"] == {"us": 1.5}
    assert set(META_KEYS) <= set(stored["meta"])
    assert stored["meta"]["cpu_count"] >= 1 and stored["meta"]["date_utc"][:2] == "20"
    del stored["meta"]["commit"]
    path.write_text(json.dumps(stored))
    with pytest.raises(ValueError, match="meta.commit"):
        read_run(path)


def test_verdicts_say_by_how_much_a_target_was_missed():
    assert at_most(0.3, 0.35) == "met"
    assert at_most(1.4, 0.35) == "**missed** by 4.00×"
    assert at_least(20_000, 742 * 20) == "met"
    assert at_least(7420, 742 * 20) == "**missed** by 2.00×"


def test_a_target_missed_in_a_stored_run_is_reported_with_its_number(tmp_path):
    run = write_run(tmp_path / RUNS / "startup.json", "startup", {
        "episode": "a short one",
        "runs": [{"import_stigmergy_s": 0.5, "import_experiments_s": 0.1,
                  "first_episode_s": 0.9, "total_s": 1.5, "path": "compiled"}],
    })  # fmt: skip
    text = benchmarks.startup(tmp_path)
    assert "median 1.50 s" in text and "**missed** by 1.50×" in text
    assert run["meta"]["date_utc"] in text and run["meta"]["command"] in text


def test_the_startup_script_stores_its_run(tmp_path, monkeypatch):
    import runpy

    path = tmp_path / "startup.json"
    script = ROOT / "benchmarks" / "startup.py"
    monkeypatch.setattr(sys, "argv", [str(script), "--runs", "1", "--json", str(path)])
    runpy.run_path(str(script), run_name="__main__")
    run = read_run(path)
    assert run["meta"]["command"].startswith("python benchmarks/startup.py --runs 1")
    assert len(run["results"]["runs"]) == 1 and run["results"]["runs"][0]["total_s"] > 0


def test_the_bench_command_stores_its_run(tmp_path):
    from experiments.bench.bench import BenchResult, Row
    from experiments.commands.bench import store

    result = BenchResult(rows=[Row("API floor", "trivial parallel env", 1, 5.0)],
                         facts={"exponent_cells": 0.1})  # fmt: skip
    store(tmp_path / "bench.json", result, meta={key: "x" for key in META_KEYS})
    run = read_run(tmp_path / "bench.json")
    assert run["results"]["rows"][0]["us_per_step"] == 5.0
    assert run["results"]["facts"] == {"exponent_cells": 0.1}


def _run_script(name: str, *arguments: str) -> None:
    import os
    import subprocess

    environment = dict(os.environ, PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / name), *arguments],
                   check=True, capture_output=True, env=environment, timeout=300)  # fmt: skip


def test_the_tiles_script_stores_a_run_its_generator_reads(tmp_path):
    path = tmp_path / RUNS / "swarm_tiles.json"
    _run_script("swarm_tiles.py", "--robots", "8", "--side", "40", "--steps", "20",
                "--dense-steps", "3", "--scaling", "4", "8", "--json", str(path))  # fmt: skip
    run = read_run(path)
    assert run["results"]["robots"] == 8 and set(run["results"]["scaling"]) == {"4", "8"}
    text = benchmarks.swarm_tiles(tmp_path)
    assert "8 robots on 40×40" in text and "4 → 8: exponent" in text


def test_the_vector_env_script_stores_a_run_its_generators_read(tmp_path):
    path = tmp_path / RUNS / "vector_env.json"
    _run_script("vector_env.py", "--worlds", "1", "--robots", "2", "--steps", "5",
                "--repeats", "1", "--json", str(path))  # fmt: skip
    results = read_run(path)["results"]
    assert set(results["us_per_agent_step"]) == {"1 × 2"}
    assert len(results["torchrl_agent_steps_per_cpu_s"]) == 3
    assert "neither configuration" in benchmarks.vector_env(tmp_path)
    assert "742" in benchmarks.torchrl(tmp_path)
