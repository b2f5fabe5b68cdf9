"""Batch policies: the base class, the adapters both ways, and ``random`` drawing for a
team exactly what it draws for each robot alone."""

from __future__ import annotations

import numpy as np
import pytest

import agents
import stigmergy
from agents.batch import OneRobot, PerRobot, as_batch
from agents.random_policy import RandomPolicy
from experiments.episodes.seeds import policy_rng


def _reset_both(n: int, seed: int, **world):
    env = stigmergy.parallel_env(n_robots=n, **world)
    observations, infos = env.reset(seed=seed)
    ids = env.possible_agents
    singles = [agents.make("random") for _ in ids]
    for i, (robot, policy) in enumerate(zip(ids, singles, strict=True)):
        policy.reset(robot, env.observation_space(robot), env.action_space(robot),
                     policy_rng(seed, i), env.knowledge)  # fmt: skip
    batch = RandomPolicy()
    batch.reset(ids, env.observation_space(ids[0]), env.action_space(ids[0]),
                [policy_rng(seed, i) for i in range(n)], [env.knowledge] * len(ids))  # fmt: skip
    return env, observations, singles, batch


@pytest.mark.parametrize("levels", [1, 2, 4, 7])
def test_random_batch_draws_every_robots_own_actions(levels):
    env, observations, singles, batch = _reset_both(5, seed=11, n_deposit_levels=levels)
    rows = {key: np.stack([observations[r][key] for r in env.possible_agents])
            for key in observations["robot_0"]}  # fmt: skip
    # Past several refills of the batch's read-ahead words.
    for _ in range(3000):
        expected = [p.act(observations["robot_0"]) for p in singles]
        assert batch.act_batch(rows).tolist() == expected
    assert batch.labels() == ["random"] * 5


def test_random_batch_follows_the_action_mask_as_the_policy_does():
    env, observations, singles, batch = _reset_both(3, seed=5, action_masks=True)
    for _ in range(200):
        rows = {key: np.stack([observations[r][key] for r in env.possible_agents])
                for key in observations["robot_0"]}  # fmt: skip
        ids = env.possible_agents
        expected = [p.act(observations[r]) for p, r in zip(singles, ids, strict=True)]
        assert batch.act_batch(rows).tolist() == expected
        observations, *_ = env.step(dict(zip(env.possible_agents, expected, strict=True)))


def test_random_batch_with_another_generator_draws_in_python_the_same_values():
    env = stigmergy.parallel_env(n_robots=2)
    observations, infos = env.reset(seed=3)
    ids = env.possible_agents
    batch = RandomPolicy()
    generators = [np.random.Generator(np.random.MT19937(i)) for i in range(2)]
    twins = [np.random.Generator(np.random.MT19937(i)) for i in range(2)]
    batch.reset(ids, env.observation_space(ids[0]), env.action_space(ids[0]), generators,
                [env.knowledge] * len(ids))  # fmt: skip
    rows = {k: np.stack([observations[r][k] for r in ids]) for k in observations["robot_0"]}
    for _ in range(50):
        expected = [int(g.integers(6)) + 6 * int(g.integers(4)) for g in twins]
        assert batch.act_batch(rows).tolist() == expected


def test_per_robot_drives_its_policies_on_their_own_rows_and_names_their_labels():
    env = stigmergy.parallel_env(n_robots=3, max_cycles=50)
    observations, infos = env.reset(seed=0)
    ids = env.possible_agents
    inner = [agents.make("reactive"), agents.make("random"), agents.make("reactive")]
    twins = [agents.make("reactive"), agents.make("random"), agents.make("reactive")]
    batch = as_batch(inner)
    assert isinstance(batch, PerRobot) and as_batch(batch) is batch
    batch.reset(ids, env.observation_space(ids[0]), env.action_space(ids[0]),
                [policy_rng(0, i) for i in range(3)], [env.knowledge] * len(ids))  # fmt: skip
    for i, (robot, twin) in enumerate(zip(ids, twins, strict=True)):
        twin.reset(robot, env.observation_space(robot), env.action_space(robot),
                   policy_rng(0, i), env.knowledge)  # fmt: skip
    for _ in range(40):
        rows = {k: np.stack([observations[r][k] for r in ids]) for k in observations["robot_0"]}
        expected = [twin.act(observations[r]) for twin, r in zip(twins, ids, strict=True)]
        assert batch.act_batch(rows).tolist() == expected
        assert batch.labels() == [twin.behaviour for twin in twins]
        observations, *_ = env.step(dict(zip(ids, expected, strict=True)))
    assert "random" in batch.behaviours and len(set(batch.behaviours)) == len(batch.behaviours)


def test_per_robot_refuses_an_action_outside_the_space_and_names_the_robot():
    class Wild(agents.Policy):
        def act(self, observation):
            return 99

    env = stigmergy.parallel_env(n_robots=2)
    observations, infos = env.reset(seed=0)
    ids = env.possible_agents
    batch = PerRobot([agents.make("random"), Wild()])
    batch.reset(ids, env.observation_space(ids[0]), env.action_space(ids[0]),
                [policy_rng(0, i) for i in range(2)], [env.knowledge] * len(ids))  # fmt: skip
    rows = {k: np.stack([observations[r][k] for r in ids]) for k in observations["robot_0"]}
    with pytest.raises(ValueError, match="action 99 is outside Discrete"):
        batch.act_batch(rows)
    assert batch.current == "robot_1"


def test_a_batch_policy_class_is_a_team_spec_driving_one_robot_through_make():
    policy = agents.make("agents.random_policy:RandomPolicy")
    assert isinstance(policy, OneRobot) and policy.name == "random"
    assert isinstance(agents.make(RandomPolicy()), OneRobot)  # an instance, too
    env = stigmergy.parallel_env(n_robots=1)
    observations, infos = env.reset(seed=2)
    policy.reset("robot_0", env.observation_space("robot_0"), env.action_space("robot_0"),
                 policy_rng(2, 0), env.knowledge)  # fmt: skip
    twin = policy_rng(2, 0)
    levels = env.knowledge.n_deposit_levels
    for _ in range(30):
        expected = int(twin.integers(6)) + 6 * int(twin.integers(levels))
        assert policy.act(observations["robot_0"]) == expected
        assert policy.behaviour == "random"


def test_batched_forms_come_from_the_class_itself_not_from_a_parent():
    class Walker(agents.Policy):
        batched = "agents.random_policy:RandomPolicy"

        def act(self, observation):
            return 1

    class Runner(Walker):  # changes nothing, names no batched form of its own
        pass

    class MyRandom(RandomPolicy):  # a compiled policy is its own batched form
        name = "my_random"

    assert isinstance(agents.batched("random"), RandomPolicy)
    assert isinstance(agents.batched({"policy": "agents.random_policy:RandomPolicy"}), RandomPolicy)
    assert isinstance(agents.batched(Walker), RandomPolicy)
    assert agents.batched(Runner) is None  # no inherited twin
    assert isinstance(agents.batched(MyRandom), MyRandom)
    assert agents.batched("privileged_planner") is None


def test_reset_needs_one_generator_and_one_knowledge_per_robot():
    batch = RandomPolicy()
    with pytest.raises(ValueError, match="2 robots need 2 generators"):
        batch.reset(["robot_0", "robot_1"], None, None, [np.random.default_rng()], [{}, {}])
