"""The batched env: its contract, and the PettingZoo env as a per-robot view of it."""

import numpy as np
import pytest

import stigmergy
from stigmergy.counters import COUNTERS
from stigmergy.knowledge import Knowledge
from stigmergy.spaces import OBSERVATION_KEYS

# Small worlds where random robots deliver within the horizon (goals span a wall), so
# whole episodes end both ways: terminated and truncated.
TINY = dict(width=5, height=5, n_type_a=1, n_type_b=1, n_obstacles=0, goal_length=5,
            max_cycles=250)  # fmt: skip
STAGED = dict(width=6, height=6, n_type_a=1, n_type_b=1, n_obstacles=1, obstacle_size=1,
              goal_length=6, collect_type_b=True, n_deposit_levels=3, max_cycles=250)  # fmt: skip
PAPER_SHORT = dict(max_cycles=60)

CASES = [
    pytest.param(TINY, 1, "fast", {}, id="tiny-1-fast"),
    pytest.param(TINY, 9, "fast", {}, id="tiny-9-fast"),
    pytest.param(TINY, 9, "reference", {}, id="tiny-9-reference"),
    pytest.param(STAGED, 1, "reference", {"action_masks": True}, id="staged-1-ref-masks"),
    pytest.param(STAGED, 8, "fast", {"action_masks": True}, id="staged-8-fast-masks"),
    pytest.param(
        STAGED,
        8,
        "fast",
        {"observation_form": "normalised", "action_masks": True},
        id="staged-8-normalised-masks",
    ),  # fmt: skip
    pytest.param(PAPER_SHORT, 20, "fast", {}, id="paper-20-fast"),
    pytest.param(PAPER_SHORT, 1, "reference", {"observation_form": "flat"}, id="paper-1-flat"),
]


def _batched_episode(kwargs: dict, seed: int) -> list[tuple]:
    """Every step's (observations, rewards, terminated, truncated, info) of the batched env,
    reset included (as a step without rewards), driven by actions drawn from ``seed``."""
    env = stigmergy.batched_env(**kwargs)
    observations, info = env.reset(seed=seed)
    trajectory = [(observations, None, None, None, info)]
    rng = np.random.default_rng(seed)
    while not env.episode_over:
        actions = rng.integers(env.n_actions, size=env.n_robots)
        trajectory.append(env.step(actions))
    return trajectory


def _pettingzoo_episode(kwargs: dict, seed: int) -> list[tuple]:
    """The same episode through the PettingZoo env, each step restacked into arrays."""
    env = stigmergy.parallel_env(**kwargs)
    robots = env.possible_agents
    observations, infos = env.reset(seed=seed)
    trajectory = [(_stack(observations, robots), None, None, None, _stack_infos(infos, robots))]
    n_actions = env.action_space(robots[0]).n
    rng = np.random.default_rng(seed)
    while env.agents:
        actions = rng.integers(n_actions, size=len(robots))
        observations, rewards, terminations, truncations, infos = env.step(
            dict(zip(robots, actions.tolist(), strict=True))
        )
        assert all(type(r) is float for r in rewards.values())
        assert all(type(t) is bool for t in (*terminations.values(), *truncations.values()))
        trajectory.append(
            (
                _stack(observations, robots),
                np.array([rewards[r] for r in robots], dtype=np.float32),
                np.array([terminations[r] for r in robots]),
                np.array([truncations[r] for r in robots]),
                _stack_infos(infos, robots),
            )
        )
    return trajectory


def _stack(observations: dict, robots: list[str]):
    first = observations[robots[0]]
    if isinstance(first, dict):
        return {key: np.stack([observations[r][key] for r in robots]) for key in first}
    return np.stack([observations[r] for r in robots])


def _stack_infos(infos: dict, robots: list[str]) -> dict:
    stacked = {
        "counters": np.array([[infos[r][name] for name in COUNTERS] for r in robots]),
        "step": np.array([infos[r]["step"] for r in robots]),
    }
    for key in infos[robots[0]]:
        if key not in (*COUNTERS, "step"):
            stacked[key] = np.stack([np.asarray(infos[r][key]) for r in robots])
    return stacked


def _assert_same(batched, stacked, what: str) -> None:
    if isinstance(batched, dict):
        assert set(batched) == set(stacked), what
        for key in batched:
            _assert_same(batched[key], stacked[key], f"{what}[{key}]")
        return
    if batched is None:
        assert stacked is None, what
        return
    if isinstance(batched, tuple):  # the knowledge, one per robot
        assert all(isinstance(k, Knowledge) for k in batched), what
        return
    assert batched.dtype == stacked.dtype, what
    np.testing.assert_array_equal(batched, stacked, err_msg=what)


@pytest.mark.parametrize(("world", "n_robots", "engine", "options"), CASES)
def test_the_pettingzoo_env_and_the_batched_env_give_the_same_episode(
    world, n_robots, engine, options
):
    kwargs = world | {"n_robots": n_robots, "engine": engine} | options
    for seed in (0, 1):
        batched = _batched_episode(kwargs, seed)
        per_robot = _pettingzoo_episode(kwargs, seed)
        assert len(batched) == len(per_robot) > 1
        for step, (b, p) in enumerate(zip(batched, per_robot, strict=True)):
            for part, name in enumerate(("observations", "rewards", "terminated", "truncated")):
                _assert_same(b[part], p[part], f"step {step} {name}")
            info = {k: v for k, v in b[4].items() if k != "knowledge"}
            _assert_same(info, p[4], f"step {step} info")
        # The observation dtypes are the Dict observation's own.
        if options.get("observation_form", "dict") == "dict":
            space = stigmergy.batched_env(**kwargs).observation_space
            for key, value in batched[-1][0].items():
                assert value.dtype == space[key].dtype, key


def test_episodes_of_the_equality_test_end_both_ways():
    """The trajectories compared above include deliveries, terminations and truncations,
    so rewards and flags are compared where they change."""
    outcomes, delivered = set(), 0.0
    for case in CASES:
        world, n_robots, engine, options = case.values
        for seed in (0, 1):
            episode = _batched_episode(world | {"n_robots": n_robots, "engine": engine}, seed)
            outcomes.add("terminated" if episode[-1][2].all() else "truncated")
            delivered += sum(step[1].sum() for step in episode[1:])
    assert outcomes == {"terminated", "truncated"}
    assert delivered > 0


def test_arrays_have_one_row_per_robot():
    env = stigmergy.batched_env(n_robots=5, width=12, height=12, n_type_a=3, n_type_b=1,
                                n_obstacles=1)  # fmt: skip
    observations, info = env.reset(seed=3)
    assert tuple(observations) == OBSERVATION_KEYS
    for key, value in observations.items():
        assert value.shape == (5, *env.observation_space[key].shape)
        assert value.dtype == env.observation_space[key].dtype
    assert info["counters"].shape == (5, len(COUNTERS))
    assert env.knowledge == Knowledge.from_config(env.config)
    keys = list(info)
    observations, rewards, terminated, truncated, info = env.step(np.full(5, 1))
    assert list(info) == keys == ["counters", "step"]
    assert rewards.shape == (5,) and rewards.dtype == np.float32
    assert terminated.shape == truncated.shape == (5,) and terminated.dtype == bool
    assert info["step"].tolist() == [1] * 5
    np.testing.assert_array_equal(info["counters"], env.world.state.counters)
    assert info["counters"] is not env.world.state.counters  # fresh, not the world's
    assert env.robot_ids == tuple(env.possible_agents) == tuple(f"robot_{i}" for i in range(5))
    assert env.observation_space is env.observation_space and env.action_space.n == env.n_actions
    assert all(env.observation_space.contains({k: v[i] for k, v in observations.items()})
               for i in range(5))  # fmt: skip
    assert env.state().shape == env.state_space.shape


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        ([0, 0, 24, 0], r"action 24 of robot 2 \(robot_2\) is outside Discrete\(24\)"),
        ([0, -1, 0, 0], r"action -1 of robot 1 \(robot_1\) is outside Discrete\(24\)"),
        ([0, 0, 0], r"shape \(4,\); got shape \(3,\)"),
        ([[0, 0, 0, 0]], r"shape \(4,\); got shape \(1, 4\)"),
        ([True, False, True, False], "integer action ids; got dtype bool"),
        ([0.0, 1.0, 2.0, 3.0], "integer action ids; got dtype float64"),
    ],
)
def test_a_bad_action_is_refused_in_one_line_naming_the_robot(actions, message):
    env = stigmergy.batched_env(n_robots=4)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message) as error:
        env.step(np.asarray(actions))
    assert "\n" not in str(error.value)
    assert env.world.state.step == 0  # refused before anything changed
    env.step(np.asarray([0, 1, 2, 23]))  # and the env goes on


def test_step_refuses_before_reset_and_after_the_episode_ends():
    env = stigmergy.batched_env(max_cycles=2)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(1, dtype=np.int64))
    env.reset(seed=0)
    env.step(np.zeros(1, dtype=np.int64))
    *_, truncated, _ = env.step(np.zeros(1, dtype=np.int64))
    assert truncated.tolist() == [True] and env.episode_over
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(np.zeros(1, dtype=np.int64))


def test_the_pettingzoo_view_shares_the_batched_world():
    env = stigmergy.parallel_env(n_robots=3)
    env.reset(seed=4)
    assert env.world is env.batched.world
    env.batched.step(np.array([1, 2, 3]))  # stepping the batched env moves the view's world
    np.testing.assert_array_equal(env.state(), env.batched.state())
