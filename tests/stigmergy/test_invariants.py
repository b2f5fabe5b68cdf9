"""Invariants under long random play (property-based)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stigmergy
from stigmergy.constants import ResourceStatus
from stigmergy.pheromone import step_reference


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_robots=st.integers(1, 12),
    layout=st.sampled_from(["uniform", "clustered"]),
    evaporation=st.floats(0.0, 0.2),
    diffusion=st.floats(0.0, 1.0),
    grab_bias=st.floats(0.0, 0.5),
)
def test_world_invariants_hold_under_random_play(
    seed, n_robots, layout, evaporation, diffusion, grab_bias
):
    env = stigmergy.parallel_env(
        n_robots=n_robots,
        width=20,
        height=16,
        n_type_a=8,
        n_type_b=4,
        goal_length=5,
        layout=layout,
        n_clusters=2,
        cluster_radius=2,
        evaporation_rate=evaporation,
        diffusion_rate=diffusion,
        max_cycles=400,
    )
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    state = env.world.state
    total = len(state.resource_type)
    n_actions = env.action_space("robot_0").n
    while env.agents:
        # Bias towards grabbing and dropping so that resources move about.
        actions = {}
        for agent in env.agents:
            if rng.random() < grab_bias:
                actions[agent] = int(rng.choice([4, 5]))
            else:
                actions[agent] = int(rng.integers(n_actions))
        before = state.pheromone.copy()
        env.step(actions)
        state = env.world.state
        # Resources are conserved: on the floor + carried + delivered = total.
        status = state.resource_status
        counts = [np.count_nonzero(status == s) for s in ResourceStatus]
        assert sum(counts) == total
        assert np.count_nonzero(state.resource_at >= 0) == counts[0]
        assert np.count_nonzero(state.robot_load >= 0) == counts[1]
        # No robot inside a wall or obstacle, none sharing a cell.
        pos = state.robot_pos
        assert not state.solid[pos[:, 0], pos[:, 1]].any()
        assert len({tuple(p) for p in pos}) == n_robots
        assert (state.occupancy >= 0).sum() == n_robots
        # Pheromone finite and non-negative, zero in walls and obstacles.
        assert np.isfinite(state.pheromone).all() and (state.pheromone >= 0).all()
        assert not state.pheromone[:, state.solid].any()
        del before


def test_one_env_step_of_pheromone_equals_the_reference():
    env = stigmergy.parallel_env(n_robots=5, diffusion_rate=0.3, evaporation_rate=0.05)
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(50):
        env.step({a: int(rng.integers(24)) for a in env.agents})
    state = env.world.state
    before = state.pheromone.copy()
    env.step({a: 0 for a in env.agents})  # stay, deposit nothing: physics alone
    expected = step_reference(before, state.solid, 0.3, 0.05, env.config.pheromone_floor)
    np.testing.assert_allclose(state.pheromone, expected, rtol=1e-5, atol=1e-6)
