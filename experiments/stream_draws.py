"""The world's own random draws in compiled code: the sensor noise and the tie-breaks.

The compiled episode loop draws from copies of the world's PCG64 streams (packed
by :func:`agents.compiled.pcg64.pack`), computing each value as numpy does, so that
it consumes the streams exactly as the fast engine does and leaves them in the same
state:

* :func:`standard_normal` — ``rng.standard_normal()`` (``normal(0, s)`` is ``0 + s·z``):
  numpy's 256-layer ziggurat on 64-bit outputs, with numpy's tables (as numba ships
  them);
* :func:`uniform` — ``rng.uniform(low, high)`` is ``low + (high - low) · random()``;
* :func:`permutation` — ``rng.permutation(n)``: a Fisher-Yates shuffle of ``arange(n)``
  from the top, each index drawn by masked rejection on 32-bit outputs.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.np.random._constants import (
    fi_double,
    ki_double,
    wi_double,
    ziggurat_nor_inv_r,
    ziggurat_nor_r,
)

from agents.compiled import pcg64

_BYTE, _SIGN, _MANTISSA = np.uint64(0xFF), np.uint64(1), np.uint64(0x000FFFFFFFFFFFFF)
_U1, _U8 = np.uint64(1), np.uint64(8)


@njit(cache=True, nogil=True)
def standard_normal(rows: np.ndarray, i: int) -> float:
    """One standard normal value of generator ``i`` (``rng.standard_normal()``)."""
    while True:
        r = pcg64.next_uint64(rows, i)
        layer = np.int64(r & _BYTE)  # int64: uint64 - 1 would be a float in numba
        r >>= _U8
        negative = (r & _SIGN) != 0
        magnitude = (r >> _U1) & _MANTISSA
        x = magnitude * wi_double[layer]
        if negative:
            x = -x
        if magnitude < ki_double[layer]:
            return x  # the common case, ~99 % of draws
        if layer == 0:  # the tail beyond the base layer
            while True:
                xx = -ziggurat_nor_inv_r * np.log1p(-pcg64.uniform(rows, i))
                yy = -np.log1p(-pcg64.uniform(rows, i))
                if yy + yy > xx * xx:
                    if (magnitude >> _U8) & _U1:
                        return -(ziggurat_nor_r + xx)
                    return ziggurat_nor_r + xx
        else:
            step = (fi_double[layer - 1] - fi_double[layer]) * pcg64.uniform(rows, i)
            if step + fi_double[layer] < np.exp(-0.5 * x * x):
                return x


@njit(cache=True, nogil=True)
def _interval(rows: np.ndarray, i: int, highest: int) -> int:
    """A uniform integer in ``0 … highest`` (< 2³²), as numpy's ``random_interval``."""
    if highest == 0:
        return np.int64(0)
    mask = np.uint64(highest)
    for shift in (1, 2, 4, 8, 16, 32):
        mask |= mask >> np.uint64(shift)
    value = pcg64.next_uint32(rows, i) & mask
    while value > np.uint64(highest):
        value = pcg64.next_uint32(rows, i) & mask
    return np.int64(value)  # not int(): numba would unify int64 and uint64 to a float


@njit(cache=True, nogil=True)
def permutation(rows: np.ndarray, i: int, out: np.ndarray) -> None:
    """``out[:] = rng.permutation(len(out))`` for generator ``i``."""
    n = out.shape[0]
    for k in range(n):
        out[k] = k
    for k in range(n - 1, 0, -1):
        j = _interval(rows, i, k)
        if j != k:
            out[k], out[j] = out[j], out[k]
