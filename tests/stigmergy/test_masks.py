"""Action masks mark exactly the motions that change the world (stay aside, by design)."""

import copy
import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import stigmergy
from stigmergy.constants import N_MOTIONS, Motion, encode_action
from stigmergy.dynamics import apply_motions
from stigmergy.fixtures import world_from_ascii
from stigmergy.masks import action_masks, motion_masks


def physical(state):
    """What an action can change, counters aside (a blocked move only counts)."""
    return (
        state.robot_pos.tobytes(),
        state.robot_heading.tobytes(),
        state.robot_load.tobytes(),
        state.resource_at.tobytes(),
        state.resource_status.tobytes(),
    )


def changes(state, config, robot, motion):
    """Whether ``motion`` by ``robot``, every other robot staying, changes the world."""
    trial = copy.deepcopy(state)
    motions = np.full(state.n_robots, Motion.STAY, dtype=np.int64)
    motions[robot] = motion
    apply_motions(trial, config, motions, np.random.default_rng(0))
    return physical(trial) != physical(state)


@pytest.mark.parametrize("collect_type_b", [False, True])
def test_masks_match_the_worlds_effect_along_random_episodes(collect_type_b):
    world = {"width": 5, "height": 5, "n_obstacles": 0, "n_type_a": 5, "n_type_b": 4}
    env = stigmergy.parallel_env(
        n_robots=3, goal_length=3, collect_type_b=collect_type_b, max_cycles=120, **world
    )
    seen = np.zeros((2, N_MOTIONS), dtype=np.int64)  # [masked, allowed] per motion
    for seed in range(3):
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        while env.agents:
            state, config = env.world.state, env.config
            masks = motion_masks(state, config)
            for robot in range(state.n_robots):
                for motion in Motion:
                    if motion == Motion.STAY:
                        assert masks[robot, motion]
                        continue
                    assert masks[robot, motion] == changes(state, config, robot, motion)
                    seen[int(masks[robot, motion]), motion] += 1
            # Mostly grabs and drops, so that loads come and go.
            motion = rng.choice([1, 2, 3, 4, 5, 5], size=3)
            env.step(dict(zip(env.agents, motion.tolist(), strict=True)))
    for motion in (Motion.FORWARD, Motion.GRAB, Motion.DROP):
        assert seen[0, motion] > 0 and seen[1, motion] > 0  # both cases were checked


def test_grab_drop_and_forward_masks_on_a_drawn_world():
    config, world = world_from_ascii(
        """
        #######
        #aa0.B#
        #..1..#
        #AAA..#
        #######
        """,
        headings={0: 6},  # robot 0 faces west, robot 1 north
    )
    env = stigmergy.parallel_env(config=config, world=world)
    env.reset(seed=0)
    state = env.world.state

    def step(motion):
        env.step({"robot_0": int(motion), "robot_1": int(Motion.STAY)})
        return motion_masks(state, config)

    masks = motion_masks(state, config)
    assert not masks[0, Motion.GRAB] and not masks[0, Motion.DROP]  # empty-handed, no resource
    assert not masks[1, Motion.FORWARD] and masks[0, Motion.FORWARD]  # robot 0 is ahead of 1
    masks = step(Motion.FORWARD)  # onto the first a
    assert masks[0, Motion.GRAB] and not masks[0, Motion.DROP] and masks[1, Motion.FORWARD]
    masks = step(Motion.GRAB)
    assert not masks[0, Motion.GRAB] and masks[0, Motion.DROP]  # it could leave its load here
    masks = step(Motion.FORWARD)  # onto the second a, still loaded
    assert not masks[0, Motion.GRAB] and not masks[0, Motion.DROP]  # one resource per cell
    assert not masks[0, Motion.FORWARD]  # the wall
    for motion in (Motion.TURN_LEFT, Motion.TURN_LEFT, Motion.FORWARD, Motion.FORWARD):
        masks = step(motion)
    assert state.goal[tuple(state.robot_pos[0])] == 1 and masks[0, Motion.DROP]  # delivers
    env.step({"robot_0": int(Motion.DROP), "robot_1": int(Motion.STAY)})
    assert state.counters[0, 5] == 1  # the drop the mask allowed delivered


def test_every_deposit_level_of_a_motion_shares_its_mask():
    env = stigmergy.parallel_env(
        n_robots=4, width=8, height=8, goal_length=4, n_obstacles=1, n_deposit_levels=3
    )
    env.reset(seed=1)
    state, config = env.world.state, env.config
    motions = motion_masks(state, config)
    masks = action_masks(state, config)
    assert masks.dtype == np.int8 and masks.shape == (4, N_MOTIONS * 3)
    for motion in Motion:
        for level in range(3):
            np.testing.assert_array_equal(
                masks[:, encode_action(motion, level)], motions[:, motion]
            )


@pytest.mark.parametrize("form", ["dict", "flat"])
def test_the_env_hands_out_masks_in_pettingzoos_convention(form):
    env = stigmergy.parallel_env(
        n_robots=3, width=8, height=8, n_obstacles=1, goal_length=4, observation_form=form,
        action_masks=True, max_cycles=40,
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=40)  # samples its actions through the masks
    observations, infos = env.reset(seed=3)
    rng = np.random.default_rng(0)
    while env.agents:
        expected = action_masks(env.world.state, env.config)
        for index, robot in enumerate(env.agents):
            holder = observations[robot] if form == "dict" else infos[robot]
            mask = holder["action_mask"]
            assert mask.dtype == np.int8
            np.testing.assert_array_equal(mask, expected[index])
            np.testing.assert_array_equal(env.action_mask(robot), expected[index])
            if form == "dict":
                assert env.observation_space(robot).contains(observations[robot])
                # Forward is masked exactly when the laser sees something right ahead.
                assert mask[Motion.FORWARD] == (observations[robot]["laser"][0] > 0)
        actions = {r: int(rng.integers(env.action_space(r).n)) for r in env.agents}
        observations, _, _, _, infos = env.step(actions)


def test_masks_are_off_unless_asked_for():
    env = stigmergy.parallel_env(n_robots=2, width=8, height=8, n_obstacles=1, goal_length=4)
    observations, infos = env.reset(seed=0)
    assert "action_mask" not in observations["robot_0"] and "action_mask" not in infos["robot_0"]
    assert "action_mask" not in env.observation_space("robot_0").spaces
