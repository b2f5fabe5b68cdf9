"""The compiled engine equals the numpy reference, step for step."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stigmergy
from stigmergy import kernels
from stigmergy.pheromone import PheromonePhysics, step_reference
from stigmergy.sensor_table import SENSORS

#: Keys compared to float tolerance: the sensors whose space is real-valued.
FLOATS = tuple(s.name for s in SENSORS if s.space(stigmergy.ForagingConfig()).dtype.kind == "f")


#: A 10×10 arena without obstacles, room for a crowd.
SMALL_CROWDED = dict(width=10, height=10, n_obstacles=0, n_type_a=3, n_type_b=0, goal_length=3)


def twin_envs(seed, **params):
    """The same world on both engines, reset with ``seed``."""
    fast = stigmergy.parallel_env(engine="fast", **params)
    reference = stigmergy.parallel_env(engine="reference", **params)
    fast.reset(seed=seed), reference.reset(seed=seed)
    return fast, reference


def assert_observations_match(fast, reference):
    for robot in fast:
        for key, value in fast[robot].items():
            expected = reference[robot][key]
            assert value.dtype == expected.dtype and value.shape == expected.shape, key
            if key in FLOATS:
                np.testing.assert_allclose(value, expected, rtol=1e-6, atol=1e-7, err_msg=key)
            else:
                np.testing.assert_array_equal(value, expected, err_msg=key)


@settings(max_examples=10, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_robots=st.sampled_from([1, 2, 5, 16]),
    layout=st.sampled_from(["uniform", "clustered"]),
    n_obstacles=st.integers(0, 6),
    collect_type_b=st.booleans(),
    radius=st.integers(0, 2),
)
def test_fast_engine_equals_reference_over_an_episode(
    seed, n_robots, layout, n_obstacles, collect_type_b, radius
):
    params = dict(
        n_robots=n_robots,
        width=18,
        height=14,
        n_obstacles=n_obstacles,
        obstacle_size=2,
        n_type_a=6,
        n_type_b=3,
        goal_length=4,
        layout=layout,
        n_clusters=2,
        cluster_radius=2,
        collect_type_b=collect_type_b,
        pheromone_radius=radius,
        diffusion_rate=0.2,
        evaporation_rate=0.02,
        max_cycles=300,
    )
    fast = stigmergy.parallel_env(engine="fast", **params)
    reference = stigmergy.parallel_env(engine="reference", **params)
    obs_f, _ = fast.reset(seed=seed)
    obs_r, _ = reference.reset(seed=seed)
    assert_observations_match(obs_f, obs_r)
    rng = np.random.default_rng(seed)
    n_actions = fast.action_space("robot_0").n
    while fast.agents:
        # Grab and drop often, and crowd the robots, so that every rule is exercised.
        actions = {
            a: int(rng.choice([1, 1, 4, 5, int(rng.integers(n_actions))])) for a in fast.agents
        }
        out_f, out_r = fast.step(actions), reference.step(dict(actions))
        assert_observations_match(out_f[0], out_r[0])
        assert out_f[1:] == out_r[1:]  # rewards, terminations, truncations, infos
        sf, sr = fast.world.state, reference.world.state
        for name in (
            "resource_at",
            "occupancy",
            "robot_pos",
            "robot_heading",
            "robot_load",
            "resource_status",
            "counters",
            "blocked",
        ):
            np.testing.assert_array_equal(getattr(sf, name), getattr(sr, name), err_msg=name)
        np.testing.assert_allclose(sf.pheromone, sr.pheromone, rtol=1e-6, atol=1e-7)
        np.testing.assert_array_equal(sf.heat, sr.heat)
    assert not reference.agents


def test_conflicts_use_the_same_tie_breaks_on_both_engines():
    params = dict(SMALL_CROWDED, n_robots=40, max_cycles=200)
    fast, reference = twin_envs(3, **params)
    blocked = 0
    for _ in range(200):
        actions = dict.fromkeys(fast.agents, 1)  # everyone forward: many conflicts
        out_f, _ = fast.step(actions), reference.step(actions)
        np.testing.assert_array_equal(fast.world.state.robot_pos, reference.world.state.robot_pos)
        blocked += sum(o["blocked"][0] for o in out_f[0].values())
    assert blocked > 100


@pytest.mark.parametrize("in_place", [False, True], ids=["double-buffered", "in place"])
@pytest.mark.parametrize("shape", [(1, 5, 5), (3, 12, 9), (8, 52, 52)])
def test_pheromone_kernel_equals_scipy_reference(shape, in_place):
    rng = np.random.default_rng(sum(shape))
    solid = rng.random(shape[1:]) < 0.15
    solid[[0, -1], :] = solid[:, [0, -1]] = True
    fields = (rng.random(shape) * 10 * ~solid).astype(np.float32)
    fields[rng.random(shape) < 0.5] = 0.0
    physics = PheromonePhysics(solid, 0.3, 0.05, 1e-3)
    expected = step_reference(fields, solid, 0.3, 0.05, 1e-3)
    robot_pos = np.argwhere(~solid)[: shape[0]]
    levels = np.zeros(shape[0], dtype=np.int64)
    work = fields.copy()
    out = np.zeros((0, 0, 0), dtype=np.float32) if in_place else np.zeros_like(fields)
    total = np.zeros(shape[1:])
    kernels.deposit_and_diffuse(
        work, out, np.ones(shape[0], dtype=bool), robot_pos, levels, np.float32(1.0),
        physics.keep, physics.share, physics.flush_below, total,
    )  # fmt: skip
    result = work if in_place else out
    np.testing.assert_allclose(total, result.sum(axis=0, dtype=np.float64), rtol=1e-12)
    borderline = np.isclose(expected, 1e-3, rtol=1e-5)
    assert np.all((np.abs(result - expected) <= 1e-6 * expected.max()) | borderline)
    # And the numpy fast path gives the same floats as the kernel.
    numpy_path = fields.copy()
    physics.step(numpy_path)
    np.testing.assert_array_equal(result, numpy_path)


def test_large_stacks_run_in_place_and_equal_the_reference(monkeypatch):
    from stigmergy import engines

    monkeypatch.setattr(engines, "DOUBLE_BUFFER_BYTES", 0)  # every stack counts as large
    fast, reference = twin_envs(
        2,
        n_robots=4,
        width=20,
        height=16,
        n_type_a=6,
        n_type_b=2,
        goal_length=4,
        diffusion_rate=0.3,
        evaporation_rate=0.02,
    )
    assert fast.world.engine.spare_pheromone.size == 0
    stack = fast.world.state.pheromone
    rng = np.random.default_rng(2)
    for _ in range(100):
        actions = {a: int(rng.integers(24)) for a in fast.agents}
        out_f, out_r = fast.step(actions), reference.step(actions)
        assert_observations_match(out_f[0], out_r[0])
    assert fast.world.state.pheromone is stack  # updated where it lies
    np.testing.assert_allclose(stack, reference.world.state.pheromone, rtol=1e-6, atol=1e-7)


def test_unknown_engine_is_an_error():
    with pytest.raises(ValueError, match="engine"):
        stigmergy.parallel_env(engine="gpu")


def test_many_robots_sum_the_other_fields_like_the_reference():
    # 60 robots × 9 window cells > 12 × 12 cells: the kernel sums whole fields.
    params = dict(
        SMALL_CROWDED, n_robots=60, diffusion_rate=0.5, evaporation_rate=0.0, max_cycles=50
    )
    fast, reference = twin_envs(1, **params)
    rng = np.random.default_rng(1)
    for _ in range(30):
        actions = {a: int(rng.integers(24)) for a in fast.agents}
        out_f, out_r = fast.step(actions), reference.step(actions)
        assert_observations_match(out_f[0], out_r[0])
    assert out_f[0]["robot_0"]["pheromone_others"].sum() > 0


def test_heat_updated_stamp_by_stamp_equals_the_field_summed_afresh():
    fast, _ = twin_envs(5, n_robots=12, width=16, height=16, n_type_a=12, n_type_b=6, goal_length=4)
    rng = np.random.default_rng(5)
    changes = 0
    for _ in range(300):
        before = fast.world.state.heat.copy()
        fast.step({a: int(rng.choice([1, 2, 4, 5])) for a in fast.agents})
        state = fast.world.state
        changes += not np.array_equal(before, state.heat)
        afresh = fast.world.heat_model.field(np.argwhere(state.resource_at >= 0))
        np.testing.assert_array_equal(state.heat, afresh)  # exact, not approximately
    assert changes > 20
