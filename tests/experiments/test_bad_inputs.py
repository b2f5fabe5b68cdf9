"""Bad inputs — spec files, command-line flags, the Python API — each refused with one line
that names the bad thing: a non-zero exit and no traceback on the command line (or a clear
exception type in the API), and an existing results folder left byte for byte as it was.

The command-line cases run in-process through ``experiments.cli.main``.
"""

import math
import re

import pytest
from experiment_helpers import TINY_WORLD, WANDER, tiny_study_table

import stigmergy
from experiments.cli import main
from experiments.episodes.canonical import canonical_json
from experiments.episodes.episode import run_episode
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore, StoreError
from stigmergy import ForagingConfig

TINY = "\n".join(f"{key} = {value}" for key, value in TINY_WORLD.items())
GOOD_SPEC = f'name = "good"\nreplicates = 2\nteam = "{WANDER}"\n[world]\n{TINY}\n'
MILLION = "\n".join(
    f"{key} = [{', '.join(str(v) for v in values)}]"
    for key, values in {
        "evaporation_rate": [i / 100 for i in range(10)],
        "diffusion_rate": [i / 100 for i in range(10)],
        "colour_noise": [i / 100 for i in range(10)],
        "thermal_noise": [i / 100 for i in range(10)],
        "laser_range": list(range(1, 11)),
        "max_cycles": list(range(100, 110)),
    }.items()
)


def spec(world: str = "", top: str = "", tail: str = "") -> str:
    """A valid tiny spec with extra lines at the top, in [world] and after it."""
    head = f'name = "bad"\nreplicates = 2\nteam = "{WANDER}"\n{top}\n'
    return f"{head}[world]\n{TINY}\n{world}\n{tail}"


#: (case id, spec file contents, what the one line must name)
SPEC_CASES = [
    ("invalid-toml", 'name = "x"\nwidth = = 3\n', "not valid TOML"),
    ("non-utf8", b'name = "\xff\xfe"\n', "not UTF-8 text (byte 0xff"),
    ("unknown-top-key", spec(top="replicate = 3"), "unknown spec key 'replicate'"),
    ("unknown-world-key", spec(world="widht = 5"), "bad.toml:13: point 'base': unknown world"),
    (
        "string-width",
        spec().replace("width = 4", 'width = "abc"'),
        "bad.toml:6: point 'base': width='abc'",
    ),
    ("float-width", spec().replace("width = 4", "width = 4.5"), "width=4.5: must be an integer"),
    ("bool-width", spec().replace("width = 4", "width = true"), "width=True: must be a number"),
    ("nan-floor", spec(world="pheromone_floor = nan"), "pheromone_floor=nan: must be a finite"),
    ("inf-deposit", spec(world="deposit_unit = inf"), "deposit_unit=inf: must be a finite"),
    ("huge-deposit", spec(world="deposit_unit = 1e37"), "deposit_unit=1e+37: with"),
    ("float-levels", spec(world="n_deposit_levels = 1e9"), "n_deposit_levels=1000000000.0"),
    ("int-levels", spec(world="n_deposit_levels = 1000000000"), "n_deposit_levels=1000000000:"),
    (
        "huge-world",
        spec().replace("width = 4\nheight = 4", "width = 100000\nheight = 100000"),
        "GiB for its",
    ),
    ("huge-heat", spec(world="heat_radius = 1000000000"), "heat_radius=1000000000"),
    ("huge-window", spec(world="pheromone_radius = 100000"), "pheromone_radius=100000"),
    (
        "int64-width",
        spec().replace("width = 4", "width = 9223372036854775807"),
        "width=9223372036854775807: must be <=",
    ),
    ("negative-cycles", spec().replace("max_cycles = 400", "max_cycles = -1"), "max_cycles=-1"),
    ("grid-not-list", spec(tail="[grid]\nn_robots = 2"), "[grid] n_robots=2: must be a non-empty"),
    ("grid-empty", spec(tail="[grid]\nn_robots = []"), "[grid] n_robots=[]: must be a non-empty"),
    ("grid-unknown", spec(tail="[grid]\nevaporation = [0.1]"), "unknown grid key 'evaporation'"),
    (
        "grid-nan",
        spec(tail="[grid]\nevaporation_rate = [nan]"),
        "[grid] evaporation_rate: nan has no canonical",
    ),
    ("grid-million", spec(tail=f"[grid]\n{MILLION}"), "1,000,000 configurations × 2 seeds"),
    ("reference-nan", spec(tail="[reference]\nmoves = nan"), "[reference] moves=nan"),
    ("reference-text", spec(tail='[reference]\nmoves = "many"'), "[reference] moves='many'"),
    ("replicates-zero", spec().replace("replicates = 2", "replicates = 0"), "replicates >= 1"),
    ("negative-root", spec(top="root_seed = -1"), "root_seed must be in [0, 2**63)"),
    ("metric-unknown", spec(top='metric = "speed"'), "metric='speed': must be one of"),
    ("baseline-unswept", spec(top="baseline = { n_robots = 1 }"), "baseline key 'n_robots'"),
    ("empty-spec", "", "the spec gives none of world, team, grid, variants"),
    ("name-only", 'name = "x"\n', "the spec gives none of world"),
    ("variants-table", spec(tail="[variants]\nname = 1"), "variants must be an array"),
    ("variant-unnamed", spec(tail="[[variants]]\nworld = {}"), "needs a unique string 'name'"),
    ("unknown-policy", spec().replace(WANDER, "no_such_policy"), "'no_such_policy'"),
    (
        "bad-policy-switch",
        spec().replace(f'"{WANDER}"', '{ policy = "stigmergic", recruit = 1 }'),
        "recruit=1: must be true or false",
    ),
    (
        "bad-policy-threshold",
        spec().replace(f'"{WANDER}"', '{ policy = "no_recruitment", covered_run = 0 }'),
        "covered_run=0: must be >= 1",
    ),
    ("too-many-robots", spec(world="n_robots = 100"), "n_robots=100: more robots"),
    ("bad-layout", spec(world='layout = "spiral"'), "layout='spiral': must be one of"),
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A results folder holding a finished study: every case must leave it as it is."""
    folder = tmp_path_factory.mktemp("kept")
    with ResultStore(folder) as store:
        run_study(build_study(tiny_study_table(replicates=1)), store, workers=1, progress=False)
    return folder


def contents(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}  # fmt: skip


def refused(argv, capsys, results, expected):
    """Run the CLI; check exit, one line naming ``expected``, no traceback, folder kept."""
    before = contents(results)
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse
        code = exit_.code
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code not in (0, None), out + err
    assert len(lines) == 1, err
    assert expected in lines[0], lines[0]
    assert "Traceback" not in out + err
    assert contents(results) == before


@pytest.mark.parametrize(("text", "expected"), [c[1:] for c in SPEC_CASES],
                         ids=[c[0] for c in SPEC_CASES])  # fmt: skip
def test_a_bad_spec_file_is_refused_in_one_line(text, expected, tmp_path, capsys, results,
                                                monkeypatch):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "bad.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    refused(["sweep", str(path), "--results", str(results), "--workers", "1"], capsys, results,
            expected)  # fmt: skip
    assert not (tmp_path / "results").exists()


def test_a_spec_that_is_a_folder_or_missing_is_refused(tmp_path, capsys, results):
    refused(["sweep", str(tmp_path), "--results", str(results)], capsys, results,
            f"{tmp_path}: cannot be read: Is a directory")  # fmt: skip
    refused(["sweep", str(tmp_path / "none.toml"), "--results", str(results)], capsys, results,
            "none.toml: cannot be read: No such file or directory")  # fmt: skip


def test_a_huge_grid_is_refused_at_once_even_on_a_dry_run(tmp_path, capsys, results):
    path = tmp_path / "big.toml"
    path.write_text(spec(tail=f"[grid]\n{MILLION}"), encoding="utf-8")
    refused(["sweep", str(path), "--dry-run"], capsys, results, "--max-episodes 2000000")
    refused(["sweep", str(path), "--max-episodes", "1000"], capsys, results,
            "above the limit of 1,000")  # fmt: skip


def test_max_episodes_raises_the_limit(tmp_path, capsys):
    path = tmp_path / "grid.toml"
    path.write_text(spec(tail="[grid]\nn_robots = [1, 2]"), encoding="utf-8")
    assert main(["sweep", str(path), "--dry-run", "--max-episodes", "3"]) == 2
    assert "4 episodes, above the limit of 3" in capsys.readouterr().err
    assert main(["sweep", str(path), "--dry-run", "--max-episodes", "4"]) == 0
    assert "2 configurations × 2 seeds" in capsys.readouterr().out


def world_file(tmp_path, data):
    path = tmp_path / "world.toml"
    path.write_bytes(data)
    return str(path)


#: (case id, argv builder taking (tmp_path, results), what the one line must name)
FLAG_CASES = [
    ("run-set-abc", lambda t, r: ["run", "--set", "width=abc"], "--set: width='abc': must be"),
    ("run-set-unknown", lambda t, r: ["run", "--set", "widht=5"], "unknown world parameter"),
    ("run-set-nan", lambda t, r: ["run", "--set", "pheromone_floor=nan"], "pheromone_floor=nan"),
    ("run-set-no-equals", lambda t, r: ["run", "--set", "width"], "'width': expected key=value"),
    (
        "run-set-huge",
        lambda t, r: ["run", "--set", "width=100000", "--set", "height=100000"],
        "GiB for its",
    ),
    ("run-seed-negative", lambda t, r: ["run", "--seed", "-1"], "argument --seed: -1: must be >="),
    ("run-seed-text", lambda t, r: ["run", "--seed", "abc"], "argument --seed: 'abc'"),
    ("run-robots-zero", lambda t, r: ["run", "--robots", "0"], "argument --robots: 0"),
    ("run-team-unknown", lambda t, r: ["run", "--team", "no_such_policy"], "no_such_policy"),
    ("run-world-folder", lambda t, r: ["run", "--world", str(t)], "cannot be read: Is a dir"),
    ("run-world-missing", lambda t, r: ["run", "--world", str(t / "no.toml")], "no.toml: cannot"),
    (
        "run-world-toml",
        lambda t, r: ["run", "--world", world_file(t, b"width = = 1")],
        "not valid TOML",
    ),
    (
        "run-world-utf8",
        lambda t, r: ["run", "--world", world_file(t, b"width = '\xff'")],
        "world.toml: not UTF-8",
    ),
    (
        "run-world-type",
        lambda t, r: ["run", "--world", world_file(t, b'n_robots = 1\nwidth = "x"')],
        "world.toml:2: width='x'",
    ),
    (
        "run-world-key",
        lambda t, r: ["run", "--world", world_file(t, b"[world]\nwidht = 3")],
        "world.toml:2: unknown world parameter 'widht'",
    ),
    (
        "run-world-not-table",
        lambda t, r: ["run", "--world", world_file(t, b"world = 3")],
        "[world] must be a table",
    ),
    ("run-range", lambda t, r: ["run", "--set", "evaporation_rate=2"], "evaporation_rate=2.0"),
    ("sweep-workers-zero", lambda t, r: ["sweep", "x.toml", "--workers", "0"], "--workers: 0"),
    ("sweep-workers-negative", lambda t, r: ["sweep", "x.toml", "--workers", "-2"], "--workers"),
    (
        "sweep-replicates-zero",
        lambda t, r: ["sweep", "x.toml", "--replicates", "0"],
        "--replicates: 0",
    ),
    (
        "sweep-max-episodes-zero",
        lambda t, r: ["sweep", "x.toml", "--max-episodes", "0"],
        "--max-episodes: 0",
    ),
    ("scale-teams-zero", lambda t, r: ["scale", "--teams", "0"], "--teams: 0: must be >= 1"),
    ("scale-replicates-text", lambda t, r: ["scale", "--replicates", "ten"], "--replicates"),
    ("scale-max-cycles-zero", lambda t, r: ["scale", "--max-cycles", "0"], "--max-cycles: 0"),
    ("scale-root-seed", lambda t, r: ["scale", "--root-seed", "-5"], "--root-seed: -5"),
    (
        "scale-set-abc",
        lambda t, r: ["scale", "--set", "width=abc", "--results", str(r)],
        "--set: width='abc'",
    ),
    (
        "scale-huge",
        lambda t, r: ["scale", "--replicates", "100000", "--results", str(r)],
        "2,100,000 episodes, above the limit of 100,000",
    ),
    ("scale-policy", lambda t, r: ["scale", "--policies", "nope", "--results", str(r)], "'nope'"),
    (
        "results-is-file",
        lambda t, r: [
            "scale",
            "--teams",
            "1",
            "--replicates",
            "1",
            "--results",
            str(r / "results.sqlite" / "x"),
        ],
        "cannot create the results folder",
    ),
    ("report-missing", lambda t, r: ["report", str(t / "nowhere")], "no results stored there"),
    ("report-no-study", lambda t, r: ["report", str(r), "--study", "nope"], "no study 'nope'"),
    ("unknown-command", lambda t, r: ["fly"], "invalid choice: 'fly'"),
]


@pytest.mark.parametrize(("argv", "expected"), [c[1:] for c in FLAG_CASES],
                         ids=[c[0] for c in FLAG_CASES])  # fmt: skip
def test_a_bad_flag_is_refused_in_one_line(argv, expected, tmp_path, capsys, results,
                                           monkeypatch):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    refused(argv(tmp_path, results), capsys, results, expected)
    assert not (tmp_path / "results").exists()  # nothing created before validation


def test_a_results_path_that_is_a_file_is_refused(tmp_path, capsys, results):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    refused(["scale", "--teams", "1", "--replicates", "1", "--results", str(target)], capsys,
            results, f"{target}: a file, not a results folder")  # fmt: skip
    assert target.read_text() == "not a folder"


def test_a_results_database_that_is_a_folder_is_refused(tmp_path, capsys, results):
    (tmp_path / "out" / "results.sqlite").mkdir(parents=True)
    refused(["scale", "--teams", "1", "--replicates", "1", "--results", str(tmp_path / "out")],
            capsys, results, "a folder where the results database should be a file")  # fmt: skip


NAN, INF = math.nan, math.inf

#: (case id, call, exception type, what the message must name)
API_CASES = [
    ("floor-nan", lambda: ForagingConfig(pheromone_floor=NAN), ValueError, "pheromone_floor=nan"),
    ("deposit-inf", lambda: ForagingConfig(deposit_unit=INF), ValueError, "deposit_unit=inf"),
    (
        "evaporation-nan",
        lambda: ForagingConfig(evaporation_rate=NAN),
        ValueError,
        "evaporation_rate=nan",
    ),
    ("noise-inf", lambda: ForagingConfig(thermal_noise=-INF), ValueError, "thermal_noise=-inf"),
    (
        "huge-world",
        lambda: ForagingConfig(width=100_000, height=100_000),
        ValueError,
        "GiB for its grids (width=100000, height=100000)",
    ),
    (
        "huge-team",
        lambda: ForagingConfig(n_robots=4000, width=10_000, height=10_000),
        ValueError,
        "GiB for its pheromone fields (n_robots=4000",
    ),
    ("huge-heat", lambda: ForagingConfig(heat_radius=10**9), ValueError, "heat stamps"),
    (
        "huge-window",
        lambda: ForagingConfig(pheromone_radius=10**5),
        ValueError,
        "pheromone windows",
    ),
    ("int64-width", lambda: ForagingConfig(width=2**63 - 1), ValueError, "width=92233"),
    (
        "many-levels",
        lambda: ForagingConfig(n_deposit_levels=10**9),
        ValueError,
        "n_deposit_levels=1000000000: must be <= 256",
    ),
    ("huge-deposit", lambda: ForagingConfig(deposit_unit=1e37), ValueError, "deposit_unit=1e+37"),
    ("text-width", lambda: ForagingConfig(width="abc"), TypeError, "width='abc'"),
    ("bool-robots", lambda: ForagingConfig(n_robots=True), TypeError, "n_robots=True"),
    ("config-string", lambda: stigmergy.parallel_env(config="x"), TypeError, "config='x'"),
    ("world-string", lambda: stigmergy.parallel_env(world="x"), TypeError, "world='x'"),
    ("env-unknown-field", lambda: stigmergy.parallel_env(widht=3), ValueError, "'widht'"),
    ("run-world-string", lambda: run_episode("x", "random", 0), TypeError, "world 'x'"),
    ("run-team-number", lambda: run_episode(TINY_WORLD, 3, 0), TypeError, "team 3"),
    ("study-empty", lambda: build_study({}), ValueError, "the spec gives none of"),
    (
        "study-million",
        lambda: build_study(
            {
                "team": "random",
                "grid": {"laser_range": list(range(1, 1001)), "max_cycles": list(range(1, 1001))},
            }
        ),
        ValueError,
        "1,000,000 configurations",
    ),
    (
        "study-reference",
        lambda: build_study({"team": "random", "reference": {"steps": INF}}),
        ValueError,
        "[reference] steps=inf",
    ),
    (
        "json-nan",
        lambda: canonical_json({"reference": {"moves": NAN}}),
        ValueError,
        "reference.moves=nan has no canonical JSON form",
    ),
    ("store-file", lambda: ResultStore(__file__), StoreError, "a file, not a results folder"),
]


@pytest.mark.parametrize(("call", "kind", "expected"), [c[1:] for c in API_CASES],
                         ids=[c[0] for c in API_CASES])  # fmt: skip
def test_a_bad_api_argument_raises_a_clear_error(call, kind, expected):
    with pytest.raises(kind) as raised:
        call()
    message = str(raised.value)
    assert expected in message and "\n" not in message, message


@pytest.fixture
def env():
    env = stigmergy.parallel_env(**TINY_WORLD)
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    ("actions", "kind", "expected"),
    [
        (None, TypeError, "actions=None: must be a dict"),
        ([1], TypeError, "actions=[1]: must be a dict"),
        ({"robot_0": True}, ValueError, "not booleans"),
        ({"robot_0": (1, True)}, ValueError, "not booleans"),
        ({"robot_0": 1.5}, ValueError, "must be integers"),
        ({"robot_0": "forward"}, ValueError, "must be integers"),
        ({"robot_0": 99}, ValueError, "action 99 of robot_0 is outside"),
        ({"robot_7": 1}, KeyError, "unknown robot 'robot_7'"),
    ],
    ids=["none", "list", "true", "true-in-pair", "float", "text", "out-of-range", "unknown"],
)
def test_a_bad_action_raises_a_clear_error_and_changes_nothing(env, actions, kind, expected):
    before = env.state().copy()
    with pytest.raises(kind, match=re.escape(expected)):
        env.step(actions)
    assert (env.state() == before).all()
