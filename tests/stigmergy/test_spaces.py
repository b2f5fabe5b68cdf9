"""Spaces that transfer between worlds, one space object per robot, and the observation forms."""

import gymnasium
import numpy as np
import pytest
from gymnasium.wrappers import FlattenObservation

import stigmergy
from stigmergy.forms import VECTOR_FORMS
from stigmergy.spaces import OBSERVATION_KEYS

FORMS = ("dict", *VECTOR_FORMS)
SMALL = {"width": 12, "height": 12, "n_obstacles": 1, "goal_length": 5}


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("masks", [False, True])
def test_spaces_are_the_same_for_every_team_size_and_resource_count(form, masks):
    def space(**world):
        env = stigmergy.parallel_env(observation_form=form, action_masks=masks, **SMALL | world)
        return env.observation_space("robot_0"), env.action_space("robot_0")

    four = space(n_robots=4)
    assert space(n_robots=8) == four
    assert space(n_robots=1) == four
    assert space(n_robots=4, n_type_a=3, n_type_b=0) == four
    assert space(n_robots=4, n_type_a=40, n_type_b=25) == four
    assert space(n_robots=4, width=30, height=20, max_cycles=500, collect_type_b=True) == four


def test_bounds_hold_in_crowded_worlds_that_lay_all_they_can():
    """The bounds come from the sensors' physics: every reading stays inside them in
    worlds that push them (a crowd laying the most pheromone that never evaporates, an
    arena nearly full of resources)."""
    worlds = [
        {"n_robots": 30, "width": 7, "height": 7, "n_obstacles": 0, "n_type_a": 4,
         "n_type_b": 0, "goal_length": 3, "evaporation_rate": 0.0, "diffusion_rate": 0.3},
        {"n_robots": 3, "width": 8, "height": 8, "n_obstacles": 0, "n_type_a": 30,
         "n_type_b": 20, "goal_length": 2, "thermal_noise": 0.3, "heat_radius": 3},
    ]  # fmt: skip
    for world in worlds:
        env = stigmergy.parallel_env(max_cycles=150, action_masks=True, **world)
        top = env.config.n_deposit_levels - 1
        observations, _ = env.reset(seed=0)
        rng = np.random.default_rng(0)
        highest = dict.fromkeys(OBSERVATION_KEYS, 0.0)
        while env.agents:
            for robot, observation in observations.items():
                assert env.observation_space(robot).contains(observation), robot
                for key in OBSERVATION_KEYS:
                    highest[key] = max(highest[key], float(observation[key].max()))
            motion = rng.choice([0, 1, 1, 2, 3], size=len(env.agents))
            actions = motion + 6 * top  # always the largest deposit
            observations, *_ = env.step(dict(zip(env.agents, actions.tolist(), strict=True)))
        assert highest["pheromone_others"] > 0 and highest["thermal"] > 0


def test_normalised_observations_are_the_documented_maps_of_the_dict_values():
    from stigmergy.forms import NORMALISING_HALF

    world = SMALL | {"n_robots": 3}
    plain = stigmergy.parallel_env(**world)
    normalised = stigmergy.parallel_env(observation_form="normalised", **world)
    dict_space = plain.observation_space("robot_0")
    space = normalised.observation_space("robot_0")
    assert space.dtype == np.float32 and space.shape == plain_flat_shape(world)
    assert (space.low == 0).all() and (space.high == 1).all()
    a, _ = plain.reset(seed=4)
    b, _ = normalised.reset(seed=4)
    rng = np.random.default_rng(1)
    for _ in range(60):
        for robot in a:
            parts = []
            for key in OBSERVATION_KEYS:
                value = a[robot][key].astype(np.float64).ravel()
                if key in NORMALISING_HALF:
                    half = NORMALISING_HALF[key]
                    parts.append(value / (value + half))
                else:
                    low, high = dict_space[key].low.ravel(), dict_space[key].high.ravel()
                    parts.append((value - low) / (high - low))
            expected = np.concatenate(parts).astype(np.float32)
            np.testing.assert_allclose(b[robot], expected, rtol=1e-6, atol=1e-7)
            assert normalised.observation_space(robot).contains(b[robot])
        actions = {r: int(rng.integers(plain.action_space(r).n)) for r in plain.agents}
        a, *_ = plain.step(actions)
        b, *_ = normalised.step(actions)


def plain_flat_shape(world):
    env = stigmergy.parallel_env(observation_form="flat", **world)
    return env.observation_space("robot_0").shape


def test_the_gymnasium_form_is_what_flatten_observation_makes():
    single = gymnasium.make(stigmergy.ENV_ID, max_cycles=100)
    wrapped = FlattenObservation(single)
    ours = gymnasium.make(stigmergy.ENV_ID, observation_form="gymnasium", max_cycles=100)
    assert ours.observation_space == wrapped.observation_space
    a, _ = wrapped.reset(seed=2)
    b, _ = ours.reset(seed=2)
    for step in range(100):
        assert b.dtype == a.dtype == np.float64
        np.testing.assert_array_equal(a, b)
        action = (step * 5) % 24
        a, *_ = wrapped.step(action)
        b, *_ = ours.step(action)


def test_the_flat_form_differs_from_flatten_observation_only_in_order_and_dtype():
    flat = stigmergy.parallel_env(observation_form="flat").reset(seed=0)[0]["robot_0"]
    gym = stigmergy.parallel_env(observation_form="gymnasium").reset(seed=0)[0]["robot_0"]
    assert flat.dtype == np.float32 and gym.dtype == np.float64
    assert not np.array_equal(flat, gym)  # another order
    np.testing.assert_array_equal(np.sort(flat), np.sort(gym.astype(np.float32)))


def test_every_robot_has_its_own_space_objects():
    env = stigmergy.parallel_env(n_robots=3)
    for robot in env.possible_agents:
        assert env.action_space(robot) is env.action_space(robot)
        assert env.observation_space(robot) is env.observation_space(robot)
    assert env.action_space("robot_0") is not env.action_space("robot_1")
    assert env.observation_space("robot_0") is not env.observation_space("robot_1")
    assert env.action_space("robot_0") == env.action_space("robot_1")


def test_seeding_one_robots_action_space_leaves_anothers_samples_unchanged():
    def samples(seed_robot_1):
        env = stigmergy.parallel_env(n_robots=2)
        env.action_space("robot_0").seed(7)
        env.observation_space("robot_0").seed(7)
        if seed_robot_1:
            env.action_space("robot_1").seed(99)
            env.observation_space("robot_1").seed(99)
            env.action_space("robot_1").sample()
        actions = [env.action_space("robot_0").sample() for _ in range(50)]
        observation = env.observation_space("robot_0").sample()
        return actions, observation

    (actions, observation), (actions_2, observation_2) = samples(False), samples(True)
    assert actions == actions_2
    for key in observation:
        np.testing.assert_array_equal(observation[key], observation_2[key])
