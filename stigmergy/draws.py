"""numpy's PCG64 generator in compiled code (interim copy: one generator's state row).

A compiled policy draws from copies of its robots' own generators (one
:class:`numpy.random.Generator` over a :class:`~numpy.random.PCG64` per robot), so
that it gets exactly the numbers the per-robot policy gets from the same seed.
:func:`pack` copies each generator's state into one row of a ``(n, 6)`` uint64
array, the kernels below advance it, and :func:`unpack` writes it back.

Only the draws the rulesets make are here, each as numpy computes it:

* :func:`uniform` — ``rng.random()``: the top 53 bits of one 64-bit output.
* :func:`integer_below` — ``rng.integers(low, high)`` for a span under 2**32:
  Lemire's bounded draw on 32-bit outputs, which PCG64 serves from the two halves
  of a 64-bit output (the ``has_uint32`` / ``uinteger`` buffer of its state).

Row layout: ``[state_high, state_low, increment_high, increment_low, has_uint32,
uinteger]``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

_MULTIPLIER_HIGH = np.uint64(0x2360ED051FC65DA4)
_MULTIPLIER_LOW = np.uint64(0x4385DF649FCCF645)
_LOW32 = np.uint64(0xFFFFFFFF)
_MASK64 = (1 << 64) - 1
_U0, _U1, _U11, _U32, _U58, _U63 = (np.uint64(v) for v in (0, 1, 11, 32, 58, 63))
_DOUBLE_UNIT = 1.0 / 9007199254740992.0  # 2**-53

STATE_COLUMNS = 6


def pack(rngs: Sequence[np.random.Generator]) -> np.ndarray:
    """(n, 6) uint64 — the state of each PCG64 generator of ``rngs``.

    Raises:
        ValueError: for a generator whose bit generator is not PCG64.
    """
    rows = np.zeros((len(rngs), STATE_COLUMNS), dtype=np.uint64)
    for i, rng in enumerate(rngs):
        state = rng.bit_generator.state
        if state.get("bit_generator") != "PCG64":
            raise ValueError(
                f"generator {i}: bit generator {state.get('bit_generator')!r}; the compiled "
                "policy draws as PCG64 does (numpy.random.default_rng)"
            )
        value, increment = state["state"]["state"], state["state"]["inc"]
        rows[i] = (
            value >> 64, value & _MASK64, increment >> 64, increment & _MASK64,
            state["has_uint32"], state["uinteger"],
        )  # fmt: skip
    return rows


def unpack(rows: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
    """Write the states of ``rows`` (see :func:`pack`) back into ``rngs``."""
    for row, rng in zip(rows.tolist(), rngs, strict=True):
        rng.bit_generator.state = {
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
def next_uint64(rows: np.ndarray) -> np.uint64:
    """One 64-bit output of generator ``i``: a step of the 128-bit LCG, then XSL-RR."""
    high, low = rows[0], rows[1]
    product_low = low * _MULTIPLIER_LOW
    product_high = _high_product(low, _MULTIPLIER_LOW) + low * _MULTIPLIER_HIGH
    product_high += high * _MULTIPLIER_LOW
    new_low = product_low + rows[3]
    carry = _U1 if new_low < product_low else _U0
    new_high = product_high + rows[2] + carry
    rows[0], rows[1] = new_high, new_low
    value = new_high ^ new_low
    rotation = new_high >> _U58
    return (value >> rotation) | (value << ((_U0 - rotation) & _U63))


@njit(cache=True, nogil=True, _nrt=False)
def next_uint32(rows: np.ndarray) -> np.uint64:
    """One 32-bit output: the high half of the last 64-bit output if it is buffered,
    else the low half of a new one (whose high half is buffered)."""
    if rows[4] != _U0:
        rows[4] = _U0
        return rows[5]
    value = next_uint64(rows)
    rows[4] = _U1
    rows[5] = value >> _U32
    return value & _LOW32


@njit(cache=True, nogil=True, _nrt=False)
def uniform(rows: np.ndarray) -> float:
    """``rng.random()`` of generator ``i``: a float in [0, 1)."""
    return float(next_uint64(rows) >> _U11) * _DOUBLE_UNIT


@njit(cache=True, nogil=True, _nrt=False)
def integers(rows: np.ndarray, low: int, high: int) -> int:
    """``rng.integers(low, high)`` of generator ``i`` for ``0 < high - low < 2**32``."""
    if high - low == 1:
        return low  # numpy draws nothing for a single value
    span = np.uint64(high - low)  # values low … high - 1: Lemire's draw on [0, span)
    product = next_uint32(rows) * span
    leftover = product & _LOW32
    if leftover < span:
        threshold = (_LOW32 - (span - _U1)) % span
        while leftover < threshold:
            product = next_uint32(rows) * span
            leftover = product & _LOW32
    return low + int(product >> _U32)
