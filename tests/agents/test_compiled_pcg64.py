"""The old compiled twins' generator (:mod:`agents.compiled.pcg64`) draws as numpy's PCG64.

The built-in robots now draw with :mod:`stigmergy.draws` (tests/agents/test_compiled_policy.py);
these tests stay with the old twins' module until it goes.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.compiled import pcg64


def test_pcg64_draws_what_numpy_draws():
    numpy_rng, order = np.random.default_rng(42), np.random.default_rng(7)
    rows = pcg64.pack([np.random.default_rng(42)])
    for choice in order.integers(0, 3, size=2000).tolist():
        if choice == 0:
            assert pcg64.uniform(rows, 0) == numpy_rng.random()
        elif choice == 1:
            assert pcg64.integer_below(rows, 0, 1, 4) == numpy_rng.integers(1, 4)
        else:
            assert pcg64.integer_below(rows, 0, -3, 1000) == numpy_rng.integers(-3, 1000)
    copy = np.random.default_rng(0)
    pcg64.unpack(rows, [copy])
    assert copy.random() == numpy_rng.random()


def test_a_generator_other_than_pcg64_is_refused():
    with pytest.raises(ValueError, match="MT19937"):
        pcg64.pack([np.random.Generator(np.random.MT19937(0))])
