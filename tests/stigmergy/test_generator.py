import hashlib
import signal
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy import ndimage

import stigmergy
from stigmergy import ForagingConfig
from stigmergy.constants import CARDINAL_HEADINGS
from stigmergy.generator import generate_layout, is_connected


def layout(seed, **params):
    return generate_layout(ForagingConfig(**params), np.random.default_rng(seed))


# Digests of the layouts of seeds 0…39, taken before the generator was made faster: a
# change of what a seed generates changes a digest.
PINNED_LAYOUTS = {
    "paper": ({}, "626f606022926072"),
    "team": (dict(n_robots=16), "828ebb60b5388ca9"),
    "dense": (dict(width=14, height=11, n_obstacles=9, obstacle_size=2, n_type_a=3, n_type_b=1,
                   goal_length=3), "baf1d646f0098f86"),
    "lattice": (dict(width=12, height=12, n_obstacles=9, obstacle_size=2, n_type_a=2,
                     n_type_b=1, goal_length=3), "56b4f56ea81e8ba8"),
    "clustered": (dict(layout="clustered", n_robots=4), "791ff78ecf72c3c6"),
    "narrow": (dict(width=30, height=3, n_obstacles=0, n_type_a=4, n_type_b=2, goal_length=5,
                    n_robots=3), "824e60d86e1a0255"),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(PINNED_LAYOUTS))
def test_a_seed_generates_the_world_it_always_generated(name):
    params, expected = PINNED_LAYOUTS[name]
    digest = hashlib.sha256()
    for seed in range(40):
        world = layout(seed, **params)
        for array in (world.solid, world.goal, world.resource_pos, world.resource_type,
                      world.robot_pos, world.robot_heading):  # fmt: skip
            digest.update(np.ascontiguousarray(array).tobytes())
            digest.update(str(array.dtype).encode())
    assert digest.hexdigest()[:16] == expected


def test_the_connectivity_check_agrees_with_scipy_label():
    rng = np.random.default_rng(2)
    verdicts = set()
    for _ in range(300):
        height, width = rng.integers(1, 14, size=2)
        solid = rng.random((height, width)) < rng.uniform(0, 0.6)
        _, regions = ndimage.label(~solid, structure=ndimage.generate_binary_structure(2, 1))
        assert is_connected(solid) == (regions <= 1)
        verdicts.add(regions <= 1)
    assert verdicts == {True, False}


def test_same_seed_same_world_and_different_seeds_differ():
    a, b, c = layout(7), layout(7), layout(8)
    for field in ("solid", "goal", "resource_pos", "resource_type", "robot_pos", "robot_heading"):
        assert np.array_equal(getattr(a, field), getattr(b, field))
    assert not (np.array_equal(a.solid, c.solid) and np.array_equal(a.resource_pos, c.resource_pos))


def test_default_world_matches_the_paper():
    world = layout(0)
    assert world.shape == (52, 52)
    assert world.solid[[0, -1], :].all() and world.solid[:, [0, -1]].all()
    assert world.solid[1:-1, 1:-1].sum() == 2 * 16
    assert (world.goal == 1).sum() == 10 and (world.goal == 2).sum() == 10
    assert (world.resource_type == 1).sum() == 20 and (world.resource_type == 2).sum() == 10


@given(
    seed=st.integers(0, 2**32 - 1),
    width=st.integers(8, 40),
    height=st.integers(8, 40),
    n_obstacles=st.integers(0, 6),
    obstacle_size=st.integers(1, 4),
    n_robots=st.integers(1, 8),
    layout_name=st.sampled_from(["uniform", "clustered"]),
)
def test_generated_worlds_keep_their_invariants(
    seed, width, height, n_obstacles, obstacle_size, n_robots, layout_name
):
    params = dict(
        width=width,
        height=height,
        n_obstacles=n_obstacles,
        obstacle_size=obstacle_size,
        n_robots=n_robots,
        n_type_a=6,
        n_type_b=3,
        goal_length=min(width, height) // 2,
        layout=layout_name,
        n_clusters=2,
        cluster_radius=2,
    )
    try:
        config = ForagingConfig(**params)
    except ValueError:
        return  # impossible configs are rejected at build time, tested elsewhere
    world = generate_layout(config, np.random.default_rng(seed))
    solid, goal = world.solid, world.goal
    assert is_connected(solid)
    # Obstacles never cover goals; goals lie along a wall.
    assert not (solid & (goal > 0)).any()
    rows, cols = np.nonzero(goal)
    assert np.all((rows == 1) | (rows == height) | (cols == 1) | (cols == width))
    assert (goal == 1).sum() == config.goal_length == (goal == 2).sum()
    # Resources and robots on distinct free non-goal cells.
    cells = np.concatenate([world.resource_pos, world.robot_pos])
    assert len({tuple(c) for c in cells}) == len(cells)
    assert not solid[cells[:, 0], cells[:, 1]].any()
    assert not goal[cells[:, 0], cells[:, 1]].any()
    assert set(world.robot_heading.tolist()) <= set(CARDINAL_HEADINGS)


def test_clustered_layout_puts_type_a_in_patches():
    def spread(name):
        sizes = []
        for seed in range(20):
            world = layout(seed, layout=name)
            a = world.resource_pos[world.resource_type == 1]
            distance = np.abs(a[:, None, :] - a[None, :, :]).max(axis=2)
            np.fill_diagonal(distance, 10**6)
            sizes.append(distance.min(axis=1).mean())
        return np.mean(sizes)

    assert spread("clustered") < 0.5 * spread("uniform")


def test_dense_obstacles_fall_back_to_the_lattice():
    world = layout(
        3,
        width=20,
        height=20,
        n_obstacles=9,
        obstacle_size=4,
        n_type_a=3,
        n_type_b=0,
        goal_length=3,
    )
    assert world.solid[1:-1, 1:-1].sum() == 9 * 16
    assert is_connected(world.solid)


@pytest.mark.parametrize("seed", range(5))
def test_one_robot_starts_on_a_cardinal_heading(seed):
    assert layout(seed).robot_heading[0] in CARDINAL_HEADINGS


def test_a_clustered_world_too_small_for_its_resources_fails_at_once_naming_them():
    started = time.perf_counter()
    with pytest.raises(ValueError) as error:
        ForagingConfig(
            width=4, height=4, n_obstacles=0, n_type_a=8, n_type_b=0, goal_length=1,
            layout="clustered",
        )  # fmt: skip
    assert time.perf_counter() - started < 0.5
    message = str(error.value)
    for part in ("n_type_a=8", "4×4", "14 free cells", "16 needed", "layout='uniform'"):
        assert part in message


class _Timeout(Exception):
    pass


def _on_alarm(signum, frame):
    raise _Timeout


#: Small worlds of every shape validation may accept, dense ones included.
small_configs = st.fixed_dictionaries(
    {
        "n_robots": st.integers(1, 6),
        "width": st.integers(2, 9),
        "height": st.integers(2, 9),
        "n_obstacles": st.integers(0, 6),
        "obstacle_size": st.integers(1, 3),
        "n_type_a": st.integers(1, 20),
        "n_type_b": st.integers(0, 6),
        "goal_length": st.integers(1, 9),
        "layout": st.sampled_from(["uniform", "clustered"]),
        "n_clusters": st.integers(1, 8),
        "cluster_radius": st.integers(0, 3),
    }
)


@pytest.fixture(scope="module")
def compiled_reset():
    """One reset of each layout first, so that the 2 s bound below times generation, not
    the first compile of the reset's kernels (a fresh checkout has no numba cache)."""
    for layout in ("uniform", "clustered"):
        stigmergy.parallel_env(
            width=9, height=9, goal_length=3, n_type_a=4, n_type_b=2, n_obstacles=2,
            obstacle_size=1, layout=layout, n_clusters=2,
        ).reset(seed=0)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(params=small_configs, seed=st.integers(0, 2**32 - 1))
def test_every_accepted_config_generates_or_fails_clearly_within_a_bound(
    compiled_reset, params, seed
):
    try:
        config = ForagingConfig(**params)
    except ValueError:
        assume(False)
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, 2.0)
    try:
        env = stigmergy.parallel_env(config=config)
        env.reset(seed=seed)
    except ValueError as error:
        assert str(error)  # a message for the user, not a bare error
    except _Timeout:
        pytest.fail(f"reset of {params} with seed {seed} took over 2 s")
    else:
        layout = env.world.layout
        assert len(layout.resource_pos) == config.n_type_a + config.n_type_b
        assert len(layout.robot_pos) == config.n_robots
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
