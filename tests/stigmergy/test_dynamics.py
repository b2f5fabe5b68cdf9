"""Motion, conflicts, grabbing, dropping and delivering on hand-built worlds."""

import pytest

import stigmergy
from stigmergy.constants import Motion, encode_action
from stigmergy.counters import COUNTERS
from stigmergy.fixtures import world_from_ascii

F, L, R, G, D, S = (
    Motion.FORWARD,
    Motion.TURN_LEFT,
    Motion.TURN_RIGHT,
    Motion.GRAB,
    Motion.DROP,
    Motion.STAY,
)


def make(art, headings=None, **config):
    cfg, world = world_from_ascii(art, headings=headings, **config)
    env = stigmergy.parallel_env(config=cfg, world=world, render_mode="ansi")
    env.reset(seed=0)
    return env


def act(env, **motions):
    return env.step({robot: int(m) for robot, m in motions.items()})


def test_forward_turns_and_counters():
    env = make("""
        ######
        #>...#
        #....#
        #a..A#
        ######
    """)
    *_, infos = act(env, robot_0=F)
    assert infos["robot_0"]["moves"] == 1
    act(env, robot_0=R)
    *_, infos = act(env, robot_0=R)
    assert infos["robot_0"]["turns"] == 2
    assert env.world.state.robot_heading[0] == 4  # east turned twice clockwise = south
    assert tuple(env.world.state.robot_pos[0]) == (1, 2)


def test_walls_and_obstacles_block_and_are_counted():
    env = make("""
        #####
        #.^.#
        #a.A#
        #####
    """)
    obs, _, _, _, infos = act(env, robot_0=F)
    assert obs["robot_0"]["blocked"][0] == 1
    assert infos["robot_0"]["blocked_moves"] == 1 and infos["robot_0"]["moves"] == 0
    obs, *_ = act(env, robot_0=L)
    assert obs["robot_0"]["blocked"][0] == 0


def test_robots_block_each_other_and_never_share_a_cell():
    env = make(
        """
        #######
        #0.1..#
        #.....#
        #a...A#
        #######
    """,
        headings={0: 2, 1: 6},
    )
    # Both aim at the cell between them: exactly one gets it.
    obs, *_ = act(env, robot_0=F, robot_1=F)
    blocked = [obs["robot_0"]["blocked"][0], obs["robot_1"]["blocked"][0]]
    assert sorted(blocked) == [0, 1]
    pos = env.world.state.robot_pos
    assert tuple(pos[0]) != tuple(pos[1])
    # Now adjacent and facing each other: neither can move into the other.
    obs, *_ = act(env, robot_0=F, robot_1=F)
    assert obs["robot_0"]["blocked"][0] == 1 and obs["robot_1"]["blocked"][0] == 1


def test_conflicts_are_settled_by_the_seed_alone():
    art = """
        #######
        #0.1..#
        #.....#
        #a...A#
        #######
    """

    def winner(seed):
        cfg, world = world_from_ascii(art, headings={0: 2, 1: 6})
        env = stigmergy.parallel_env(config=cfg, world=world)
        env.reset(seed=seed)
        obs, *_ = env.step({"robot_0": int(F), "robot_1": int(F)})
        return int(obs["robot_0"]["blocked"][0])

    outcomes = [winner(seed) for seed in range(40)]
    assert outcomes == [winner(seed) for seed in range(40)]
    assert 0 < sum(outcomes) < 40  # both robots win for some seeds


def test_grab_carry_and_deliver_to_the_goal():
    env = make("""
        ######
        #>a..#
        #....#
        #AAA.#
        ######
    """)
    act(env, robot_0=F)
    obs, rewards, *_ = act(env, robot_0=G)
    assert obs["robot_0"]["carrying"][0] == 1 and rewards["robot_0"] == 0
    assert env.world.state.heat.sum() == 0  # a carried resource emits no heat
    act(env, robot_0=R), act(env, robot_0=R), act(env, robot_0=F)
    obs, rewards, terminations, _, infos = act(env, robot_0=F)
    assert tuple(env.world.state.robot_pos[0]) == (3, 2)
    obs, rewards, terminations, _, infos = act(env, robot_0=D)
    assert rewards["robot_0"] == 1.0
    assert infos["robot_0"]["deliveries_a"] == 1
    assert terminations["robot_0"] and env.agents == []


def test_dropping_off_the_goal_leaves_the_resource_and_restores_its_heat():
    env = make("""
        ######
        #>a..#
        #....#
        #A...#
        ######
    """)
    heat_before = env.world.state.heat.copy()
    act(env, robot_0=F), act(env, robot_0=G)
    act(env, robot_0=F)
    obs, rewards, terminations, *_ = act(env, robot_0=D)
    assert rewards["robot_0"] == 0 and not terminations["robot_0"]
    assert obs["robot_0"]["carrying"][0] == 0
    assert env.world.state.resource_at[1, 3] >= 0
    # Lying again, one cell further east, it heats the floor as before.
    assert env.world.state.heat.sum() == pytest.approx(heat_before.sum(), rel=0.3)
    assert env.world.state.heat[1, 3] == pytest.approx(1.0)


def test_type_b_on_its_goal_is_not_delivered_before_all_of_a():
    art = """
        #######
        #v....#
        #b....#
        #B....#
        #a...A#
        #######
    """
    for staged in (False, True):
        env = make(art, collect_type_b=staged)
        act(env, robot_0=F), act(env, robot_0=G), act(env, robot_0=F)
        assert tuple(env.world.state.robot_pos[0]) == (3, 1)  # on goal B
        obs, rewards, *_ = act(env, robot_0=D)
        assert rewards["robot_0"] == 0 and obs["robot_0"]["stage"][0] == 0
        assert env.world.state.resource_at[3, 1] >= 0  # left lying on the goal


def test_staged_collection_makes_b_a_target_after_all_of_a():
    art = """
        #######
        #v....#
        #a....#
        #A....#
        #b....#
        #B....#
        #######
    """
    env = make(art, collect_type_b=True)
    act(env, robot_0=F), act(env, robot_0=G), act(env, robot_0=F)
    obs, rewards, terminations, *_ = act(env, robot_0=D)
    assert rewards["robot_0"] == 1 and not terminations["robot_0"]
    assert obs["robot_0"]["stage"][0] == 1
    act(env, robot_0=F), act(env, robot_0=G), act(env, robot_0=F)
    obs, rewards, terminations, _, infos = act(env, robot_0=D)
    assert rewards["robot_0"] == 1 and terminations["robot_0"]
    assert infos["robot_0"]["deliveries_a"] == 1 and infos["robot_0"]["deliveries_b"] == 1
    # Without staging the same world ends at the first delivery.
    env = make(art)
    act(env, robot_0=F), act(env, robot_0=G), act(env, robot_0=F)
    *_, terminations, _, _ = act(env, robot_0=D)
    assert terminations["robot_0"]


def test_deposit_level_chooses_the_amount():
    env = make(
        """
        #####
        #>..#
        #a.A#
        #####
    """,
        n_deposit_levels=4,
        deposit_unit=0.5,
        diffusion_rate=0.0,
        evaporation_rate=0.0,
    )
    env.step({"robot_0": encode_action(S, 3)})
    assert env.pheromone_fields()[0, 0, 0] == pytest.approx(1.5)
    env.step({"robot_0": (int(S), 2)})  # the pair form
    assert env.pheromone_fields()[0, 0, 0] == pytest.approx(2.5)


def test_truncation_at_max_cycles():
    env = make(
        """
        #####
        #>..#
        #a.A#
        #####
    """,
        max_cycles=3,
    )
    for _ in range(2):
        *_, truncations, _ = act(env, robot_0=S)
        assert not truncations["robot_0"]
    *_, truncations, _ = act(env, robot_0=S)
    assert truncations["robot_0"] and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        act(env, robot_0=S)
    # Three stays, all within two cells of the goal: nothing else was counted.
    counts = dict(zip(COUNTERS, env.world.state.counters[0].tolist(), strict=True))
    assert counts == dict.fromkeys(COUNTERS, 0) | {"waits": 3, "near_goal": 3}
