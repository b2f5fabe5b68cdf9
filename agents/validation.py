"""Checks of policy parameters, shared by every policy that takes them.

Each returns the value in its plain Python type or raises a ``ValueError`` that
names the parameter, the value given and what is allowed.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def check_bool(name: str, value: Any) -> bool:
    """``value`` if it is ``True`` or ``False``."""
    if not isinstance(value, bool):
        raise ValueError(f"{name}={value!r}: must be true or false")
    return value


def check_int(name: str, value: Any, low: int) -> int:
    """``value`` as an int if it is an integer (not a bool) of at least ``low``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}={value!r}: must be an integer >= {low}")
    if value < low:
        raise ValueError(f"{name}={value!r}: must be >= {low}")
    return int(value)


def check_float(name: str, value: Any, low: float, high: float = float("inf")) -> float:
    """``value`` as a float if it is a number (not a bool) in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name}={value!r}: must be a number in [{low}, {high}]")
    if not low <= value <= high:
        raise ValueError(f"{name}={value!r}: must lie in [{low}, {high}]")
    return float(value)


def check_optional(name: str, value: Any, check: Any, *bounds: Any) -> Any:
    """None, or ``value`` passed through ``check(name, value, *bounds)``."""
    return None if value is None else check(name, value, *bounds)
