"""Markdown that generators write: figures rounded alike, tables, verdicts on targets."""

from __future__ import annotations


def num(value: float) -> str:
    """A measurement to three significant figures or so, thousands grouped."""
    if abs(value) >= 100:
        return f"{value:,.0f}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    if abs(value) >= 1:
        return f"{value:.2f}"
    return f"{value:.3f}"


def times(ratio: float) -> str:
    """A ratio, as ``2.41×``."""
    return f"{ratio:.2f}×" if ratio < 10 else f"{ratio:.1f}×"


def at_most(value: float, target: float) -> str:
    """``met``, or by how much a value that should stay under ``target`` missed it."""
    return "met" if value <= target else f"**missed** by {times(value / target)}"


def at_least(value: float, target: float) -> str:
    """``met``, or by how much a value that should reach ``target`` fell short."""
    return "met" if value >= target else f"**missed** by {times(target / value)}"


def table(header: list[str], rows: list[list[str]], align: str = "") -> str:
    """A Markdown table; ``align`` holds ``l`` or ``r`` per column (left by default)."""
    marks = ["---:" if a == "r" else "---" for a in align.ljust(len(header), "l")]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(marks) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def targets(rows: list[tuple[str, str, str]]) -> str:
    """A table of (target, what was measured, verdict) rows."""
    return table(["target", "measured", "verdict"], [list(row) for row in rows])


def part(*blocks: str) -> str:
    """A generated part: its non-empty blocks, a blank line between them."""
    return "\n\n".join(block for block in blocks if block) + "\n"
