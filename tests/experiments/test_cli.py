"""The command line end to end: run, scale, sweep and report on tiny worlds."""

import json
import re

import matplotlib.image
import pandas as pd
import pytest
from experiment_helpers import TINY_WORLD, WANDER

from experiments.cli import main
from experiments.episodes.episode import run_episode
from experiments.studies.store import ResultStore

TINY_SETS = [f"--set={key}={value}" for key, value in TINY_WORLD.items()]
SITTER = "experiment_helpers:Sitter"

SWEEP_SPEC = f"""
name = "tiny-sweep"
root_seed = 4
replicates = 3
baseline = {{ evaporation_rate = 0.01, n_robots = 1 }}
team = "{WANDER}"

[world]
{chr(10).join(f"{k} = {v}" for k, v in (TINY_WORLD | {"max_cycles": 1500}).items())}

[grid]
evaporation_rate = [0.0, 0.01]
n_robots = [1, 2]
"""


def assert_png(path):
    assert path.exists() and path.stat().st_size > 2000, path
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    height, width, _ = matplotlib.image.imread(path).shape
    assert height > 100 and width > 100


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert re.fullmatch(r"stigmergy \S+\n", capsys.readouterr().out)


def test_run_prints_a_summary_per_robot(capsys):
    assert main(["run", *TINY_SETS, "--team", WANDER, "--robots", "2", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    record = run_episode(TINY_WORLD | {"n_robots": 2}, WANDER, 3)
    assert f"after {record.steps} steps" in out
    assert ("completed" in out) == record.completed
    for robot in record.robots:
        assert re.search(rf"{robot.robot_id}\s+{robot.moves}\s+{robot.turns}\s", out)


def test_run_json_prints_the_record(capsys):
    assert main(["run", *TINY_SETS, "--team", WANDER, "--team", SITTER, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = run_episode(TINY_WORLD | {"n_robots": 2}, [WANDER, SITTER], 0)
    assert data | {"wall_time_s": 0} == expected.to_dict() | {"wall_time_s": 0}


def test_scale_end_to_end(tmp_path, capsys):
    results = tmp_path / "scale"
    argv = ["scale", "--teams", "1", "2", "--policies", SITTER, WANDER, "--replicates", "3",
            "--max-cycles", "300", *TINY_SETS[:-1], "--results", str(results),
            "--workers", "1"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "12 episodes (4 configurations × 3 seeds): 12 run" in out
    with ResultStore(results) as store:
        study = store.study("scale")
        records = store.records()
    assert len(records) == 12
    assert {r.config["max_cycles"] for r in records.values()} == {300}
    for name in ("scaling", "box_plots", "collection_curves", "pheromone_snapshot", "last_frame"):
        assert_png(results / "figures" / f"{name}.png")
    summary = pd.read_csv(results / "tables" / "summary.csv")
    sitting = summary[summary["label"].str.contains("Sitter")]
    assert list(sitting["completion_rate"]) == [0.0, 0.0]  # truncated episodes are counted
    assert list(sitting["steps_median"]) == [300.0, 300.0]
    comparison = pd.read_csv(results / "tables" / "comparison.csv")
    assert set(comparison["baseline"]) == {p.label for p in study.points if SITTER in p.label}
    report = (results / "report.md").read_text()
    assert "![scaling](figures/scaling.png)" in report
    assert "![last_frame](figures/last_frame.png)" in report  # the viewer's still
    assert all(p.label in report for p in study.points)


def test_default_scale_separates_memory_from_pheromone(tmp_path, capsys):
    from experiments.commands import scale

    assert scale.DEFAULT_POLICIES == ("reactive", "memory_only", "stigmergic")
    assert scale.DEFAULT_TEAMS == (1, 2, 4, 8, 16, 32, 64)
    results = tmp_path / "scale"
    world = [f"--set={k}={v}" for k, v in (TINY_WORLD | {"width": 8, "height": 8}).items()]
    argv = ["scale", "--teams", "1", "2", "3", "--replicates", "3", "--max-cycles", "600",
            *world, "--results", str(results), "--workers", "1", "--no-snapshot"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "27 episodes (9 configurations × 3 seeds)" in out
    assert "Controls in this study: `memory_only` = reactive with restart_sweep=False" in out
    # stigmergic against memory_only at each size, beside both against reactive.
    pairwise = pd.read_csv(results / "tables" / "pairwise_policies.csv")
    assert list(pairwise["label"]) == [f"policy=stigmergic, n_robots={n}" for n in (1, 2, 3)]
    assert list(pairwise["baseline"]) == [f"policy=memory_only, n_robots={n}" for n in (1, 2, 3)]
    assert set(pairwise["test"]) == {"Wilcoxon signed-rank"}
    assert "fastest sizes" in out and "not detectably slower than" in out
    assert out.count("1 → 2") == 3


def test_scale_with_precision_adds_seeds_until_the_median_is_known(tmp_path, capsys):
    results = tmp_path / "precise"
    argv = ["scale", "--teams", "1", "2", "--policies", SITTER, WANDER, "--replicates", "3",
            "--precision", "0.3", "--max-cycles", "300", *TINY_SETS[:-1], "--results",
            str(results), "--workers", "1", "--no-snapshot"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "3–200 (until ±30% precision) seeds" in out
    report = (results / "report.md").read_text()
    assert "## Replication by precision" in report
    # Sitters never move: 300 steps on every seed, known exactly after the first three.
    assert re.search(r"\| policy=experiment_helpers:Sitter, n_robots=1 \| 3 \| 300 \|", report)
    episodes = pd.read_csv(results / "tables" / "episodes.csv")
    sizes = episodes.groupby("label").size()
    assert (sizes[sizes.index.str.contains("Sitter")] == 3).all()


def test_sweep_then_report_without_rerunning(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SWEEP_SPEC, encoding="utf-8")
    results = tmp_path / "out"
    assert main(["sweep", str(spec), "--results", str(results), "--workers", "2"]) == 0
    with ResultStore(results) as store:
        records = store.records()
    assert len(records) == 4 * 3
    for name in ("box_plots", "collection_curves", "heatmap", "scaling", "pheromone_snapshot"):
        assert_png(results / "figures" / f"{name}.png")
    episodes = pd.read_csv(results / "tables" / "episodes.csv")
    assert sorted(episodes["key"]) == sorted(records)
    long = pd.read_parquet(results / "tables" / "records_long.parquet")
    assert set(long["robot"]) == {"team", "robot_0", "robot_1"}
    steps = long[(long.robot == "team") & (long.metric == "steps")].set_index("key")["value"]
    assert all(steps[key] == record.steps for key, record in records.items())
    comparison = pd.read_csv(results / "tables" / "comparison.csv")
    assert len(comparison) == 3 and (comparison["p_holm"] >= comparison["p"]).all()
    assert set(comparison["test"]) == {"Wilcoxon signed-rank"}  # every point on the same seeds
    report = (results / "report.md").read_text()
    assert "Wilcoxon signed-rank test on seed-matched pairs" in report
    assert "main effects and interactions" in report and "| evaporation_rate × n_robots |" in report
    assert_png(results / "figures" / "interaction_evaporation_rate_n_robots.png")
    capsys.readouterr()

    for figure in (results / "figures").iterdir():
        figure.unlink()
    (results / "report.md").unlink()
    assert main(["report", str(results)]) == 0
    out = capsys.readouterr().out
    assert "evaporation_rate=0.0, n_robots=2" in out and "A12" in out
    assert_png(results / "figures" / "heatmap.png")
    assert (results / "report.md").exists()
    assert not (results / "figures" / "pheromone_snapshot.png").exists()  # nothing re-run
    with ResultStore(results) as store:
        assert store.records() == records
    capsys.readouterr()
    # --gif re-runs one replicate and films it beside the still of its last frame.
    assert main(["report", str(results), "--gif"]) == 0
    assert_png(results / "figures" / "last_frame.png")
    film = results / "figures" / "episode.gif"
    assert film.exists() and film.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    report = (results / "report.md").read_text()
    assert "figures/episode.gif" in report and "figures/last_frame.png" in report


def test_sweep_dry_run_lists_configurations(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SWEEP_SPEC, encoding="utf-8")
    assert main(["sweep", str(spec), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "4 configurations × 3 seeds" in out
    assert "12 episodes: 0 already stored in results/tiny-sweep, 12 would run" in out
    assert not (tmp_path / "results").exists()


def test_dry_runs_count_the_episodes_already_stored(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SWEEP_SPEC, encoding="utf-8")
    results = tmp_path / "out"
    assert main(["sweep", str(spec), "--results", str(results), "--workers", "1",
                 "--no-snapshot", "--replicates", "2"]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["sweep", str(spec), "--results", str(results), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"12 episodes: 8 already stored in {results}, 4 would run" in out
    scale = ["scale", "--teams", "1", "2", "--policies", WANDER, "--replicates", "2",
             "--max-cycles", "300", *TINY_SETS[:-1], "--results", str(tmp_path / "scale")]
    assert main([*scale, "--workers", "1", "--no-snapshot"]) == 0
    capsys.readouterr()
    assert main([*scale, "--replicates", "3", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"6 episodes: 4 already stored in {tmp_path / 'scale'}, 2 would run" in out


def test_a_bad_spec_is_reported_before_anything_runs(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = tmp_path / "bad.toml"
    spec.write_text(SWEEP_SPEC.replace("evaporation_rate = [", "evaporation = ["), encoding="utf-8")
    assert main(["sweep", str(spec)]) == 2
    error = capsys.readouterr().err
    assert str(spec) in error and "unknown grid key 'evaporation'" in error
    assert "evaporation_rate" in error  # the suggestion
    assert not (tmp_path / "results").exists()


def test_report_of_a_missing_folder_fails_clearly(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert "no results stored there" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("policy", "error"),
    [
        ("Crasher", "RuntimeError: this policy always fails (experiment_helpers.py:"),
        ("OutOfRange", "action 999 is outside Discrete(24): an action id is 0…23"),
        ("Exiter", "SystemExit: 3 (experiment_helpers.py:"),
    ],
)
def test_failed_episodes_are_one_line_each_with_tracebacks_in_a_log(tmp_path, capsys, policy,
                                                                     error):  # fmt: skip
    spec = tmp_path / "failing.toml"
    world = "\n".join(f"{k} = {v}" for k, v in (TINY_WORLD | {"n_robots": 2}).items())
    spec.write_text(
        f'name = "failing"\nreplicates = 3\nteam = "{WANDER}"\nbaseline = "good"\n'
        f"[world]\n{world}\n"
        f'[[variants]]\nname = "good"\n[[variants]]\nname = "bad"\n'
        f'team = "experiment_helpers:{policy}"\n',
        encoding="utf-8",
    )
    results = tmp_path / "out"
    assert main(["sweep", str(spec), "--results", str(results), "--workers", "1"]) == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    name = {"Crasher": "crasher", "OutOfRange": "out_of_range", "Exiter": "exiter"}[policy]
    assert len(lines) == 3 + 1 and "Traceback" not in err, err  # the bad variant × 3 seeds
    for line in lines[:-1]:
        assert re.fullmatch(r"episode 'bad' seed \d+ failed: PolicyError: .*", line), line
        assert f"policy '{name}' of robot_0 at step 1: {error}" in line
    log = results / "failures.log"
    assert lines[-1] == f"tracebacks of the failed episodes: {log}"
    text = log.read_text()
    assert text.count("=== ") == 3  # one entry per failed episode, with the chained causes
    assert text.count("Traceback (most recent call last)") == 6
    assert error.split(" (")[0] in text
    with ResultStore(results) as store:
        assert len(store) == 3  # the good variant's episodes are stored


@pytest.mark.parametrize(
    ("command", "said", "options"),
    [
        ("run", "stigmergy run: interrupted", []),
        ("run", "stigmergy run: stopped by SIGTERM", ["SIGTERM"]),
        ("play", "stigmergy play: interrupted", ["--record", "{tmp}/film.gif"]),
        ("scale", "stopped by SIGINT: 0 stored, 1 left; run the same command to resume",
         ["--teams", "1", "--replicates", "1", "--workers", "1", "--verify", "0",
          "--results", "{tmp}/r", "--no-snapshot"]),
    ],
)  # fmt: skip
def test_ctrl_c_mid_episode_is_one_line(tmp_path, command, said, options):
    """Ctrl-C while an episode runs: one line and exit status 130 (a sweep, here the
    one `scale` runs, stops by itself: tests/experiments/studies)."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    started = tmp_path / "started"
    helpers = Path(__file__).resolve().parent
    team = ["--policies"] if command == "scale" else ["--team"]
    argv = [command, *team, "experiment_helpers:Sleeper", "--set", "max_cycles=500"]
    sig = signal.SIGTERM if "SIGTERM" in options else signal.SIGINT
    argv += [option.format(tmp=tmp_path) for option in options if option != "SIGTERM"]
    process = subprocess.Popen(
        [sys.executable, "-m", "experiments.cli", *argv],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=helpers,
        env=os.environ | {"SLEEPER_STARTED": str(started)},
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not started.exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the episode never started"
        time.sleep(0.05)
    process.send_signal(sig)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 128 + sig, err
    assert "Traceback" not in out + err
    lines = [line for line in (out + err).splitlines() if line.strip()]
    assert said in lines, out + err
    if command != "scale":
        assert err.strip().splitlines() == [said], err
