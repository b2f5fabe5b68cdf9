"""numpy's PCG64 generator and its draws in compiled code, value for value.

Compiled code draws from copies of :class:`numpy.random.Generator` states: the world's
sensor noise and tie-breaks, each policy's own draws. :func:`pack` copies the PCG64
state of each generator into one row of an ``(n, 6)`` uint64 array, the draws below
advance **one row** (a ``(6,)`` uint64 array, ``rows[i]``), and :func:`unpack` writes
the rows back, so that the generators end where the same draws in numpy leave them.

Each draw computes what numpy computes (tests hold them bit-equal to ``Generator``):

* :func:`uniform` — ``rng.random()``: the top 53 bits of one 64-bit output;
  ``rng.uniform(low, high)`` is ``low + (high - low) · uniform(state)``.
* :func:`integers` — ``rng.integers(low, high)`` for a span under 2³²: Lemire's bounded
  draw on 32-bit outputs, which PCG64 serves from the two halves of a 64-bit output
  (the ``has_uint32`` / ``uinteger`` buffer of its state).
* :func:`standard_normal` — ``rng.standard_normal()`` (``normal(0, s)`` is
  ``0 + s · z``): the 256-layer ziggurat on 64-bit outputs, with numpy's tables
  (``stigmergy/ziggurat.npz``, copied from numpy's sources by ``tools/ziggurat_tables.py``).
* :func:`permutation` — ``rng.permutation(n)``: a Fisher-Yates shuffle of ``arange(n)``
  from the top, each index drawn by masked rejection on 32-bit outputs.

Row layout: ``[state_high, state_low, increment_high, increment_low, has_uint32,
uinteger]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numba import njit

with np.load(Path(__file__).with_name("ziggurat.npz")) as _tables:
    #: numpy's ziggurat: layer bounds of the 52-bit magnitude (accept without the density
    #: test), layer widths, the density exp(-x²/2) at each layer's edge, the start of the
    #: tail beyond the base layer and its inverse.
    KI, WI, FI = _tables["ki"], _tables["wi"], _tables["fi"]
    R, INV_R = float(_tables["r"]), float(_tables["inv_r"])

_MULTIPLIER_HIGH = np.uint64(0x2360ED051FC65DA4)
_MULTIPLIER_LOW = np.uint64(0x4385DF649FCCF645)
_LOW32 = np.uint64(0xFFFFFFFF)
_MASK64 = (1 << 64) - 1
_U0, _U1, _U8, _U11, _U32, _U58, _U63 = (np.uint64(v) for v in (0, 1, 8, 11, 32, 58, 63))
_BYTE, _MANTISSA = np.uint64(0xFF), np.uint64(0x000FFFFFFFFFFFFF)
_DOUBLE_UNIT = 1.0 / 9007199254740992.0  # 2**-53

#: Columns of a packed state row.
STATE_COLUMNS = 6


def pack(generators: Sequence[np.random.Generator]) -> np.ndarray:
    """(n, 6) uint64 — the state of each PCG64 generator of ``generators``.

    Raises:
        ValueError: for a generator whose bit generator is not PCG64.
    """
    rows = np.zeros((len(generators), STATE_COLUMNS), dtype=np.uint64)
    for i, generator in enumerate(generators):
        state = generator.bit_generator.state
        if state.get("bit_generator") != "PCG64":
            raise ValueError(
                f"generator {i}: bit generator {state.get('bit_generator')!r}; compiled "
                "draws are PCG64's (numpy.random.default_rng)"
            )
        value, increment = state["state"]["state"], state["state"]["inc"]
        rows[i] = (
            value >> 64, value & _MASK64, increment >> 64, increment & _MASK64,
            state["has_uint32"], state["uinteger"],
        )  # fmt: skip
    return rows


def unpack(rows: np.ndarray, generators: Sequence[np.random.Generator]) -> None:
    """Write the states of ``rows`` (see :func:`pack`) back into ``generators``."""
    for row, generator in zip(rows.tolist(), generators, strict=True):
        generator.bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": (row[0] << 64) | row[1], "inc": (row[2] << 64) | row[3]},
            "has_uint32": row[4],
            "uinteger": row[5],
        }


@njit(cache=True, nogil=True, inline="always", _nrt=False)
def _high_product(a: np.uint64, b: np.uint64) -> np.uint64:
    """The high 64 bits of the 128-bit product of two 64-bit words."""
    a_low, a_high = a & _LOW32, a >> _U32
    b_low, b_high = b & _LOW32, b >> _U32
    low_low = a_low * b_low
    low_high = a_low * b_high
    high_low = a_high * b_low
    middle = (low_low >> _U32) + (low_high & _LOW32) + (high_low & _LOW32)
    return a_high * b_high + (low_high >> _U32) + (high_low >> _U32) + (middle >> _U32)


@njit(cache=True, nogil=True, _nrt=False)
def next_uint64(state: np.ndarray) -> np.uint64:
    """One 64-bit output: a step of the 128-bit LCG, then XSL-RR."""
    high, low = state[0], state[1]
    product_low = low * _MULTIPLIER_LOW
    product_high = _high_product(low, _MULTIPLIER_LOW) + low * _MULTIPLIER_HIGH
    product_high += high * _MULTIPLIER_LOW
    new_low = product_low + state[3]
    carry = _U1 if new_low < product_low else _U0
    new_high = product_high + state[2] + carry
    state[0], state[1] = new_high, new_low
    value = new_high ^ new_low
    rotation = new_high >> _U58
    return (value >> rotation) | (value << ((_U0 - rotation) & _U63))


@njit(cache=True, nogil=True, _nrt=False)
def next_uint32(state: np.ndarray) -> np.uint64:
    """One 32-bit output: the high half of the last 64-bit output if it is buffered,
    else the low half of a new one (whose high half is buffered)."""
    if state[4] != _U0:
        state[4] = _U0
        return state[5]
    value = next_uint64(state)
    state[4] = _U1
    state[5] = value >> _U32
    return value & _LOW32


@njit(cache=True, nogil=True, _nrt=False)
def uniform(state: np.ndarray) -> float:
    """``rng.random()``: a float in [0, 1)."""
    return float(next_uint64(state) >> _U11) * _DOUBLE_UNIT


@njit(cache=True, nogil=True, _nrt=False)
def integers(state: np.ndarray, low: int, high: int) -> int:
    """``rng.integers(low, high)`` for ``0 < high - low < 2**32``."""
    if high - low == 1:
        return low  # numpy draws nothing for a single value
    span = np.uint64(high - low)  # values low … high - 1: Lemire's draw on [0, span)
    product = next_uint32(state) * span
    leftover = product & _LOW32
    if leftover < span:
        threshold = (_LOW32 - (span - _U1)) % span
        while leftover < threshold:
            product = next_uint32(state) * span
            leftover = product & _LOW32
    return low + int(product >> _U32)


@njit(cache=True, nogil=True, _nrt=False)
def standard_normal(state: np.ndarray) -> float:
    """``rng.standard_normal()``."""
    while True:
        r = next_uint64(state)
        layer = np.int64(r & _BYTE)  # int64: uint64 - 1 would be a float in numba
        r >>= _U8
        negative = (r & _U1) != 0
        magnitude = (r >> _U1) & _MANTISSA
        x = magnitude * WI[layer]
        if negative:
            x = -x
        if magnitude < KI[layer]:
            return x  # the common case, ~99 % of draws
        if layer == 0:  # the tail beyond the base layer
            while True:
                xx = -INV_R * np.log1p(-uniform(state))
                yy = -np.log1p(-uniform(state))
                if yy + yy > xx * xx:
                    if (magnitude >> _U8) & _U1:
                        return -(R + xx)
                    return R + xx
        else:
            step = (FI[layer - 1] - FI[layer]) * uniform(state)
            if step + FI[layer] < np.exp(-0.5 * x * x):
                return x


@njit(cache=True, nogil=True, _nrt=False)
def _interval(state: np.ndarray, highest: int) -> int:
    """A uniform integer in ``0 … highest`` (< 2³²), as numpy's ``random_interval``."""
    if highest == 0:
        return np.int64(0)
    mask = np.uint64(highest)
    for shift in (1, 2, 4, 8, 16, 32):
        mask |= mask >> np.uint64(shift)
    value = next_uint32(state) & mask
    while value > np.uint64(highest):
        value = next_uint32(state) & mask
    return np.int64(value)  # not int(): numba would unify int64 and uint64 to a float


@njit(cache=True, nogil=True, _nrt=False)
def permutation(state: np.ndarray, out: np.ndarray) -> None:
    """``out[:] = rng.permutation(len(out))``."""
    n = out.shape[0]
    for k in range(n):
        out[k] = k
    for k in range(n - 1, 0, -1):
        j = _interval(state, k)
        if j != k:
            out[k], out[j] = out[j], out[k]
