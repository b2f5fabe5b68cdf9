"""One word for what a comparison shows, shared by every table, summary and headline.

A comparison is *significant* when its Holm-adjusted p is below :data:`stats.ALPHA`; its
direction is then the side of 1 its ratio lies on. A comparison that is not significant
says "no detectable difference" only when its 95 % interval lies inside the band of
ratios too small to matter (within ±:data:`MARGIN`); otherwise the data cannot tell a
meaningful effect from none, and the verdict is "inconclusive".
"""

from __future__ import annotations

import math

from experiments.analysis import stats

#: Ratios within ``1 / (1 + MARGIN) … 1 + MARGIN`` are taken as too small to matter.
MARGIN = 0.10
#: Without a ratio (a value that is not positive), A12 within ``0.5 ± A12_MARGIN`` (a
#: negligible effect in Vargha and Delaney's terms) plays that part.
A12_MARGIN = 0.06

INCONCLUSIVE = "inconclusive"
NO_DIFFERENCE = "no detectable difference"


def direction_words(metric: str) -> tuple[str, str]:
    """``(below, above)``: what a significant ratio below and above 1 is called; for a time
    (``steps``) faster and slower, else lower and higher."""
    return ("faster", "slower") if metric == "steps" else ("lower", "higher")


def verdict(
    ratio: float,
    low: float,
    high: float,
    p_holm: float,
    metric: str = "steps",
    a12: float = math.nan,
    a12_low: float = math.nan,
    a12_high: float = math.nan,
) -> str:
    """``"faster"``/``"slower"`` (``"lower"``/``"higher"`` for a metric other than steps),
    :data:`NO_DIFFERENCE` or :data:`INCONCLUSIVE` for one comparison.

    Args:
        ratio, low, high: The Hodges–Lehmann ratio and its 95 % interval (NaN without one).
        p_holm: The Holm-adjusted p of the comparison in its family.
        metric: The figure compared (names the direction).
        a12, a12_low, a12_high: A12 and its interval, used where there is no ratio.
    """
    below, above = direction_words(metric)
    has_ratio = not math.isnan(ratio)
    if p_holm < stats.ALPHA:
        centre, neutral = (ratio, 1.0) if has_ratio else (a12, 0.5)
        if centre < neutral:
            return below
        if centre > neutral:
            return above
    if has_ratio:
        inside = 1 / (1 + MARGIN) <= low and high <= 1 + MARGIN
    else:
        inside = 0.5 - A12_MARGIN <= a12_low and a12_high <= 0.5 + A12_MARGIN
    return NO_DIFFERENCE if inside else INCONCLUSIVE


def row_verdict(row: object, metric: str = "steps") -> str:
    """:func:`verdict` of a row of a comparison table (its ``ratio``, ``ratio_ci_low``,
    ``ratio_ci_high``, ``p_holm`` and, where present, ``a12`` with its interval)."""
    nan = math.nan
    return verdict(
        float(row.ratio), float(row.ratio_ci_low), float(row.ratio_ci_high),
        float(row.p_holm), metric, float(getattr(row, "a12", nan)),
        float(getattr(row, "a12_ci_low", nan)), float(getattr(row, "a12_ci_high", nan)),
    )  # fmt: skip


def meaning_text() -> str:
    """What the verdict words mean, in a sentence."""
    return (
        f"A comparison is significant at Holm p < {stats.ALPHA}; one that is not is "
        f'"{NO_DIFFERENCE}" only when its 95 % CI of the ratio lies within '
        f"{1 / (1 + MARGIN):.3g}–{1 + MARGIN:.3g} (effects under {MARGIN:.0%} either way), "
        f'and "{INCONCLUSIVE}" otherwise: the data cannot tell a meaningful effect from none.'
    )
