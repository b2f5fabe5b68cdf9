import dataclasses

import numpy as np
import pytest

from stigmergy import ForagingConfig


def test_defaults_are_the_papers_world():
    config = ForagingConfig()
    assert (config.width, config.height) == (50, 50)
    assert (config.n_obstacles, config.obstacle_size) == (2, 4)
    assert (config.n_type_a, config.n_type_b) == (20, 10)
    assert config.goal_length == 10
    assert config.n_robots == 1
    assert config.laser_range == 6
    assert config.colour_noise == 0.02 and config.thermal_noise == 0.10
    assert config.n_targets == 20
    assert ForagingConfig(collect_type_b=True).n_targets == 30


def test_config_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        ForagingConfig().n_robots = 3  # type: ignore[misc]


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(ValueError) as error:
        ForagingConfig.from_mapping({"n_robot": 3}, source="study.toml")
    message = str(error.value)
    assert "study.toml" in message and "'n_robot'" in message
    assert "did you mean 'n_robots'" in message
    for name in ("evaporation_rate", "diffusion_rate", "max_cycles", "layout"):
        assert name in message


def test_replace_validates_and_rejects_unknown_names():
    config = ForagingConfig().replace(n_robots=4)
    assert config.n_robots == 4
    with pytest.raises(ValueError, match="unknown world parameter 'robots'"):
        ForagingConfig().replace(robots=4)


@pytest.mark.parametrize(
    ("params", "fragment"),
    [
        ({"n_robots": 0}, "n_robots=0"),
        ({"evaporation_rate": 1.5}, "evaporation_rate=1.5"),
        ({"diffusion_rate": -0.1}, "diffusion_rate=-0.1"),
        ({"goal_length": 51}, "goal_length=51"),
        ({"obstacle_size": 49}, "obstacle_size=49"),
        ({"n_obstacles": 82}, "n_obstacles=82"),
        ({"n_type_a": 2500}, "n_type_a + n_type_b"),
        (
            {
                "width": 5,
                "height": 5,
                "n_obstacles": 0,
                "n_type_a": 5,
                "n_type_b": 0,
                "goal_length": 2,
                "n_robots": 20,
            },
            "n_robots=20",
        ),
        ({"layout": "spiral"}, "layout='spiral'"),
        ({"layout": "clustered", "n_clusters": 1, "cluster_radius": 1}, "n_type_a=20"),
        ({"width": 1}, "width=1"),
    ],
)
def test_impossible_worlds_fail_when_built(params, fragment):
    with pytest.raises(ValueError) as error:
        ForagingConfig(**params)
    assert fragment in str(error.value)


@pytest.mark.parametrize(
    ("params", "fragment"),
    [
        ({"n_robots": 2.0}, "write 2"),
        ({"n_robots": True}, "not a bool"),
        ({"layout": 3}, "string"),
        ({"collect_type_b": "yes"}, "true or false"),
    ],
)
def test_wrong_types_are_named(params, fragment):
    with pytest.raises(TypeError, match=fragment):
        ForagingConfig(**params)


def test_numpy_scalars_become_plain_python_values():
    config = ForagingConfig(n_robots=np.int64(3), evaporation_rate=np.float32(0.25))
    assert type(config.n_robots) is int and config.n_robots == 3
    assert type(config.evaporation_rate) is float
    assert config == ForagingConfig(n_robots=3, evaporation_rate=float(np.float32(0.25)))
