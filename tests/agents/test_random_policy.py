"""The random baseline: uniform draws from its own generator, kept to the action masks."""

import numpy as np

import agents
import stigmergy


def test_random_draws_only_actions_the_mask_allows_and_all_of_them():
    env = stigmergy.parallel_env(
        n_robots=3, width=6, height=6, n_obstacles=0, goal_length=3, n_type_a=8, n_type_b=0,
        action_masks=True, max_cycles=300,
    )  # fmt: skip
    observations, infos = env.reset(seed=0)
    policies = {}
    for index, robot in enumerate(env.possible_agents):
        policies[robot] = agents.make("random")
        policies[robot].reset(robot, env.observation_space(robot), env.action_space(robot),
                              np.random.default_rng(index), env.knowledge)  # fmt: skip
    drawn_when_allowed = np.zeros(env.action_space("robot_0").n, dtype=np.int64)
    while env.agents:
        actions = {}
        for robot in env.agents:
            mask = observations[robot]["action_mask"]
            actions[robot] = policies[robot].act(observations[robot])
            assert mask[actions[robot]] == 1
            drawn_when_allowed[actions[robot]] += 1
        observations, *_ = env.step(actions)
    assert (drawn_when_allowed > 0).all()  # every action, grab and drop included, was drawn
