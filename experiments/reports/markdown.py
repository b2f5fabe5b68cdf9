"""Markdown tables of a report and how their cells read: the report and its density
section both write with these."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pandas as pd


def cell(value: Any) -> str:
    """A table cell: ``–`` for NaN, whole numbers without decimals, three significant
    digits below 1 and one decimal above."""
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        if value.is_integer() and abs(value) < 1e9:
            return f"{value:.0f}"
        return f"{value:.3g}" if abs(value) < 1 else f"{value:.1f}"
    return str(value)


def percent(value: float) -> str:
    """A share in [0, 1] as a percentage with one decimal (``–`` for NaN)."""
    return "–" if math.isnan(value) else f"{100 * value:.1f} %"


def markdown_table(frame: pd.DataFrame, columns: Sequence[tuple[str, str]]) -> str:
    """A Markdown table of ``frame``'s ``(column, heading)`` pairs that exist in it."""
    present = [(c, h) for c, h in columns if c in frame.columns]
    lines = ["| " + " | ".join(h for _, h in present) + " |"]
    lines.append("|" + "|".join("---" for _ in present) + "|")
    for row in frame.to_dict("records"):
        lines.append("| " + " | ".join(cell(row[c]) for c, _ in present) + " |")
    return "\n".join(lines)
