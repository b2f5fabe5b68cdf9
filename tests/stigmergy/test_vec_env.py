"""Teams as a Stable-Baselines3 VecEnv: the batched worlds' trajectories, SB3's autoreset
convention, seeding through ``PPO(seed=...)`` and the masks MaskablePPO reads."""

import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecEnvWrapper

import stigmergy
from stigmergy.vec_env import TeamVecEnv

WORLD = {
    "n_robots": 3,
    "width": 8,
    "height": 8,
    "n_obstacles": 0,
    "n_type_a": 4,
    "n_type_b": 1,
    "goal_length": 4,
    "max_cycles": 12,
}


def test_each_world_follows_the_batched_env_and_restarts_in_sb3s_convention():
    team = stigmergy.team_vec_env(2, **WORLD)
    assert team.seed(7) == [7 + i for i in range(6)]
    references = [stigmergy.batched_env(observation_form="flat", **WORLD) for _ in range(2)]
    expected = [world.reset(seed=seed)[0] for world, seed in zip(references, (7, 10), strict=True)]
    np.testing.assert_array_equal(team.reset(), np.concatenate(expected))
    rng = np.random.default_rng(0)
    for step in range(1, 2 * WORLD["max_cycles"] + 1):
        actions = rng.integers(team.action_space.n, size=team.num_envs)
        observations, rewards, dones, infos = team.step(actions)
        for w, world in enumerate(references):
            rows = slice(3 * w, 3 * w + 3)
            last, reward, _, truncated, _ = world.step(actions[rows])
            np.testing.assert_array_equal(rewards[rows], reward)
            ended = step % WORLD["max_cycles"] == 0
            assert dones[rows].tolist() == [ended] * 3
            assert [info["TimeLimit.truncated"] for info in infos[rows]] == [ended] * 3
            if ended:
                terminal = np.stack([info["terminal_observation"] for info in infos[rows]])
                np.testing.assert_array_equal(terminal, last)
                last, _ = world.reset()  # the next episode, from the stream of the first
            else:
                assert all("terminal_observation" not in info for info in infos[rows])
            np.testing.assert_array_equal(observations[rows], last)


def test_its_masks_are_the_worlds_and_reach_maskable_ppo_through_env_method():
    team = TeamVecEnv(2, **WORLD)
    team.seed(0)
    team.reset()
    worlds = [stigmergy.batched_env(**WORLD) for _ in range(2)]
    for world, seed in zip(worlds, (0, WORLD["n_robots"]), strict=True):
        world.reset(seed=seed)
    expected = np.concatenate([world.action_mask() for world in worlds]) > 0
    np.testing.assert_array_equal(team.action_masks(), expected)
    assert team.has_attr("action_masks") and not team.has_attr("no_such_thing")
    np.testing.assert_array_equal(np.stack(team.env_method("action_masks")), expected)
    assert team.get_attr("robot_id", indices=[2, 3]) == ["robot_2", "robot_0"]


class MaskAudit(VecEnvWrapper):
    """Counts the actions chosen against the mask of the step they were chosen for."""

    def __init__(self, venv):
        super().__init__(venv)
        self.chosen = self.illegal = self.forbidden = 0

    def reset(self):
        return self.venv.reset()

    def step_async(self, actions):
        masks = self.venv.action_masks()
        self.chosen += len(actions)
        self.illegal += int((~masks[np.arange(len(actions)), actions]).sum())
        self.forbidden += int((~masks).sum())
        self.venv.step_async(actions)

    def step_wait(self):
        return self.venv.step_wait()


def trained(algorithm, seed, audit=None):
    env = audit or TeamVecEnv(2, **WORLD)
    model = algorithm("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=seed,
                      device="cpu")  # fmt: skip
    return model.learn(384)  # two rollouts of 32 steps of 6 robots, several episodes each


def parameters(model):
    return {name: value.clone() for name, value in model.policy.state_dict().items()}


@pytest.mark.parametrize("algorithm", ["PPO", "MaskablePPO"])
def test_a_seeded_training_run_repeats(algorithm):
    import sb3_contrib
    import stable_baselines3

    cls = getattr(stable_baselines3, algorithm, None) or getattr(sb3_contrib, algorithm)
    first, second = parameters(trained(cls, 3)), parameters(trained(cls, 3))
    assert all((first[name] == second[name]).all() for name in first)


def test_maskable_ppo_never_chooses_a_forbidden_action_and_ppo_does():
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import PPO

    masked = MaskAudit(TeamVecEnv(2, **WORLD))
    trained(MaskablePPO, 0, masked)
    assert masked.chosen >= 384 and masked.forbidden > 0
    assert masked.illegal == 0
    unmasked = MaskAudit(TeamVecEnv(2, **WORLD))
    trained(PPO, 0, unmasked)
    assert unmasked.illegal > 0  # the audit does see a forbidden choice when one is made


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_worlds": 0}, "n_worlds=0: must be an integer >= 1"),
        ({"observation_form": "dict"}, "observation_form='dict': TeamVecEnv needs a vector"),
        ({"n_robots": 0}, "n_robots"),
    ],
)
def test_a_bad_argument_is_one_line_naming_it(kwargs, message):
    with pytest.raises(ValueError, match=message) as caught:
        TeamVecEnv(**{"n_worlds": 1, **WORLD, **kwargs})
    assert "\n" not in str(caught.value)
