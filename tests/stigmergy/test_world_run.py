"""The world's own events, its streams shared between numpy and compiled draws, and
when its compiled episode loop can run."""

import dataclasses

import numpy as np
import pytest

import stigmergy
from stigmergy.config import ForagingConfig
from stigmergy.engines import FastEngine
from stigmergy.sensor_table import SENSORS
from stigmergy.world import Streams, World

CROWD = dict(width=10, height=10, n_type_a=4, n_type_b=2, n_obstacles=1, goal_length=3,
             n_robots=12, max_cycles=400)  # fmt: skip


def worlds(seed, **params):
    config = ForagingConfig(**{**CROWD, **params})
    return [
        World(config, Streams.from_seed_sequence(np.random.SeedSequence(seed)), engine=engine)
        for engine in ("fast", "reference")
    ]


def test_steps_report_the_same_events_and_log_on_both_engines_with_python_draws_between():
    fast, reference = worlds(5)
    rng = np.random.default_rng(5)
    contested = floor = delivered = 0
    for step in range(400):
        motion = rng.choice([0, 1, 1, 1, 2, 3, 4, 5], size=12)
        level = rng.integers(0, 2, size=12)
        events = [world.step(motion, level) for world in (fast, reference)]
        for name in ("rewards", "delivered", "floor_events"):
            assert np.array_equal(getattr(events[0], name), getattr(events[1], name)), name
        assert events[0][1:3] == events[1][1:3]
        floor += events[0].floor_changed
        delivered += events[0].deliveries
        if step % 7 == 0:  # Python draws from the streams between compiled draws
            drawn = [world.streams.tie_break.permutation(12) for world in (fast, reference)]
            assert np.array_equal(*drawn)
            contested += 1
        observed = [world.observe() for world in (fast, reference)]
        assert np.array_equal(observed[0]["colour"], observed[1]["colour"])
        np.testing.assert_allclose(observed[0]["thermal"], observed[1]["thermal"], rtol=1e-6)
    assert floor and contested
    assert fast.delivery_log == reference.delivery_log
    assert len(fast.delivery_log) == delivered
    for stream in ("sensors", "tie_break"):
        states = [getattr(w.streams, stream).bit_generator.state for w in (fast, reference)]
        assert states[0] == states[1]


def _sensor(name, **fields):
    builtin = SENSORS[3]  # heading: an (n, 1) int64 reading
    return dataclasses.replace(builtin, name=name, fused=False, **fields)


@pytest.mark.parametrize(
    ("extra", "reason"),
    [
        (_sensor("slow"), "sensor 'slow' has no kernel"),
        (
            _sensor("noisy", kernel=object(), noise=lambda config, rng, n: rng.random((n, 1))),
            "sensor 'noisy' draws its noise in Python",
        ),
    ],
)
def test_a_sensor_that_needs_python_makes_the_loop_unavailable(extra, reason):
    fast, _ = worlds(1)
    assert fast.run_unavailable() is None
    assert reason in FastEngine(fast, (*SENSORS, extra)).run_unavailable(fast)


def test_the_reference_engine_and_tiled_fields_have_no_compiled_loop():
    _, reference = worlds(1)
    assert "reference" in reference.run_unavailable()
    with pytest.raises(ValueError, match="World.run: engine='reference'"):
        reference.run(None, (), {}, np.zeros((12, 1), np.int64), np.zeros(12, np.int64))
    config = ForagingConfig(**CROWD, pheromone_storage="tiled")
    tiled = World(config, Streams.from_seed_sequence(np.random.SeedSequence(1)))
    assert "tiles" in tiled.run_unavailable()


def test_a_policy_step_that_is_not_compiled_is_named():
    env = stigmergy.BatchedForagingEnv(**CROWD)
    observations, _ = env.reset(seed=0)

    def act(state, readings, actions, codes):
        actions[:] = 0

    with pytest.raises(TypeError, match="act=.*act' is not a numba function"):
        env.run(act, (), observations, np.zeros((12, 1), np.int64), np.zeros(12, np.int64))
