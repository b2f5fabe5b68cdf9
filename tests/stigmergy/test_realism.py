"""The realism knobs: odometry drift, robot failures and the power-law layout — each
validated, off by default, equal on both engines and on every episode path."""

import numpy as np
import pytest

from experiments.episodes.episode import simulate
from stigmergy.config import ForagingConfig
from stigmergy.counters import Counter
from stigmergy.dynamics import NEVER_FAILS
from stigmergy.generator import generate_layout, pile_sizes
from stigmergy.pheromone import dense_stack
from stigmergy.world import Streams, World

SMALL = dict(width=16, height=16, n_type_a=4, n_type_b=2, n_obstacles=1, goal_length=3,
             n_robots=6, max_cycles=2000)  # fmt: skip
PATH_WORLD = dict(width=20, height=20, n_type_a=3, n_type_b=2, n_obstacles=1, goal_length=4,
                  max_cycles=600, n_robots=4)  # fmt: skip


def worlds(seed, engines=("fast", "reference"), **params):
    config = ForagingConfig(**{**SMALL, **params})
    return [
        World(config, Streams.from_seed_sequence(np.random.SeedSequence(seed)), engine=engine)
        for engine in engines
    ]


def random_steps(world_list, steps, seed=0):
    """Step every world with the same random actions (mostly forward); yield after each."""
    rng = np.random.default_rng(seed)
    n = world_list[0].state.n_robots
    for _ in range(steps):
        motion = rng.choice([0, 1, 1, 1, 1, 2, 3, 4, 5], size=n)
        level = rng.integers(0, 2, size=n)
        for world in world_list:
            world.step(motion, level)
        yield


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("odometry_drift", 1.5, r"odometry_drift=1.5: must lie in \[0, 1\]"),
        ("failure_fraction", -0.1, r"failure_fraction=-0.1: must lie in \[0, 1\]"),
        ("failure_window", 0, r"failure_window=0: must be >= 1"),
        ("pile_exponent", 11.0, r"pile_exponent=11.0: must lie in \[0, 10\]"),
        ("layout", "piles", r"layout='piles': must be one of uniform, clustered, power_law"),
    ],
)
def test_a_bad_realism_value_is_one_line_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message) as error:
        ForagingConfig(**{field: value})
    assert "\n" not in str(error.value)


def test_by_default_odometry_is_exact_and_nothing_is_drawn_for_drift_or_failures():
    world = worlds(3, engines=("fast",))[0]
    fresh = Streams.from_seed_sequence(np.random.SeedSequence(3))
    start = world.state.robot_pos.copy()
    assert (world.state.works_for == NEVER_FAILS).all()
    for _ in random_steps([world], 300):
        assert np.array_equal(world.observe()["odometry"], world.state.robot_pos - start)
    for stream in ("odometry", "failures"):
        drawn = getattr(world.streams, stream).bit_generator.state
        assert drawn == getattr(fresh, stream).bit_generator.state


def test_drift_makes_the_odometry_error_grow_with_the_steps_while_the_world_keeps_the_truth():
    errors = []
    for seed in range(4):
        exact, drifting = (worlds(seed, ("fast",), odometry_drift=d)[0] for d in (0.0, 0.2))
        start = drifting.state.robot_pos.copy()
        at = []
        for step, _ in enumerate(random_steps([drifting, exact], 1500, seed), start=1):
            # The truth is the same world: drift changes only what the robot is told.
            assert np.array_equal(drifting.state.robot_pos, exact.state.robot_pos)
            if step in (50, 1500):
                error = drifting.observe()["odometry"] - (drifting.state.robot_pos - start)
                at.append(np.abs(error).sum(axis=1).mean())
        errors.append(at)
    early, late = np.mean(errors, axis=0)
    assert 0 < early < late


def test_both_engines_keep_the_same_odometry_failures_and_streams():
    fast, reference = worlds(7, odometry_drift=0.3, failure_fraction=0.5, failure_window=150)
    assert np.array_equal(fast.state.works_for, reference.state.works_for)
    for _ in random_steps([fast, reference], 400, seed=7):
        observed = [world.observe() for world in (fast, reference)]
        for key in ("odometry", "heading", "blocked", "carrying", "laser", "colour"):
            assert np.array_equal(observed[0][key], observed[1][key]), key
        np.testing.assert_allclose(observed[0]["pheromone_own"], observed[1]["pheromone_own"])
        assert np.array_equal(fast.state.robot_pos, reference.state.robot_pos)
        assert np.array_equal(fast.state.counters, reference.state.counters)
    for stream in ("sensors", "tie_break", "odometry"):
        states = [getattr(w.streams, stream).bit_generator.state for w in (fast, reference)]
        assert states[0] == states[1], stream


def test_a_failed_robot_stays_where_it_is_and_lays_nothing_from_its_failure_step():
    world = worlds(2, engines=("fast",), n_robots=12, failure_fraction=0.5, failure_window=40)[0]
    failing = world.state.works_for < NEVER_FAILS
    assert 0 < failing.sum() < 12
    fail_step = np.where(failing, world.state.works_for + 1, NEVER_FAILS)
    held = {}
    for step, _ in enumerate(random_steps([world], 120, seed=2), start=1):
        for robot in np.flatnonzero(fail_step == step).tolist():
            held[robot] = world.state.robot_pos[robot].copy()  # where the step before left it
        for robot, pos in held.items():
            assert np.array_equal(world.state.robot_pos[robot], pos)
    assert set(held) == set(np.flatnonzero(failing).tolist())
    acts = [Counter.MOVES, Counter.TURNS, Counter.BLOCKED_MOVES, Counter.GRABS, Counter.DROPS]
    before = world.state.counters[:, acts].copy()
    laid = dense_stack(world.state.pheromone).sum(axis=(1, 2))
    list(random_steps([world], 50, seed=3))
    changed = (world.state.counters[:, acts] != before).any(axis=1)
    assert not changed[failing].any() and changed[~failing].all()
    now = dense_stack(world.state.pheromone).sum(axis=(1, 2))
    assert (now[failing] < laid[failing]).all()  # evaporating, never laid again


def test_the_failing_share_follows_failure_fraction():
    config = ForagingConfig(n_robots=400, width=40, height=40, failure_fraction=0.25,
                            failure_window=1000)  # fmt: skip
    world = World(config, Streams.from_seed_sequence(np.random.SeedSequence(0)))
    failing = world.state.works_for < NEVER_FAILS
    assert 0.18 < failing.mean() < 0.32
    assert world.state.works_for[failing].max() < 1000


@pytest.mark.parametrize("team", ["stigmergic", "memory_only"])
def test_every_episode_path_leaves_the_same_record_with_drift_and_failures(team):
    world = PATH_WORLD | dict(odometry_drift=0.1, failure_fraction=0.5, failure_window=200)
    records = []
    for path in ("compiled", "batched", "per_robot"):
        record, env = simulate(world, team, 3, path=path)
        env.close()
        assert record.path == path
        records.append(record.to_dict())
    for record in records:
        for key in ("wall_time_s", "path", "path_note"):
            record.pop(key)
    assert records[0] == records[1] == records[2]
    plain, env = simulate(PATH_WORLD, team, 3)
    env.close()
    assert plain.to_dict()["robots"] != records[0]["robots"]


def test_power_law_piles_add_up_and_mostly_single_resources_at_a_steep_exponent():
    config = ForagingConfig(layout="power_law", n_type_a=20)
    for seed in range(20):
        assert sum(pile_sizes(config, np.random.default_rng(seed))) == 20
    steep = config.replace(pile_exponent=4.0)
    sizes = [s for seed in range(20) for s in pile_sizes(steep, np.random.default_rng(seed))]
    assert np.mean(np.array(sizes) == 1) > 0.8


def _mean_nearest(pos):
    gaps = np.abs(pos[:, None, :] - pos[None, :, :]).max(axis=2).astype(float)
    np.fill_diagonal(gaps, np.inf)
    return gaps.min(axis=1).mean()


def test_the_power_law_layout_places_type_a_in_piles_on_free_cells():
    uniform, piled = [], []
    for seed in range(10):
        for layout, into in (("uniform", uniform), ("power_law", piled)):
            config = ForagingConfig(layout=layout, pile_exponent=1.0)
            world = generate_layout(config, np.random.default_rng(seed))
            pos = world.resource_pos
            assert len({tuple(p) for p in pos.tolist()}) == len(pos)
            assert not world.solid[pos[:, 0], pos[:, 1]].any()
            assert not world.goal[pos[:, 0], pos[:, 1]].any()
            into.append(_mean_nearest(pos[world.resource_type == 1]))
    assert np.mean(piled) < 0.5 * np.mean(uniform)
