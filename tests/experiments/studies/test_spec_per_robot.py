"""World counts derived from the team size: a spec's ``per_robot`` table."""

from pathlib import Path

import pytest
from experiment_helpers import SMALL_WORLD, tiny_study_table

from experiments.studies.spec import build_study, load_study, scaled_to_team


def small_study(**changes):
    return build_study(tiny_study_table(world=dict(SMALL_WORLD), grid={"n_robots": [1, 4, 10]})
                       | changes)  # fmt: skip


def test_a_count_per_robot_grows_with_the_team_from_the_worlds_value():
    # SMALL_WORLD has 3 type-A resources: the world's value is the least.
    study = small_study(per_robot={"n_type_a": 0.5})
    counts = [p.config["n_type_a"] for p in study.points]
    assert counts == [3, 3, 5]  # max(3, ceil(0.5)), max(3, ceil(2)), max(3, ceil(5))
    assert [p.config["n_type_b"] for p in study.points] == [2, 2, 2]  # not scaled


def test_labels_and_coordinates_stay_those_of_the_grid():
    study = small_study(per_robot={"n_type_a": 1.0})
    assert [p.label for p in study.points] == ["n_robots=1", "n_robots=4", "n_robots=10"]
    assert study.points[2].coords == {"n_robots": 10}
    assert study.points[2].config["n_type_a"] == 10


def test_a_rate_exact_in_decimal_does_not_round_up():
    assert scaled_to_team({"n_robots": 30, "n_type_a": 1}, {"n_type_a": 0.1})["n_type_a"] == 3
    assert scaled_to_team({"n_robots": 31, "n_type_a": 1}, {"n_type_a": 0.1})["n_type_a"] == 4


def test_the_default_applies_where_the_world_sets_nothing():
    # ForagingConfig's defaults: one robot, 20 type-A resources.
    assert scaled_to_team({}, {"n_type_a": 2.0})["n_type_a"] == 20
    assert scaled_to_team({"n_robots": 16}, {"n_type_a": 2.0})["n_type_a"] == 32


def test_a_variant_scales_its_own_world_over_the_specs_rates():
    table = tiny_study_table(
        world=dict(SMALL_WORLD),
        grid={"n_robots": [8]},
        per_robot={"n_type_a": 0.5},
        variants=[{"name": "fixed"}, {"name": "more", "per_robot": {"n_type_a": 1.0,
                                                                    "n_type_b": 0.5}}],
        baseline="fixed",
    )  # fmt: skip
    study = build_study(table)
    fixed, more = (p.config for p in study.points)
    assert (fixed["n_type_a"], fixed["n_type_b"]) == (4, 2)
    assert (more["n_type_a"], more["n_type_b"]) == (8, 4)


def test_scaled_worlds_are_part_of_the_study_and_its_episode_keys():
    plain, scaled = small_study(), small_study(per_robot={"n_type_a": 1.0})
    assert plain.study_id != scaled.study_id
    assert plain.trials()[0].key == scaled.trials()[0].key  # 1 robot: the same world
    assert plain.trials()[2].key != scaled.trials()[2].key  # 10 robots: 10 resources


@pytest.mark.parametrize(
    ("per_robot", "message"),
    [
        ({"n_typea": 1.0}, "unknown per_robot field 'n_typea' (did you mean 'n_type_a'?)"),
        ({"width": 1.0}, "unknown per_robot field 'width'"),
        ({"n_type_a": 0}, "per_robot: n_type_a=0: must be a positive number per robot"),
        ({"n_type_a": -1.0}, "n_type_a=-1.0: must be a positive number"),
        ({"n_type_a": True}, "n_type_a=True: must be a positive number"),
        ({"n_type_a": "1"}, "n_type_a='1': must be a positive number"),
        ({"n_type_a": float("inf")}, "n_type_a=inf: must be a positive number"),
        ("many", "per_robot: must be a table"),
    ],
)
def test_bad_rates_get_one_line_naming_the_field(per_robot, message):
    with pytest.raises(ValueError) as error:
        small_study(per_robot=per_robot)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_a_variants_bad_rate_names_the_variant():
    table = tiny_study_table(world=dict(SMALL_WORLD),
                             variants=[{"name": "a", "per_robot": {"n_type_a": -2}}])  # fmt: skip
    with pytest.raises(ValueError, match=r"variants\[0\]\.per_robot: n_type_a=-2"):
        build_study(table)


def test_a_scaled_world_that_cannot_exist_names_the_point(tmp_path: Path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'team = "random"\nreplicates = 10\n[world]\nwidth = 6\nheight = 6\nn_obstacles = 0\n'
        "goal_length = 2\nn_type_a = 1\nn_type_b = 0\n[grid]\nn_robots = [1, 20]\n"
        "[per_robot]\nn_type_a = 1.0\n",
        encoding="utf-8",
    )
    with pytest.raises(ValueError) as error:
        load_study(spec)
    text = str(error.value)
    assert "point 'n_robots=20'" in text and "more robots than the free cells" in text
    assert "\n" not in text
