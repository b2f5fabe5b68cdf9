"""Policy parameters declared once: the schema that checks them, lays them out for
compiled code and writes their documentation.

A policy lists its parameters as a tuple of :class:`Param`; everything else follows
from that tuple:

* :func:`check` — a policy's keyword arguments to checked values (a bad value, or an
  unknown name, is one ``ValueError`` line that names it);
* :func:`record_dtype` — the numpy structured dtype of the parameter record that
  compiled rules read (``params.watchdog_window``), with the derived fields a policy
  adds (values it computes at reset from the parameters and the world's knowledge);
* :func:`docstring` — the ``Args:`` section of the policy's class docstring.

A parameter's kind is ``bool``, ``int`` or ``float``. An optional one (``optional=True``,
default None) stands for "derived from the world" and is resolved at reset into a
derived field; in the record it holds ``-1`` when None.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

_DTYPES = {bool: np.bool_, int: np.int64, float: np.float64}


@dataclass(frozen=True)
class Param:
    """One parameter of a policy.

    Attributes:
        name: Keyword argument and field name.
        kind: ``bool``, ``int`` or ``float``.
        default: Its value when not given (None for an optional one).
        doc: One sentence or two for the docstring: what it does, with its unit.
        low, high: Inclusive bounds of a number (None: unbounded).
        optional: None is allowed (the value is then derived at reset).
    """

    name: str
    kind: type
    default: Any
    doc: str
    low: float | None = None
    high: float | None = None
    optional: bool = False

    def __post_init__(self) -> None:
        if self.kind not in _DTYPES:
            raise TypeError(f"parameter {self.name}: kind {self.kind!r} is not bool, int or float")
        if self.default is not None or not self.optional:
            self.check(self.default)

    def check(self, value: Any) -> Any:
        """``value`` in the parameter's plain Python type, or a one-line ``ValueError``."""
        if value is None and self.optional:
            return None
        name, kind = self.name, self.kind
        if kind is bool:
            if not isinstance(value, bool | np.bool_):
                raise ValueError(f"{name}={value!r}: must be true or false")
            return bool(value)
        allowed = self._range_text()
        if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
            what = "an integer" if kind is int else "a number"
            raise ValueError(f"{name}={value!r}: must be {what}{allowed}")
        if kind is int and not float(value).is_integer():
            raise ValueError(f"{name}={value!r}: must be an integer{allowed}")
        number = kind(value)
        if (self.low is not None and number < self.low) or (
            self.high is not None and number > self.high
        ):
            raise ValueError(f"{name}={value!r}: must be{allowed}")
        return number

    def _range_text(self) -> str:
        low, high = self.low, self.high
        if low is not None and high is not None:
            return f" in [{low}, {high}]"
        if low is not None:
            return f" >= {low}"
        if high is not None:
            return f" <= {high}"
        return ""

    def describe(self) -> str:
        """``name: doc (default …)``, one docstring entry."""
        default = "derived from the world" if self.default is None else repr(self.default)
        return f"{self.name}: {self.doc} Default: {default}."


def check(schema: Sequence[Param], values: Mapping[str, Any], owner: str) -> dict[str, Any]:
    """Every parameter of ``schema``, from ``values`` or its default, checked.

    Raises:
        ValueError: one line naming an unknown parameter (and the valid ones) or a bad value.
    """
    known = {p.name: p for p in schema}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(
            f"{owner} has no parameter {', '.join(unknown)}; its parameters: "
            f"{', '.join(sorted(known))}"
        )
    return {name: p.check(values.get(name, p.default)) for name, p in known.items()}


def record_dtype(schema: Sequence[Param], derived: Iterable[tuple[str, Any]] = ()) -> np.dtype:
    """The aligned structured dtype of the parameter record: every parameter (an optional
    int as int64, -1 for None), then the ``derived`` ``(name, dtype)`` fields."""
    fields = [(p.name, _DTYPES[p.kind]) for p in schema]
    names = {name for name, _ in fields}
    for name, dtype in derived:
        if name in names:
            raise ValueError(f"derived parameter {name!r} shadows a declared one")
        fields.append((name, dtype))
        names.add(name)
    return np.dtype(fields, align=True)


def fill_record(record: np.ndarray, values: Mapping[str, Any]) -> None:
    """Write ``values`` (checked parameters and derived ones) into the one-element
    parameter ``record``; None becomes -1."""
    for name in record.dtype.names:
        if name not in values:
            raise KeyError(f"parameter record field {name!r} has no value")
        value = values[name]
        record[0][name] = -1 if value is None else value


def docstring(schema: Sequence[Param], indent: str = "    ") -> str:
    """The ``Args:`` section of a class docstring, one entry per parameter."""
    lines = ["Args:"]
    for p in schema:
        lines.append(f"{indent}{p.describe()}")
    return "\n".join(lines)


def defaults(schema: Sequence[Param]) -> dict[str, Any]:
    """Every parameter at its default."""
    return {p.name: p.default for p in schema}
