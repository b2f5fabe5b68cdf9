"""The single-robot Gymnasium adapter and vectorised training through SuperSuit."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stigmergy


@pytest.mark.parametrize("form", ["dict", "flat"])
def test_single_robot_adapter_passes_gymnasiums_checker(form):
    env = gymnasium.make(stigmergy.ENV_ID, observation_form=form, max_cycles=200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    observation, info = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    assert info["n_targets"] == 20


def test_the_registered_env_declares_its_horizon():
    assert (
        gymnasium.spec(stigmergy.ENV_ID).max_episode_steps == stigmergy.ForagingConfig().max_cycles
    )
    env = gymnasium.make(stigmergy.ENV_ID, max_episode_steps=5, max_cycles=200)
    env.reset(seed=0)
    truncated = [env.step(0)[3] for _ in range(5)]
    assert truncated == [False] * 4 + [True]  # the time limit, before the world's own


def test_single_robot_adapter_refuses_teams():
    with pytest.raises(ValueError, match="one robot"):
        gymnasium.make(stigmergy.ENV_ID, n_robots=2)


def test_parallel_env_trains_through_supersuit_vector_envs():
    supersuit = pytest.importorskip("supersuit")
    env = stigmergy.parallel_env(n_robots=3, observation_form="flat", max_cycles=30)
    vec = supersuit.pettingzoo_env_to_vec_env_v1(env)
    vec = supersuit.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="gymnasium")
    observations, _ = vec.reset(seed=0)
    assert observations.shape == (6, env.observation_space("robot_0").shape[0])
    truncated_seen = False
    rng = np.random.default_rng(0)
    for _ in range(35):
        actions = rng.integers(env.action_space("robot_0").n, size=6)
        observations, rewards, terminations, truncations, _ = vec.step(actions)
        truncated_seen |= bool(truncations.any())
        assert observations.shape[0] == 6 and rewards.shape == (6,)
    assert truncated_seen  # episodes of 30 steps end and restart inside the vector env
    vec.close()
