"""Pheromone-reading noise: off by default, validated, the same draws and readings on
both engines, on dense and tiled fields, on every episode path and in the vector env."""

import numpy as np
import pytest

from experiments.episodes.episode import simulate
from stigmergy.config import ForagingConfig
from stigmergy.world import Streams, World

SMALL = dict(width=16, height=16, n_type_a=4, n_type_b=2, n_obstacles=1, goal_length=3,
             n_robots=5, max_cycles=2000)  # fmt: skip
WINDOWS = ("pheromone_own", "pheromone_others")


def world(seed: int, engine: str = "fast", **params) -> World:
    config = ForagingConfig(**{**SMALL, **params})
    return World(config, Streams.from_seed_sequence(np.random.SeedSequence(seed)), engine=engine)


def walk(worlds: list[World], steps: int, seed: int = 0):
    """The same random actions in every world (mostly forward, laying marks)."""
    rng = np.random.default_rng(seed)
    n = worlds[0].state.n_robots
    for _ in range(steps):
        motion = rng.choice([0, 1, 1, 1, 1, 2, 3, 4, 5], size=n)
        level = rng.integers(0, 4, size=n)
        for each in worlds:
            each.step(motion, level)
        yield [each.observe() for each in worlds]


@pytest.mark.parametrize("value", [-0.1, 1.5])
def test_a_bad_pheromone_noise_is_one_line_naming_it(value):
    with pytest.raises(ValueError, match=rf"pheromone_noise={value}: must lie in \[0, 1\]") as e:
        ForagingConfig(pheromone_noise=value)
    assert "\n" not in str(e.value)


def test_by_default_the_windows_are_the_fields_themselves():
    from stigmergy.sensors import pheromone_window

    assert ForagingConfig().pheromone_noise == 0.0
    exact = world(4)
    for (observed,) in walk([exact], 80, seed=4):
        own, others = pheromone_window(exact.state, exact.config.pheromone_radius)
        assert np.array_equal(observed["pheromone_own"], own)
        assert np.allclose(observed["pheromone_others"], others, rtol=1e-6)


def test_the_window_noise_is_drawn_after_the_other_sensors_noise():
    exact, noisy = world(4), world(4, pheromone_noise=0.3)
    ((first_exact, first_noisy),) = list(walk([exact, noisy], 1, seed=4))
    for key in ("colour", "thermal"):  # this step's colour and thermal draws came first
        assert np.array_equal(first_exact[key], first_noisy[key])


@pytest.mark.parametrize(
    ("storage", "against"),
    [("dense", ("reference", "dense")), ("tiled", ("fast", "dense"))],
    ids=["fast-against-reference", "tiled-against-dense"],
)
def test_both_engines_and_both_storages_read_the_same_noisy_windows(storage, against):
    fast = world(9, pheromone_noise=0.25, pheromone_storage=storage)
    engine, kept = against
    reference = world(9, engine=engine, pheromone_noise=0.25, pheromone_storage=kept)
    exact = world(9, pheromone_noise=0.0, pheromone_storage=storage)
    differed = 0
    for (a, b, c) in walk([fast, reference, exact], 150, seed=9):
        for key in WINDOWS:
            np.testing.assert_allclose(a[key], b[key], rtol=1e-6, err_msg=key)
            ratio = np.divide(a[key], c[key], out=np.ones_like(a[key]), where=c[key] > 0)
            assert np.all(np.abs(ratio - 1) <= 0.25 + 1e-6)  # within ±25 %, zeros stay zero
            assert np.array_equal(a[key] > 0, c[key] > 0)
            differed += int(np.any(a[key] != c[key]))
        for key in ("colour", "thermal"):
            assert np.array_equal(a[key], b[key]), key
    assert differed > 50
    states = [w.streams.sensors.bit_generator.state for w in (fast, reference)]
    assert states[0] == states[1]


def test_a_noisy_reading_stays_inside_its_space():
    config = ForagingConfig(**SMALL, pheromone_noise=0.5, evaporation_rate=0.0)
    env_world = World(config, Streams.from_seed_sequence(np.random.SeedSequence(1)))
    from stigmergy.sensor_table import SENSORS

    spaces = {s.name: s.space(config) for s in SENSORS}
    for (observed,) in walk([env_world], 200, seed=1):
        for key in WINDOWS:
            assert spaces[key].contains(observed[key][0]), key


@pytest.mark.parametrize("team", ["stigmergic", "pheromone_matched"])
def test_every_episode_path_leaves_the_same_record_with_pheromone_noise(team):
    params = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
                  max_cycles=600, n_robots=4, pheromone_noise=0.3)  # fmt: skip
    records = []
    for path in ("compiled", "batched", "per_robot"):
        record, env = simulate(params, team, 4, path=path)
        env.close()
        assert record.path == path
        records.append({k: v for k, v in record.to_dict().items()
                        if k not in ("wall_time_s", "path", "path_note")})  # fmt: skip
    assert records[0] == records[1] == records[2]
    plain, env = simulate(params | {"pheromone_noise": 0.0}, team, 4)
    env.close()
    assert plain.to_dict()["robots"] != records[0]["robots"]
