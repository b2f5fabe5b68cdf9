import numpy as np
import pytest

from experiments.episodes.seeds import policy_rng, replicate_seed, replicate_seeds


def test_replicate_seed_comes_from_a_seed_sequence_spawn_key():
    expected = np.random.SeedSequence(42, spawn_key=(3,)).generate_state(1, dtype=np.uint32)[0]
    assert replicate_seed(42, 3) == int(expected)


def test_more_replicates_keep_the_first_seeds():
    assert replicate_seeds(7, 10)[:4] == replicate_seeds(7, 4)


def test_seeds_differ_between_replicates_and_roots():
    seeds = replicate_seeds(7, 50)
    assert len(set(seeds)) == 50
    assert set(seeds).isdisjoint(replicate_seeds(8, 50))


def test_negative_seeds_are_refused():
    with pytest.raises(ValueError):
        replicate_seed(-1, 0)


def test_policy_rng_is_the_documented_stream():
    expected = np.random.default_rng(np.random.SeedSequence(99, spawn_key=(1, 2))).random(5)
    assert np.array_equal(policy_rng(99, 2).random(5), expected)
    assert not np.array_equal(policy_rng(99, 1).random(5), expected)
