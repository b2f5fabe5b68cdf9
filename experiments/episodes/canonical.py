"""Canonical JSON and the stable hashes that key stored episodes.

Two configurations that mean the same thing must hash the same on every machine and in
every process, so keys come from :mod:`hashlib` over a canonical JSON text (sorted keys,
no whitespace, floats written by ``repr``), never from Python's salted ``hash()``.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def plain(value: Any, where: str = "") -> Any:
    """``value`` as plain JSON types: dicts with str keys, lists, str, int, float, bool, None.

    Args:
        value: What to convert.
        where: The name of ``value`` (``"reference.moves"``), for the messages.

    Raises:
        TypeError: for a value with no JSON form (a class, a function, an array of objects).
        ValueError: for a NaN or infinite float, which JSON cannot round-trip.
    """
    if isinstance(value, Mapping):
        prefix = f"{where}." if where else ""
        return {str(key): plain(item, f"{prefix}{key}") for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [plain(item, f"{where}[{i}]") for i, item in enumerate(value)]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), where)
    if isinstance(value, np.generic):
        return plain(value.item(), where)
    named = f"{where}={value!r}" if where else repr(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{named} has no canonical JSON form: give a finite number")
        return value
    if value is None or isinstance(value, bool | int | str):
        return value
    raise TypeError(f"{named} (a {type(value).__name__}) has no canonical JSON form")


def canonical_json(value: Any) -> str:
    """The one JSON text of ``value``: sorted keys, compact separators, ASCII only."""
    return json.dumps(plain(value), sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def stable_hash(value: Any, length: int = 20) -> str:
    """Hex SHA-256 of :func:`canonical_json`, cut to ``length`` characters (80 bits by default)."""
    digest = hashlib.sha256(canonical_json(value).encode("ascii")).hexdigest()
    return digest[:length]
