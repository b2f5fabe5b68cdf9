"""The vector env: B worlds stepped in one compiled call are B batched envs, robot for
robot, through autoresets; Gymnasium's conventions for spaces, seeds, final
observations and entry points; its buffers; and one-line refusals."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import stigmergy
from stigmergy.forms import encode
from stigmergy.vector import VectorForagingEnv, world_seeds

WORLD = dict(width=14, height=14, n_robots=3, n_obstacles=1, n_type_a=3, n_type_b=1,
             goal_length=3, max_cycles=25)  # fmt: skip
B = 3


def per_world(values, n=WORLD["n_robots"]):
    """``(B · n, …)`` → ``(B, n, …)``."""
    return values.reshape(B, n, *values.shape[1:])


@pytest.fixture(scope="module")
def vector():
    env = VectorForagingEnv(B, **WORLD)
    yield env
    env.close()


#: The realism knobs on: drifting odometry and robots that fail.
REALISTIC = WORLD | {"odometry_drift": 0.2, "failure_fraction": 0.5, "failure_window": 20}
#: Every pheromone window read with noise.
NOISY = WORLD | {"pheromone_noise": 0.3}


@pytest.mark.parametrize(
    "world", [WORLD, REALISTIC, NOISY], ids=["ideal", "drift-and-failures", "pheromone-noise"]
)
def test_each_world_is_a_batched_env_through_its_autoresets(world):
    """World b follows a batched env reset with world_seeds(seed, B)[b], then reset
    without a seed at each end; the final observation and info are that env's last."""
    vector = VectorForagingEnv(B, **world)
    obs, infos = vector.reset(seed=7)
    batched = [stigmergy.batched_env(**world) for _ in range(B)]
    last = [env.reset(seed=s) for env, s in zip(batched, world_seeds(7, B), strict=True)]
    rng = np.random.default_rng(3)
    ends = 0
    for step in range(60):  # max_cycles 25: every world ends twice
        for b in range(B):
            for key, value in last[b][0].items():
                assert np.array_equal(per_world(obs[key])[b], value), (step, b, key)
            assert np.array_equal(per_world(infos["counters"])[b], last[b][1]["counters"])
        actions = rng.integers(0, vector.n_actions, size=(B, WORLD["n_robots"]))
        obs, rewards, terminated, truncated, infos = vector.step(actions)
        for b in range(B):
            o, r, term, trunc, info = batched[b].step(actions[b])
            assert np.array_equal(per_world(rewards)[b], r)
            assert np.array_equal(per_world(terminated)[b], term)
            assert np.array_equal(per_world(truncated)[b], trunc)
            rows = range(b * WORLD["n_robots"], (b + 1) * WORLD["n_robots"])
            if term.any() or trunc.any():
                ends += 1
                assert all(infos["_final_obs"][k] and infos["_final_info"][k] for k in rows)
                for i, k in enumerate(rows):
                    for key, value in o.items():
                        assert np.array_equal(infos["final_obs"][k][key], value[i])
                    assert np.array_equal(infos["final_info"][k]["counters"], info["counters"][i])
                last[b] = batched[b].reset()
            else:
                assert "_final_obs" not in infos or not any(infos["_final_obs"][k] for k in rows)
                last[b] = (o, info)
    assert ends == 2 * B


def test_reset_with_one_seed_repeats_and_seeds_worlds_apart(vector):
    first, _ = vector.reset(seed=11)
    first = {key: value.copy() for key, value in first.items()}
    again, _ = vector.reset(seed=11)
    assert all(np.array_equal(first[key], again[key]) for key in first)
    positions = [tuple(map(tuple, per_world(first["laser"])[b].tolist())) for b in range(B)]
    other, _ = vector.reset(seed=[5, 5, 5])  # one seed per world: three equal worlds
    assert all(np.array_equal(per_world(other["thermal"])[b], per_world(other["thermal"])[0])
               for b in range(B))  # fmt: skip
    assert len(set(positions)) > 1 or not np.array_equal(first["thermal"], other["thermal"])


def test_step_returns_the_same_buffers_without_a_copy(vector):
    torch = pytest.importorskip("torch")
    obs, _ = vector.reset(seed=1)
    actions = np.zeros(vector.num_envs, dtype=np.int64)
    again, rewards, *_ = vector.step(actions)
    assert all(again[key] is obs[key] for key in obs)
    tensor = torch.from_numpy(obs["pheromone_own"])
    vector.step(actions + 4)  # deposit level 0, turn: fields change in the same memory
    assert np.shares_memory(tensor.numpy(), obs["pheromone_own"])
    assert vector.step(actions)[1] is rewards


def test_spaces_are_batches_of_one_robot(vector):
    single = stigmergy.batched_env(**WORLD)
    assert vector.num_envs == B * WORLD["n_robots"]
    assert vector.single_action_space == single.action_space
    assert vector.single_observation_space == single.observation_space
    obs, _ = vector.reset(seed=2)
    assert vector.observation_space.contains(obs)
    assert vector.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP


def test_masks_are_each_worlds_masks():
    env = VectorForagingEnv(B, action_masks=True, **WORLD)
    obs, _ = env.reset(seed=4)
    batched = [stigmergy.batched_env(**WORLD) for _ in range(B)]
    for env_b, seed in zip(batched, world_seeds(4, B), strict=True):
        env_b.reset(seed=seed)
    rng = np.random.default_rng(0)
    for _ in range(20):
        expected = np.concatenate([env_b.action_mask() for env_b in batched])
        assert np.array_equal(obs["action_mask"], expected)
        assert np.array_equal(env.action_masks(), expected.astype(bool))
        actions = rng.integers(0, env.n_actions, size=env.num_envs)
        obs, *_ = env.step(actions)
        for b, env_b in enumerate(batched):
            env_b.step(per_world(actions)[b])


def test_a_vector_form_is_the_dict_encoded():
    flat = VectorForagingEnv(B, observation_form="flat", action_masks=True, **WORLD)
    plain = VectorForagingEnv(B, **WORLD)
    vectors, infos = flat.reset(seed=9)
    readings, _ = plain.reset(seed=9)
    space = stigmergy.batched_env(observation_form="flat", **WORLD).observation_space
    assert flat.single_observation_space == space
    assert vectors.shape == (B * WORLD["n_robots"], space.shape[0])
    assert np.array_equal(vectors, encode("flat", readings, plain._template._readings))
    assert infos["action_mask"].shape == (flat.num_envs, flat.n_actions)


def test_make_vec_gives_the_vector_env():
    env = gymnasium.make_vec("stigmergy/Foraging-v0", num_envs=2,
                             vectorization_mode="vector_entry_point", **WORLD)  # fmt: skip
    assert isinstance(env, VectorForagingEnv)
    assert (env.num_worlds, env.num_envs) == (2, 2 * WORLD["n_robots"])
    assert env.config.max_cycles == WORLD["max_cycles"]
    default = gymnasium.make_vec("stigmergy/Foraging-v0", num_envs=2,
                                 vectorization_mode="vector_entry_point", width=14, height=14,
                                 n_obstacles=0)  # fmt: skip
    assert default.config.max_cycles == stigmergy.ForagingConfig().max_cycles


def test_bad_actions_are_one_line_and_change_nothing(vector):
    obs, _ = vector.reset(seed=3)
    before = {key: value.copy() for key, value in obs.items()}
    actions = np.zeros(vector.num_envs, dtype=np.int64)
    actions[4] = 99
    with pytest.raises(ValueError, match=r"^action 99 of robot 1 of world 1 \(sub-env 4\) is "
                                         r"outside Discrete\(24\)"):  # fmt: skip
        vector.step(actions)
    with pytest.raises(ValueError, match=r"shape \(9,\) or \(3, 3\); got shape \(4,\)"):
        vector.step(np.zeros(4, dtype=np.int64))
    with pytest.raises(ValueError, match="integer action ids; got dtype float64"):
        vector.step(np.zeros(vector.num_envs))
    assert all(np.array_equal(obs[key], before[key]) for key in obs)


def test_ids_below_zero_or_past_int64_are_refused_in_the_kernel(vector):
    """The kernel checks every id before any world moves: a negative id, and an unsigned
    one that wraps to a negative int64, are named as given."""
    obs, _ = vector.reset(seed=4)
    before = {key: value.copy() for key, value in obs.items()}
    actions = np.zeros(vector.num_envs, dtype=np.int64)
    actions[2] = -1
    with pytest.raises(ValueError, match=r"^action -1 of robot 2 of world 0 \(sub-env 2\)"):
        vector.step(actions)
    huge = np.zeros(vector.num_envs, dtype=np.uint64)
    huge[7] = 2**63
    with pytest.raises(ValueError, match=rf"^action {2**63} of robot 1 of world 2 \(sub-env 7\)"):
        vector.step(huge)
    assert all(np.array_equal(obs[key], before[key]) for key in obs)
    assert vector.step(np.ones(vector.num_envs, dtype=np.int32))[0] is obs  # the same buffers


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"num_worlds": 0}, r"num_worlds=0: must be an integer >= 1"),
        ({"num_worlds": 2.5}, r"num_worlds=2.5: must be an integer >= 1"),
        ({"num_worlds": 2, "threads": 0}, r"threads=0: must be an integer >= 1"),
        ({"num_worlds": 2, "pheromone_storage": "tiled"}, r"dense pheromone fields"),
        ({"num_worlds": 2, "width": -1}, r"width"),
    ],
)
def test_bad_arguments_are_one_line(keywords, message):
    with pytest.raises(ValueError, match=message):
        VectorForagingEnv(**(dict(WORLD) | keywords))


def test_bad_seeds_are_one_line(vector):
    with pytest.raises(ValueError, match="a list of 2 seeds for 3 worlds"):
        vector.reset(seed=[1, 2])
    with pytest.raises(ValueError, match=r"seed=-1: must be a non-negative integer"):
        vector.reset(seed=-1)


def test_stepping_before_reset_is_refused():
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        VectorForagingEnv(1, **WORLD).step(np.zeros(3, dtype=np.int64))


def test_without_autoreset_an_ended_world_waits_for_reset_worlds():
    env = VectorForagingEnv(B, autoreset=False, **WORLD)
    assert env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.DISABLED
    env.reset(seed=[1, 2, 3])
    actions = np.zeros(env.num_envs, dtype=np.int64)
    for _ in range(WORLD["max_cycles"]):
        _, _, _, truncated, infos = env.step(actions)
    assert truncated.all() and "final_obs" not in infos
    with pytest.raises(RuntimeError, match=r"the episode of world 0 is over; reset it"):
        env.step(actions)
    which = np.array([True, False, True])
    observations, infos = env.reset_worlds(which)
    assert per_world(infos["step"]).tolist() == [[0] * 3, [25] * 3, [0] * 3]
    reference = stigmergy.batched_env(**WORLD)
    reference.reset(seed=1)
    for _ in range(WORLD["max_cycles"]):
        reference.step(actions[:3])
    first, _ = reference.reset()  # world 0's next episode, from its own stream
    assert all(np.array_equal(per_world(observations[key])[0], first[key]) for key in first)
    with pytest.raises(RuntimeError, match="world 1 is over"):
        env.step(actions)
    env.reset_worlds(~which)
    env.step(actions)
    with pytest.raises(ValueError, match=r"which must be a \(3,\) bool mask"):
        env.reset_worlds([1, 0, 1])
