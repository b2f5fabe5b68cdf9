"""The compiled loop's draws of the world's streams are numpy's, value for value."""

import numpy as np
from numba import njit

from agents.compiled import pcg64
from experiments import stream_draws


@njit
def _sample(rows, n, steps, scale, low, span, out_normal, out_uniform, out_perm):
    for s in range(steps):
        for k in range(n * 2):
            out_normal[s, k] = 0.0 + scale * stream_draws.standard_normal(rows, 0)
        for k in range(n * 9):
            out_uniform[s, k] = low + span * pcg64.uniform(rows, 0)
        stream_draws.permutation(rows, 1, out_perm[s])


def test_noise_and_permutations_equal_numpys_draws_in_the_engines_order():
    for n in (1, 3, 64):
        sensors, ties = np.random.default_rng(n), np.random.default_rng(100 + n)
        rows = pcg64.pack([np.random.default_rng(n), np.random.default_rng(100 + n)])
        steps = 400
        normal, uniform = np.empty((steps, n * 2)), np.empty((steps, n * 9))
        perms = np.empty((steps, n), dtype=np.int64)
        _sample(rows, n, steps, 0.02 * 255, 0.9, 1.1 - 0.9, normal, uniform, perms)
        for s in range(steps):
            assert np.array_equal(normal[s], sensors.normal(0.0, 0.02 * 255, size=(n, 2)).ravel())
            assert np.array_equal(uniform[s], sensors.uniform(0.9, 1.1, size=(n, 9)).ravel())
            assert np.array_equal(perms[s], ties.permutation(n))
        after = [np.random.default_rng(), np.random.default_rng()]
        pcg64.unpack(rows, after)
        assert after[0].bit_generator.state == sensors.bit_generator.state
        assert after[1].bit_generator.state == ties.bit_generator.state
