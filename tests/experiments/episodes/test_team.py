import pytest

from experiments.episodes.team import canonical_team, team_label


def test_every_form_of_one_team_is_the_same_canonical_team():
    expected = ({"policy": "random"},) * 2
    assert canonical_team("random", 2) == expected
    assert canonical_team({"policy": "random"}, 2) == expected
    assert canonical_team(["random", {"policy": "random"}], 2) == expected
    assert canonical_team({"robot_1": "random", "robot_0": "random"}, 2) == expected


def test_per_robot_specs_keep_their_order_and_params():
    team = canonical_team(["random", {"policy": "x.y:Z", "level": 2}], 2)
    assert team == ({"policy": "random"}, {"policy": "x.y:Z", "level": 2})


def test_a_team_of_the_wrong_size_is_refused():
    with pytest.raises(ValueError, match="3 policies for 2 robots"):
        canonical_team(["random"] * 3, 2)
    with pytest.raises(ValueError, match="robot_1"):
        canonical_team({"robot_0": "random"}, 2)


def test_a_spec_without_a_policy_name_is_refused():
    with pytest.raises(ValueError, match="policy"):
        canonical_team({"robot_0": {"level": 1}}, 1)


def test_team_label_groups_runs_of_the_same_policy():
    assert team_label(canonical_team("random", 4)) == "random"
    mixed = canonical_team(["a:A", "a:A", {"policy": "b:B", "k": 1}], 3)
    assert team_label(mixed) == "a:A×2 + b:B(k=1)"
