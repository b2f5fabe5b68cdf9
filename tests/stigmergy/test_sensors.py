"""Sensors on hand-built worlds."""

import dataclasses

import numpy as np
import pytest

import stigmergy
from stigmergy.constants import Surface
from stigmergy.fixtures import world_from_ascii
from stigmergy.sensors import classify_colour


def observe(art, headings=None, **config):
    cfg, world = world_from_ascii(art, headings=headings, **config)
    env = stigmergy.parallel_env(config=cfg, world=world)
    observations, _ = env.reset(seed=0)
    return env, observations


NOISELESS = dict(thermal_noise=0.0, colour_noise=0.0)


def test_a_resource_behind_an_obstacle_gives_no_heat():
    open_art = """
        #########
        #.......#
        #>..a...#
        #.......#
        #A......#
        #########
    """
    shadow_art = """
        #########
        #.......#
        #>.#a...#
        #..#....#
        #A......#
        #########
    """
    _, seen = observe(open_art, **NOISELESS)
    _, hidden = observe(shadow_art, heat_radius=2, **NOISELESS)
    assert seen["robot_0"]["thermal"].sum() > 0
    # The robot's view ahead is the column at distance 1..3; the wall cell shades
    # the resource from the cells straight ahead.
    assert hidden["robot_0"]["thermal"][:, 1].sum() == 0.0


def test_two_resources_add():
    one = """
        #######
        #.....#
        #.a...#
        #.....#
        #..^..#
        #A....#
        #######
    """
    two = one.replace("#.....#\n        #..^", "#...a.#\n        #..^")
    _, a = observe(one, **NOISELESS)
    _, b = observe(two.replace("#.a...#", "#.....#"), **NOISELESS)
    _, ab = observe(two, **NOISELESS)
    np.testing.assert_allclose(
        ab["robot_0"]["thermal"], a["robot_0"]["thermal"] + b["robot_0"]["thermal"], rtol=1e-6
    )


def test_thermal_matrix_turns_with_the_heading():
    art = """
        #########
        #.......#
        #.......#
        #...a...#
        #...0...#
        #.......#
        #A......#
        #########
    """
    readings = {
        h: observe(art, headings={0: h}, **NOISELESS)[1]["robot_0"]["thermal"] for h in range(8)
    }
    # Facing the resource it lies at the near row, centre column: the hottest cell.
    north = readings[0]
    assert np.unravel_index(north.argmax(), north.shape) == (2, 1)
    # Facing east it is on the left of the near row; facing west on the right.
    assert np.unravel_index(readings[2].argmax(), (3, 3)) == (2, 0)
    assert np.unravel_index(readings[6].argmax(), (3, 3)) == (2, 2)
    # Facing north-east (diagonal) the near-left cell is the one straight north.
    assert np.unravel_index(readings[1].argmax(), (3, 3)) == (2, 0)
    # Facing south, away from it, the heat ahead is lower than facing it.
    assert readings[4].sum() < north.sum()


def test_thermal_noise_is_within_ten_percent_and_never_creates_heat():
    art = """
        ########
        #......#
        #.>..a.#
        #A.....#
        ########
    """
    _, clean = observe(art, **NOISELESS)
    cfg, world = world_from_ascii(art, colour_noise=0.0)
    env = stigmergy.parallel_env(config=cfg, world=world)
    for seed in range(20):
        noisy, _ = env.reset(seed=seed)
        ratio = noisy["robot_0"]["thermal"] / np.where(
            clean["robot_0"]["thermal"] > 0, clean["robot_0"]["thermal"], 1
        )
        assert np.all((ratio >= 0.9 - 1e-6) & (ratio <= 1.1 + 1e-6))
        assert np.all(noisy["robot_0"]["thermal"][clean["robot_0"]["thermal"] == 0] == 0)


@pytest.mark.parametrize(("gap", "expected"), [(0, 0), (1, 1), (3, 3), (6, 6), (9, 6)])
def test_laser_reads_free_cells_ahead_up_to_six(gap, expected):
    art = f"""
        #{"." * 12}#
        #>{"." * gap}#{"." * (10 - gap)}#
        #A{"." * 10}a#
        #{"." * 12}#
    """.replace(f"#>{'.' * gap}#{'.' * (10 - gap)}#", f"#>{'.' * gap}#{'.' * (10 - gap)}#")
    if gap >= 11:
        pytest.skip()
    border = "#" * 14
    art = "\n".join([border] + [line.strip() for line in art.strip().splitlines()] + [border])
    _, obs = observe(art)
    assert obs["robot_0"]["laser"][0] == expected


def test_laser_sees_other_robots_and_diagonals():
    art = """
        #########
        #0...1..#
        #.......#
        #.......#
        #..a...A#
        #########
    """
    _, obs = observe(art, headings={0: 2, 1: 3})
    assert obs["robot_0"]["laser"][0] == 3  # robot_1 is four cells east
    assert obs["robot_1"]["laser"][0] == 2  # south-east diagonal: (2,6),(3,7) free, wall at (4,8)


def test_colour_readings_classify_every_surface():
    art = """
        #######
        #a.b..#
        #.0123#
        #A...B#
        #######
    """
    cfg, world = world_from_ascii(art)
    # Stand the robots on a type A, a type B, goal A and goal B.
    on_items = dataclasses.replace(world, robot_pos=np.array([[1, 1], [1, 3], [3, 1], [3, 5]]))
    env = stigmergy.parallel_env(config=cfg, world=on_items)
    expected = [Surface.TYPE_A, Surface.TYPE_B, Surface.GOAL_A, Surface.GOAL_B]
    for seed in range(50):
        obs, _ = env.reset(seed=seed)
        got = [int(classify_colour(obs[f"robot_{i}"]["colour"])) for i in range(4)]
        assert got == expected


def test_classify_colour_of_bare_floor():
    assert classify_colour(np.array([0.2, 0.1])) == Surface.FLOOR
    assert classify_colour(np.zeros((3, 2))).tolist() == [Surface.FLOOR] * 3


def test_pheromone_window_holds_own_and_others_fields():
    art = """
        #######
        #.....#
        #.0.1.#
        #.....#
        #a...A#
        #######
    """
    cfg, world = world_from_ascii(
        art, headings={0: 2, 1: 2}, diffusion_rate=0.0, evaporation_rate=0.0
    )
    env = stigmergy.parallel_env(config=cfg, world=world)
    env.reset(seed=0)
    obs, *_ = env.step({"robot_0": (0, 3), "robot_1": (0, 1)})
    own0, others0 = obs["robot_0"]["pheromone_own"], obs["robot_0"]["pheromone_others"]
    assert own0[1, 1] == 3.0 and own0.sum() == 3.0  # its own deposit, at the centre
    assert others0.sum() == 0.0  # robot_1 is two cells away, outside the 3×3 window
    obs, *_ = env.step({"robot_0": (1, 0)})  # step east, next to robot_1
    # Facing east: row 0 is ahead... robot_1's cell is straight ahead (row 0, column 1).
    assert obs["robot_0"]["pheromone_others"][0, 1] == 1.0
    assert obs["robot_0"]["pheromone_own"][2, 1] == 3.0  # its old cell is behind it
