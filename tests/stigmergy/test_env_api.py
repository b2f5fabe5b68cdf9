"""PettingZoo's own API tests, determinism and bad input."""

import functools
import random
import types
import warnings

import numpy as np
import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
)

import stigmergy

WORLDS = {
    "one robot": {},
    "eight robots": {"n_robots": 8},
    "30x80 grid": {"width": 80, "height": 30},
    "no obstacles": {"n_obstacles": 0},
    "clustered": {"layout": "clustered", "n_robots": 3},
}


@pytest.fixture(params=list(WORLDS), ids=list(WORLDS))
def world(request):
    return WORLDS[request.param]


def test_pettingzoo_api_tests_pass_with_warnings_as_errors(world):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(stigmergy.parallel_env(**world), num_cycles=300)
        api_test(stigmergy.env(**world), num_cycles=100)
        parallel_seed_test(functools.partial(stigmergy.parallel_env, **world), num_cycles=100)
        seed_test(functools.partial(stigmergy.env, **world), num_cycles=50)
        module = types.SimpleNamespace(
            parallel_env=functools.partial(stigmergy.parallel_env, **world),
            env=functools.partial(stigmergy.env, **world),
        )
        max_cycles_test(module)


def test_render_test_passes_for_every_render_mode(world, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    render_test(functools.partial(stigmergy.env, **world))


def test_agent_ids_and_spaces():
    env = stigmergy.parallel_env(n_robots=3)
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2"]
    assert env.action_space("robot_1") is env.action_space("robot_1")
    assert env.action_space("robot_0").n == 6 * env.config.n_deposit_levels
    with pytest.raises(KeyError, match="robot_7"):
        env.observation_space("robot_7")


def rollout(env, seed, steps, action_seed=123):
    rng = np.random.default_rng(action_seed)
    trace = []
    observations, infos = env.reset(seed=seed)
    trace.append((observations, infos))
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        trace.append(env.step(actions))
    return trace


def assert_same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            assert_same(a[key], b[key])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


def test_same_seed_and_actions_give_identical_episodes_for_1000_steps():
    first = rollout(stigmergy.parallel_env(n_robots=4), seed=11, steps=1000)
    second = rollout(stigmergy.parallel_env(n_robots=4), seed=11, steps=1000)
    assert len(first) == 1001
    assert_same(first, second)


def test_different_seeds_give_different_worlds():
    env = stigmergy.parallel_env()
    env.reset(seed=1)
    one = env.state()
    env.reset(seed=2)
    assert not np.array_equal(one, env.state())


def test_reset_without_seed_continues_the_stream():
    a, b = stigmergy.parallel_env(), stigmergy.parallel_env()
    a.reset(seed=5), b.reset(seed=5)
    a.reset(), b.reset()
    np.testing.assert_array_equal(a.state(), b.state())
    first = a.state()
    a.reset()
    assert not np.array_equal(first, a.state())
    c = stigmergy.parallel_env()
    c.reset(seed=5)
    np.testing.assert_array_equal(c.state(), stigmergy_state(5))


def stigmergy_state(seed):
    env = stigmergy.parallel_env()
    env.reset(seed=seed)
    return env.state()


def test_global_random_states_are_untouched():
    np_state, py_state = np.random.get_state(), random.getstate()  # noqa: NPY002
    rollout(stigmergy.parallel_env(n_robots=3), seed=0, steps=200)
    rollout(stigmergy.parallel_env(n_robots=3, render_mode="ansi"), seed=None, steps=20)
    after = np.random.get_state()  # noqa: NPY002
    assert np_state[0] == after[0] and np.array_equal(np_state[1], after[1])
    assert random.getstate() == py_state


@pytest.mark.parametrize("form", ["dict", "flat"])
def test_observations_never_share_memory_with_internal_state(form):
    env = stigmergy.parallel_env(n_robots=2, observation_form=form)
    observations, _ = env.reset(seed=0)
    observations, *_ = env.step({"robot_0": 1, "robot_1": 7})
    state = env.world.state
    internal = [value for value in vars(state).values() if isinstance(value, np.ndarray)]
    arrays = [observations["robot_0"]] if form == "flat" else list(observations["robot_0"].values())
    for array in arrays:
        for buffer in internal:
            assert not np.shares_memory(array, buffer)
    before = state.pheromone.copy()
    for array in arrays:
        array[...] = 99
    np.testing.assert_array_equal(state.pheromone, before)


def test_flat_observation_matches_the_dict_in_order():
    a = stigmergy.parallel_env(observation_form="flat")
    b = stigmergy.parallel_env()
    flat, _ = a.reset(seed=3)
    nested, _ = b.reset(seed=3)
    from stigmergy.spaces import OBSERVATION_KEYS

    expected = np.concatenate([nested["robot_0"][k].ravel() for k in OBSERVATION_KEYS])
    np.testing.assert_allclose(flat["robot_0"], expected.astype(np.float32))
    assert a.observation_space("robot_0").contains(flat["robot_0"])


# -- bad input -----------------------------------------------------------------------


def live_env():
    env = stigmergy.parallel_env(n_robots=2)
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    ("actions", "error", "fragment"),
    [
        ({"robot_0": 99}, ValueError, "outside"),
        ({"robot_0": -1}, ValueError, "outside"),
        ({"robot_0": (1, 9)}, ValueError, "outside"),
        ({"robot_0": 1.5}, ValueError, "integers"),
        ({"robot_0": "forward"}, ValueError, "integers"),
        ({"robot_0": (1, 2, 3)}, ValueError, "pairs"),
        ({"robot_9": 1}, KeyError, "unknown robot 'robot_9'"),
    ],
)
def test_bad_actions_are_named_and_the_env_stays_usable(actions, error, fragment):
    env = live_env()
    before = env.state().copy()
    with pytest.raises(error, match=fragment):
        env.step(actions)
    np.testing.assert_array_equal(env.state(), before)
    assert env.world.state.step == 0
    env.step({"robot_0": 1, "robot_1": 1})
    assert env.world.state.step == 1


def test_stepping_before_reset_is_an_error():
    env = stigmergy.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"robot_0": 0})
    with pytest.raises(RuntimeError, match="reset"):
        env.state()


def test_acting_for_a_finished_robot_is_an_error():
    env = stigmergy.parallel_env(max_cycles=1)
    env.reset(seed=0)
    env.step({"robot_0": 0})
    with pytest.raises(RuntimeError, match="over"):
        env.step({"robot_0": 0})
    env.reset(seed=0)
    env.step({"robot_0": 0})


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="unknown world parameter 'n_robot'"):
        stigmergy.parallel_env(n_robot=2)
    with pytest.raises(ValueError, match="render_mode"):
        stigmergy.parallel_env(render_mode="hologram")
    with pytest.raises(ValueError, match="observation_form"):
        stigmergy.parallel_env(observation_form="image")


def test_pettingzoo_registry_makes_both_forms():
    pettingzoo = pytest.importorskip("pettingzoo")
    if not hasattr(pettingzoo, "make"):
        pytest.skip("this PettingZoo has no registry")
    parallel = pettingzoo.make("parallel", stigmergy.ENV_ID, n_robots=2)
    assert parallel.possible_agents == ["robot_0", "robot_1"]
    aec = pettingzoo.make("aec", stigmergy.ENV_ID, max_cycles=7)
    aec.reset(seed=0)
    assert aec.unwrapped.config.max_cycles == 7


def test_a_team_may_mix_action_ids_and_pairs():
    env = stigmergy.parallel_env(n_robots=3, n_deposit_levels=2)
    env.reset(seed=0)
    env.step({"robot_0": 7, "robot_1": np.array([3, 1]), "robot_2": (2, 0)})
    state = env.world.state
    assert state.counters[1, 1] == 1 and state.counters[2, 1] == 1  # both turned
    fields = env.pheromone_fields()
    assert fields[0].sum() > 0 and fields[1].sum() > 0 and fields[2].sum() == 0


def test_the_knowledge_is_an_attribute_of_every_form_not_an_info():
    import gymnasium

    from stigmergy.knowledge import Knowledge

    config = stigmergy.ForagingConfig(n_robots=1, n_type_a=7)
    parallel, batched = stigmergy.parallel_env(config=config), stigmergy.batched_env(config=config)
    single = gymnasium.make(stigmergy.ENV_ID, config=config)
    infos = [
        parallel.reset(seed=1)[1]["robot_0"],
        batched.reset(seed=1)[1],
        single.reset(seed=1)[1],
    ]
    assert all("n_targets" not in info and "knowledge" not in info for info in infos)
    expected = Knowledge.from_config(config)
    assert parallel.knowledge == batched.knowledge == expected and expected.n_targets == 7
    assert single.get_wrapper_attr("knowledge") == expected
