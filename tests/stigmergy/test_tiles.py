"""Tiled pheromone fields hold exactly the values of the dense stack."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stigmergy
from stigmergy import kernels
from stigmergy.config import ForagingConfig, memory_estimate
from stigmergy.pheromone import PheromonePhysics, dense_field, dense_stack, summed_field
from stigmergy.tiles import TILE, TiledFields, choose_storage, read_windows
from stigmergy.world import Streams, World

NO_TOTAL = np.zeros((1, 1))
UNIT = np.float32(1.0)


def grid(rng, height, width, obstacles):
    """(H, W) solid: walls around an arena with ``obstacles`` share of obstacle cells."""
    solid = rng.random((height + 2, width + 2)) < obstacles
    solid[[0, -1], :] = solid[:, [0, -1]] = True
    return solid


class Twins:
    """The dense kernel's stack and a tiled store, stepped with the same deposits."""

    def __init__(self, solid, n, diffusion, evaporation, floor, summed):
        self.physics = PheromonePhysics(solid, diffusion, evaporation, floor)
        self.dense = np.zeros((n, *solid.shape), dtype=np.float32)
        self.spare = np.zeros_like(self.dense)
        self.live = np.ones(n, dtype=bool)
        self.tiles = TiledFields(
            n, solid.shape, self.physics.keep, self.physics.share, self.physics.flush_below
        )
        shape = solid.shape if summed else (1, 1)
        self.total_dense, self.total_tiled = np.zeros(shape), np.zeros(shape)

    def step(self, robot_pos, levels, unit=UNIT):
        p = self.physics
        kernels.deposit_and_diffuse(
            self.dense, self.spare, self.live, robot_pos, levels, unit, p.keep, p.share,
            p.flush_below, self.total_dense,
        )  # fmt: skip
        self.dense, self.spare = self.spare, self.dense
        self.tiles.advance(robot_pos, levels, unit, self.total_tiled)

    def assert_equal(self):
        np.testing.assert_array_equal(self.tiles.dense(), self.dense)
        np.testing.assert_array_equal(self.total_tiled, self.total_dense)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    height=st.integers(1, 30),
    width=st.integers(1, 30),
    n=st.integers(1, 5),
    obstacles=st.sampled_from([0.0, 0.1, 0.3]),
    diffusion=st.sampled_from([0.0, 0.05, 0.3, 1.0]),
    evaporation=st.sampled_from([0.0, 0.01, 0.2]),
    floor=st.sampled_from([0.0, 1e-4, 1e-2]),
    summed=st.booleans(),
)
def test_tiled_fields_equal_the_dense_kernel_bit_for_bit(
    seed, height, width, n, obstacles, diffusion, evaporation, floor, summed
):
    rng = np.random.default_rng(seed)
    solid = grid(rng, height, width, obstacles)
    free = np.argwhere(~solid)
    if len(free) == 0:
        return
    twins = Twins(solid, n, diffusion, evaporation, floor, summed)
    for step in range(60):
        # Robots on free cells, often next to walls and obstacles; some steps lay nothing.
        robot_pos = free[rng.integers(len(free), size=n)]
        levels = rng.integers(0, 4, size=n) * (step < 40)
        twins.step(robot_pos, levels)
        twins.assert_equal()


def test_without_evaporation_nothing_flushes_and_tiles_only_grow():
    rng = np.random.default_rng(1)
    solid = grid(rng, 40, 40, 0.05)
    free = np.argwhere(~solid)
    twins = Twins(solid, 2, 0.3, 0.0, 0.0, summed=True)
    open_tiles = []
    for step in range(150):
        levels = np.full(2, 3 if step < 5 else 0)
        twins.step(free[rng.integers(len(free), size=2)], levels)
        open_tiles.append(twins.tiles.open_tiles)
    twins.assert_equal()
    rows, cols = -(-solid.shape[0] // TILE), -(-solid.shape[1] // TILE)
    padded = np.ones((rows * TILE, cols * TILE), dtype=bool)
    padded[: solid.shape[0], : solid.shape[1]] = solid
    with_free_cells = int((~padded).reshape(rows, TILE, cols, TILE).any(axis=(1, 3)).sum())
    assert open_tiles == sorted(open_tiles) and open_tiles[-1] == 2 * with_free_cells
    # Diffusion alone conserves each field's total, in the tiles too.
    np.testing.assert_allclose(twins.tiles.dense().sum(axis=(1, 2)), 15.0, rtol=1e-4)


def test_tiles_close_when_trails_flush_and_the_store_shrinks():
    rng = np.random.default_rng(2)
    solid = grid(rng, 120, 120, 0.0)
    free = np.argwhere(~solid)
    twins = Twins(solid, 8, 0.05, 0.2, 1e-3, summed=False)
    for _ in range(80):
        twins.step(free[rng.integers(len(free), size=8)], np.full(8, 3))
    busy = twins.tiles.open_tiles, twins.tiles.nbytes
    for _ in range(80):
        twins.step(free[:8], np.zeros(8, dtype=np.int64))
    twins.assert_equal()
    assert twins.tiles.open_tiles == 0 and not twins.dense.any()
    assert busy[0] > 200 and twins.tiles.nbytes < busy[1] / 4


@pytest.mark.parametrize("trail_steps", [10, 60, 200])
def test_memory_of_the_store_is_bounded_by_its_open_tiles(trail_steps):
    rng = np.random.default_rng(trail_steps)
    solid = grid(rng, 200, 200, 0.0)
    twins = Twins(solid, 16, 0.05, 0.01, 1e-4, summed=True)
    twins.dense = twins.spare = np.zeros((16, 1, 1), dtype=np.float32)  # tiles alone
    pos = np.argwhere(~solid)[rng.choice(int((~solid).sum()), 16, replace=False)]
    heading = rng.integers(-1, 2, size=(16, 2))
    for _ in range(trail_steps):
        pos = np.clip(pos + heading, 1, 200)
        twins.tiles.advance(pos, np.ones(16, dtype=np.int64), UNIT, NO_TOTAL)
    tiles = twins.tiles
    # Two pools of TILE² float32 and two slot rows per slot, at most 4× the slots in use
    # and the free slots kept for a step's openings (2 per robot and an eighth more),
    # and the tile map.
    per_slot = 2 * (4 * TILE * TILE + 16)
    room = 4 * (tiles.count + 2 * 16 + tiles.count // 8)
    assert tiles.nbytes <= tiles.tile_map.nbytes + room * per_slot
    assert tiles.nbytes < 16 * 202 * 202 * 4 / 4  # a quarter of the dense stack
    assert tiles.open_tiles <= 16 * (trail_steps + 3) * 3  # the trails' reach, in tiles


def episode_pair(seed, **params):
    envs = [
        stigmergy.parallel_env(pheromone_storage=storage, **params)
        for storage in ("dense", "tiled")
    ]
    return envs, [env.reset(seed=seed)[0] for env in envs]


@settings(max_examples=6, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_robots=st.sampled_from([1, 3, 40]),
    radius=st.integers(0, 2),
    diffusion=st.sampled_from([0.0, 0.2]),
    evaporation=st.sampled_from([0.0, 0.05]),
)
def test_whole_episodes_observe_the_same_in_dense_and_tiled_storage(
    seed, n_robots, radius, diffusion, evaporation
):
    params = dict(
        n_robots=n_robots, width=30, height=20, n_obstacles=4, obstacle_size=3, n_type_a=6,
        n_type_b=3, goal_length=4, pheromone_radius=radius, diffusion_rate=diffusion,
        evaporation_rate=evaporation, max_cycles=250,
    )  # fmt: skip
    (dense, tiled), observations = episode_pair(seed, **params)
    assert dense.world.storage == "dense" and tiled.world.storage == "tiled"
    # 40 robots with a window wider than a cell read the others' fields from their
    # sum, fewer robots cell by cell: both paths of the sensors.
    summed = dense.world.engine.total.size > 1
    if n_robots < 40:
        assert not summed
    elif radius > 0:
        assert summed
    rng = np.random.default_rng(seed)
    n_actions = dense.action_space("robot_0").n
    while dense.agents:
        for robot, observation in observations[0].items():
            for key, value in observation.items():
                np.testing.assert_array_equal(observations[1][robot][key], value, err_msg=key)
        actions = {a: int(rng.integers(n_actions)) for a in dense.agents}
        out_dense, out_tiled = dense.step(actions), tiled.step(actions)
        assert out_dense[1:] == out_tiled[1:]
        observations = [out_dense[0], out_tiled[0]]
    np.testing.assert_array_equal(tiled.pheromone_fields(), dense.pheromone_fields())
    assert not tiled.agents


def test_dense_views_of_a_tiled_world_equal_the_stack():
    (dense, tiled), _ = episode_pair(4, n_robots=5, width=25, height=25, max_cycles=100)
    rng = np.random.default_rng(4)
    for _ in range(60):
        actions = {a: int(rng.integers(24)) for a in dense.agents}
        dense.step(actions), tiled.step(actions)
    stack, tiles = dense.world.state.pheromone, tiled.world.state.pheromone
    assert stack.any()
    np.testing.assert_array_equal(dense_stack(tiles), stack)
    assert dense_stack(stack) is stack
    for robot in range(5):
        np.testing.assert_array_equal(dense_field(tiles, robot), stack[robot])
    np.testing.assert_array_equal(summed_field(tiles), summed_field(stack))


def test_sensors_read_the_tiles_as_the_dense_kernel_reads_the_stack():
    rng = np.random.default_rng(5)
    solid = grid(rng, 33, 27, 0.1)
    free = np.argwhere(~solid)
    for summed in (False, True):
        twins = Twins(solid, 6, 0.2, 0.02, 1e-4, summed)
        for _ in range(30):
            twins.step(free[rng.integers(len(free), size=6)], rng.integers(0, 4, size=6))
        pos, heading = free[rng.choice(len(free), 6, replace=False)], rng.integers(8, size=6)
        window = stigmergy.sensors.window_offsets(2)
        expected = np.empty((2, 6, 25), dtype=np.float32)
        for i in range(6):
            rows = np.clip(pos[i, 0] + window[heading[i], :, 0], 0, solid.shape[0] - 1)
            cols = np.clip(pos[i, 1] + window[heading[i], :, 1], 0, solid.shape[1] - 1)
            expected[0, i] = twins.dense[i, rows, cols]
            if summed:
                others = np.maximum(twins.total_dense[rows, cols] - expected[0, i], 0.0)
            else:
                others = np.zeros(25)
                for f in range(6):
                    if f != i:
                        others += twins.dense[f, rows, cols]
            expected[1, i] = others
        got = np.empty_like(expected)
        t = twins.tiles
        read_windows(
            t.values, t.slots, t.count, t.tile_map, twins.total_tiled, pos, heading, window,
            solid.shape, got[0], got[1],
        )  # fmt: skip
        assert expected[1].any()
        np.testing.assert_array_equal(got, expected)


def test_storage_is_chosen_by_the_trails_reach_and_checked():
    assert choose_storage(ForagingConfig()) == "dense"  # the paper's 50×50 world
    large = ForagingConfig(n_robots=1024, width=400, height=400)
    assert choose_storage(large) == "tiled"
    assert choose_storage(large.replace(pheromone_storage="dense")) == "dense"
    assert choose_storage(ForagingConfig(pheromone_storage="tiled")) == "tiled"
    estimate = memory_estimate(large)["pheromone fields"]
    dense_bytes = memory_estimate(large.replace(pheromone_storage="dense"))["pheromone fields"]
    assert estimate < dense_bytes / 2  # a conservative reach: straight trails, 3 tiles wide
    with pytest.raises(ValueError, match=r"^pheromone_storage='sparse': must be one of auto"):
        ForagingConfig(pheromone_storage="sparse")


def test_the_reference_engine_keeps_the_dense_stack():
    streams = Streams.from_seed_sequence(np.random.SeedSequence(0))
    auto = World(ForagingConfig(n_robots=2, width=300, height=300), streams, engine="reference")
    assert auto.storage == "dense" and isinstance(auto.state.pheromone, np.ndarray)
    with pytest.raises(ValueError, match="pheromone_storage='tiled': needs engine='fast'"):
        World(ForagingConfig(pheromone_storage="tiled"), streams, engine="reference")


def test_auto_keeps_small_arenas_dense_even_for_short_episodes():
    # A 5-step episode's trails cover little of the paper's world, yet there the dense
    # step is cheaper (and the compiled episode loop needs the dense stack).
    assert choose_storage(ForagingConfig(max_cycles=5)) == "dense"
    assert choose_storage(ForagingConfig(width=150, height=150, max_cycles=5)) == "dense"
    assert choose_storage(ForagingConfig(width=400, height=400)) == "tiled"
