"""Bundles hand compiled code the caller's own arrays, by name, and refuse a wrong set of
members in one line."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from stigmergy import bundles


@njit
def _bump(bundle):
    bundle.world[0][0] += 1
    return bundle.tables[1] + bundle.physics.shape[0]


def _members():
    return dict(
        physics=np.zeros(3), rules=(np.zeros(2),), world=(np.zeros(4), np.ones(2)),
        buffers=(np.zeros(1, np.int64),), noise=(True, 0.5), tables=(np.zeros(2), 7),
    )  # fmt: skip


def test_compiled_code_writes_the_callers_arrays():
    members = _members()
    bundle = bundles.engine_bundle(**members)
    assert _bump(bundle) == 10
    assert _bump(bundle) == 10
    assert members["world"][0][0] == 2  # the same array, written through the bundle


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda m: m.pop("noise"), r"missing \['noise'\], unknown \[\]"),
        (lambda m: m.update(extra=1), r"missing \[\], unknown \['extra'\]"),
    ],
)
def test_a_wrong_set_of_members_is_one_line(change, message):
    members = _members()
    change(members)
    with pytest.raises(TypeError, match=message):
        bundles.engine_bundle(**members)
