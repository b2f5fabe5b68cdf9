"""Compiled draws from packed PCG64 states are numpy's, value for value."""

import numpy as np
import pytest
from numba import njit

from stigmergy import draws


@njit
def _sample(rows, n, steps, scale, low, span, out_normal, out_uniform, out_perm):
    """The draws of a world step, in the engine's order: colour noise, thermal noise
    (stream 0), then a tie-break permutation (stream 1)."""
    for s in range(steps):
        for k in range(n * 2):
            out_normal[s, k] = 0.0 + scale * draws.standard_normal(rows[0])
        for k in range(n * 9):
            out_uniform[s, k] = low + span * draws.uniform(rows[0])
        draws.permutation(rows[1], out_perm[s])


def test_noise_and_permutations_equal_numpys_draws_in_the_engines_order():
    for n in (1, 3, 64):
        sensors, ties = np.random.default_rng(n), np.random.default_rng(100 + n)
        rows = draws.pack([np.random.default_rng(n), np.random.default_rng(100 + n)])
        steps = 400
        normal, uniform = np.empty((steps, n * 2)), np.empty((steps, n * 9))
        perms = np.empty((steps, n), dtype=np.int64)
        _sample(rows, n, steps, 0.02 * 255, 0.9, 1.1 - 0.9, normal, uniform, perms)
        for s in range(steps):
            assert np.array_equal(normal[s], sensors.normal(0.0, 0.02 * 255, size=(n, 2)).ravel())
            assert np.array_equal(uniform[s], sensors.uniform(0.9, 1.1, size=(n, 9)).ravel())
            assert np.array_equal(perms[s], ties.permutation(n))
        after = [np.random.default_rng(), np.random.default_rng()]
        draws.unpack(rows, after)
        assert after[0].bit_generator.state == sensors.bit_generator.state
        assert after[1].bit_generator.state == ties.bit_generator.state


@njit
def _normals(state, out):
    for k in range(out.shape[0]):
        out[k] = draws.standard_normal(state)


def test_the_ziggurat_tables_are_numpys():
    """Four million normals reach every layer, its rejection branch and the tail: one
    wrong entry of stigmergy/ziggurat.npz would make some draw differ."""
    rows = draws.pack([np.random.default_rng(2026)])
    out = np.empty(4_000_000)
    _normals(rows[0], out)
    expected = np.random.default_rng(2026).standard_normal(out.size)
    assert np.array_equal(out, expected)
    assert np.abs(out).max() > 3.6541528853610088  # the tail was drawn


def test_uniform_and_integers_draw_what_numpy_draws():
    numpy_rng, order = np.random.default_rng(42), np.random.default_rng(7)
    rows = draws.pack([np.random.default_rng(42)])
    for choice in order.integers(0, 3, size=2000).tolist():
        if choice == 0:
            assert draws.uniform(rows[0]) == numpy_rng.random()
        elif choice == 1:
            assert draws.integers(rows[0], 1, 4) == numpy_rng.integers(1, 4)
        else:
            assert draws.integers(rows[0], -3, 1000) == numpy_rng.integers(-3, 1000)
    copy = np.random.default_rng(0)
    draws.unpack(rows, [copy])
    assert copy.random() == numpy_rng.random()


def test_a_generator_other_than_pcg64_is_refused():
    with pytest.raises(ValueError, match="MT19937"):
        draws.pack([np.random.Generator(np.random.MT19937(0))])
