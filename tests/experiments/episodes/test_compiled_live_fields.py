"""The compiled episode loop keeps the engine's live pheromone fields as its step does."""

import numpy as np
import pytest

from experiments.episodes.episode import simulate

SMALL = dict(width=16, height=16, n_type_a=3, n_type_b=2, n_obstacles=2, goal_length=4,
             n_robots=5, max_cycles=400, evaporation_rate=0.2, pheromone_floor=1e-2)  # fmt: skip


@pytest.mark.parametrize("team", ["random", "reactive"])
def test_the_compiled_loop_leaves_the_live_fields_of_the_engine(team):
    per_robot, env_a = simulate(SMALL, team, 1, path="per_robot")
    compiled, env_b = simulate(SMALL, team, 1, path="compiled")
    assert per_robot == compiled
    live_a, live_b = env_a.world.engine.live_fields, env_b.world.engine.live_fields
    np.testing.assert_array_equal(live_a, live_b)
    fields = env_b.world.state.pheromone
    assert not fields[~live_b].any()  # a field not live is zero
    if team == "reactive":  # never deposits: every field found zero and skipped
        assert not live_b.any()
    else:
        assert fields.any()
