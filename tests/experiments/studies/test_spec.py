from pathlib import Path

import pytest
from experiment_helpers import TINY_WORLD, WANDER, tiny_study_table

from experiments.episodes.episode import episode_key
from experiments.episodes.seeds import replicate_seed
from experiments.studies.spec import Study, build_study, load_study

SPECS = Path(__file__).resolve().parents[3] / "experiments" / "specs"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD_SPEC = """
name = "evaporation"
root_seed = 3
replicates = 2
baseline = { evaporation_rate = 0.01 }
team = "experiment_helpers:Wanderer"

[world]
width = 4
height = 4
n_type_a = 1
n_type_b = 0
n_obstacles = 0
goal_length = 2
max_cycles = 50

[grid]
evaporation_rate = [0.0, 0.01]
n_robots = [1, 2]
"""


def test_grid_expands_to_the_cartesian_product(tmp_path):
    study = load_study(write(tmp_path, GOOD_SPEC))
    assert study.name == "evaporation"
    assert study.dims == ("evaporation_rate", "n_robots")
    assert [p.coords for p in study.points] == [
        {"evaporation_rate": 0.0, "n_robots": 1},
        {"evaporation_rate": 0.0, "n_robots": 2},
        {"evaporation_rate": 0.01, "n_robots": 1},
        {"evaporation_rate": 0.01, "n_robots": 2},
    ]
    point = study.points[1]
    assert point.config["evaporation_rate"] == 0.0 and point.config["n_robots"] == 2
    assert point.config["width"] == 4 and point.config["laser_range"] == 6  # default kept
    assert point.team == ({"policy": "experiment_helpers:Wanderer"},) * 2


def test_trials_cover_every_point_and_replicate_with_derived_seeds(tmp_path):
    study = load_study(write(tmp_path, GOOD_SPEC))
    trials = study.trials()
    assert len(trials) == 4 * 2
    assert {t.seed for t in trials} == {replicate_seed(3, 0), replicate_seed(3, 1)}
    for trial in trials:
        assert trial.key == episode_key(trial.config, trial.team, trial.seed)
    assert len({t.key for t in trials}) == 8


def test_baseline_of_each_point_matches_the_other_coordinates(tmp_path):
    study = load_study(write(tmp_path, GOOD_SPEC))
    for point in study.points:
        baseline = study.baseline_of(point)
        assert baseline.coords == {"evaporation_rate": 0.01, "n_robots": point.coords["n_robots"]}


def test_policy_parameters_and_variants_can_be_swept():
    table = tiny_study_table(
        grid={"team.level": [1, 2]},
        team={"policy": "x"},
        variants=[{"name": "wide", "world": {"width": 6}}, {"name": "mine", "team": "random"}],
        baseline="wide",
    )
    with pytest.raises(ValueError, match="cannot be built"):
        build_study(table)  # policy "x" does not exist; checked before anything runs
    table["team"] = WANDER
    table["variants"][1]["team"] = WANDER
    with pytest.raises(ValueError, match="level"):
        build_study(table)  # the policy takes no parameter 'level'


def test_a_swept_policy_table_is_labelled_by_its_team_label():
    table = tiny_study_table(
        grid={"policy": ["reactive", {"policy": "stigmergic", "trail_level": 2}]}, baseline=None
    )
    study = build_study(table)
    assert [point.label for point in study.points] == [
        "policy=reactive",
        "policy=stigmergic(trail_level=2)",
    ]
    assert study.points[1].team[0] == {"policy": "stigmergic", "trail_level": 2}


def test_variants_times_grid():
    table = tiny_study_table(
        grid={"n_robots": [1, 2]},
        variants=[{"name": "plain"}, {"name": "wide", "world": {"width": 6}}],
        baseline="plain",
    )
    study = build_study(table)
    assert [p.label for p in study.points] == [
        "plain, n_robots=1", "plain, n_robots=2", "wide, n_robots=1", "wide, n_robots=2",
    ]  # fmt: skip
    assert study.point("wide, n_robots=2").config["width"] == 6
    assert study.baseline_of(study.point("wide, n_robots=2")).label == "plain, n_robots=2"


def test_study_survives_its_dict_form(tmp_path):
    study = load_study(write(tmp_path, GOOD_SPEC))
    again = Study.from_dict(study.to_dict())
    assert again == study
    assert again.study_id == study.study_id
    assert [t.key for t in again.trials()] == [t.key for t in study.trials()]


def test_changing_anything_changes_the_study_id(tmp_path):
    base = load_study(write(tmp_path, GOOD_SPEC))
    more = load_study(write(tmp_path, GOOD_SPEC), replicates=3)
    other = load_study(write(tmp_path, GOOD_SPEC.replace("max_cycles = 50", "max_cycles = 51")))
    assert len({base.study_id, more.study_id, other.study_id}) == 3
    assert {t.key for t in base.trials()} < {t.key for t in more.trials()}
    assert not {t.key for t in base.trials()} & {t.key for t in other.trials()}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("name = ", "nmae = "), "unknown spec key 'nmae'"),
        (("width = 4", "widht = 4"), "unknown world parameter 'widht'"),
        (("max_cycles = 50", "max_cycles = 0"), "max_cycles=0"),
        (("n_robots = [1, 2]", "n_robot = [1, 2]"), "unknown grid key 'n_robot'"),
        (("n_robots = [1, 2]", "n_robots = []"), "n_robots=[]: must be a non-empty list"),
        (("n_robots = [1, 2]", "n_robots = [0, 2]"), "n_robots=0"),
        (
            ('team = "experiment_helpers:Wanderer"', 'team = "nosuch.module:Policy"'),
            "cannot import module",
        ),
        (("{ evaporation_rate = 0.01 }", "{ diffusion_rate = 0.1 }"), "not swept"),
        (("{ evaporation_rate = 0.01 }", "{ evaporation_rate = 0.5 }"), "not one of the swept"),
        (("replicates = 2", "replicates = 0"), "replicates"),
        (("[grid]", "[grid\n"), "not valid TOML"),
        (("[0.0, 0.01]", "[0, 0.0, 0.01]"), "evaporation_rate=[0, 0.0, 0.01]: repeats a value"),
        (("root_seed = 3", "root_seed = 3\nvariants = []"), "variants = []: give one [[vari"),
        (("root_seed = 3", "root_seed = 3\nreference = { x = " + "[" * 2000 + "]" * 2000 + " }"),
         "nested too deeply to read"),
    ],
)
def test_errors_name_the_file_and_the_key(tmp_path, change, message):
    path = write(tmp_path, GOOD_SPEC.replace(*change))
    with pytest.raises(ValueError) as error:
        load_study(path)
    assert str(path) in str(error.value)
    assert message in str(error.value)


def test_a_world_that_cannot_exist_is_refused_at_load():
    table = tiny_study_table(world=TINY_WORLD | {"n_type_a": 500})
    with pytest.raises(ValueError, match="more resources than free"):
        build_study(table, source="here.toml")


@pytest.mark.parametrize("path", sorted(SPECS.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_specs_load(path):
    study = load_study(path)
    assert study.points and study.replicates >= 10
    for point in study.points:
        baseline = study.baseline_of(point)
        assert study.baseline is None or baseline is not None
