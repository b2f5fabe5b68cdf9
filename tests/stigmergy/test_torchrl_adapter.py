"""The vector env in TorchRL: its specs hold for what it returns, the robots form the
group "agents", a world that ends waits for TorchRL's partial reset, and each world is
the vector env's world."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from torchrl.envs.utils import check_env_specs  # noqa: E402

import stigmergy  # noqa: E402
from stigmergy.vector import VectorForagingEnv  # noqa: E402

WORLD = dict(n_robots=3, width=12, height=12, n_obstacles=0, n_type_a=2, n_type_b=0,
             goal_length=3, max_cycles=15)  # fmt: skip


def test_its_specs_hold_for_what_it_returns():
    check_env_specs(stigmergy.torchrl_env(2, **WORLD), seed=0)


def test_a_rollout_gives_each_worlds_team_and_resets_the_ended_worlds():
    env = stigmergy.torchrl_env(2, **WORLD)
    env.set_seed(5)
    rollout = env.rollout(40, break_when_any_done=False)
    assert rollout.batch_size == (2, 40)
    assert rollout["agents", "observation"].shape[:3] == (2, 40, 3)
    assert rollout["agents", "action"].shape == (2, 40, 3)
    done = rollout["next", "done"].squeeze(-1)
    assert done[:, 14].all() and done[:, 29].all() and int(done.sum()) == 4  # every 15 steps
    # After an end the next episode starts: its first observation is the world's reset.
    vector = VectorForagingEnv(2, observation_form="flat", **WORLD)
    first, _ = vector.reset(seed=5)
    np.testing.assert_array_equal(
        rollout["agents", "observation"][:, 0].reshape(6, -1).numpy(), first
    )
    masks = rollout["agents", "action_mask"]
    chosen = rollout["agents", "action"]
    assert masks.dtype == torch.bool and masks.any(-1).all()
    assert chosen.max() < env.n_actions


def test_a_bad_form_is_one_line():
    with pytest.raises(ValueError, match="the TorchRL env needs a vector form"):
        stigmergy.torchrl_env(1, observation_form="dict", **WORLD)
