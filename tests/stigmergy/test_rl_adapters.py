"""The single-robot Gymnasium adapter and vectorised training through SuperSuit."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stigmergy


@pytest.mark.parametrize("masks", [False, True])
@pytest.mark.parametrize("form", ["dict", "flat", "normalised", "gymnasium"])
def test_single_robot_adapter_passes_gymnasiums_checker(form, masks):
    env = gymnasium.make(
        stigmergy.ENV_ID, observation_form=form, action_masks=masks, max_cycles=200
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    observation, info = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    assert env.get_wrapper_attr("knowledge").n_targets == 20 and "n_targets" not in info


def test_the_registered_env_declares_its_horizon():
    assert (
        gymnasium.spec(stigmergy.ENV_ID).max_episode_steps == stigmergy.ForagingConfig().max_cycles
    )
    env = gymnasium.make(stigmergy.ENV_ID, max_episode_steps=5, max_cycles=200)
    env.reset(seed=0)
    truncated = [env.step(0)[3] for _ in range(5)]
    assert truncated == [False] * 4 + [True]  # the time limit, before the world's own


@pytest.mark.parametrize("env_id", [stigmergy.ENV_ID, "stigmergy:stigmergy/Foraging-v0"])
def test_the_registered_id_makes_envs_in_fresh_subprocess_workers(env_id):
    """Workers of the forkserver (SB3's default) have not imported stigmergy: there the
    plain string ``"stigmergy/Foraging-v0"`` is an unknown namespace."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    world = {"max_cycles": 5, "observation_form": "flat", "width": 8, "height": 8,
             "goal_length": 4, "n_obstacles": 0}  # fmt: skip
    vec = make_vec_env(env_id, n_envs=2, seed=3, env_kwargs=world, vec_env_cls=SubprocVecEnv,
                       vec_env_kwargs={"start_method": "forkserver"})  # fmt: skip
    try:
        observations = vec.reset()
        assert observations.shape == (2, *vec.observation_space.shape)
        assert not np.array_equal(observations[0], observations[1])  # seeds 3 and 4
        dones = [vec.step(np.zeros(2, dtype=np.int64))[2] for _ in range(5)]
        assert [d.tolist() for d in dones] == [[False, False]] * 4 + [[True, True]]
    finally:
        vec.close()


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


def sb3_vector_env(form, **world):
    import supersuit

    env = stigmergy.parallel_env(observation_form=form, max_cycles=40, **world)
    robots = supersuit.pettingzoo_env_to_vec_env_v1(env)
    return supersuit.concat_vec_envs_v1(robots, 1, num_cpus=0, base_class="stable_baselines3")


@pytest.mark.parametrize("form", ["flat", "normalised"])
def test_a_model_trained_with_four_robots_runs_eight_and_other_resources(form, tmp_path):
    from stable_baselines3 import PPO

    world = {"width": 10, "height": 10, "n_obstacles": 0, "goal_length": 4}
    model = PPO("MlpPolicy", sb3_vector_env(form, n_robots=4, n_type_a=6, **world), n_steps=16,
                batch_size=64, n_epochs=1, device="cpu")  # fmt: skip
    model.learn(64)
    model.save(tmp_path / "four.zip")
    for other in ({"n_robots": 8, "n_type_a": 6}, {"n_robots": 4, "n_type_a": 12, "n_type_b": 5}):
        env = sb3_vector_env(form, **world, **other)
        loaded = PPO.load(tmp_path / "four.zip", env=env, device="cpu")  # checks the spaces
        actions, _ = loaded.predict(env.reset())
        assert actions.shape == (other["n_robots"],)


def test_maskable_ppo_trains_on_the_single_robot_env_and_keeps_to_the_masks():
    from sb3_contrib import MaskablePPO

    env = gymnasium.make(
        stigmergy.ENV_ID, observation_form="normalised", width=8, height=8, n_obstacles=1,
        goal_length=4, max_cycles=64,
    )  # fmt: skip
    model = MaskablePPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0,
                        device="cpu")  # fmt: skip
    model.learn(128)
    observation, _ = env.reset(seed=1)
    for _ in range(64):
        mask = env.unwrapped.action_masks()
        action, _ = model.predict(observation, action_masks=mask)
        assert mask[action]
        observation, *_ = env.step(action)
