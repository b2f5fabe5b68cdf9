"""Pheromone concentrations as colours: a pure-numpy heat map for the viewer.

Pheromone spans several decades within one run — a fresh deposit of a few units
next to trails evaporated to a thousandth of that — so concentrations are mapped
on a logarithmic scale between a ``low`` and a ``high`` bound, and every cell with
pheromone at all gets at least :data:`MIN_ALPHA` of opacity. A trace just above the
world's ``pheromone_floor`` is therefore faint but visible, and a cell without
pheromone is left untouched.

The colour ramp runs pale yellow → orange → red → dark purple, away from the
greens, blues and teals of resources and goals (the paper's figure 2).
"""

from __future__ import annotations

import numpy as np

#: Colour stops of the ramp, low to high concentration (RGB, 0–255).
RAMP_RGB = np.array(
    [(255, 240, 150), (253, 174, 60), (240, 90, 40), (190, 20, 60), (90, 10, 90)], dtype=np.float64
)
#: Opacity of the faintest pheromone and of the strongest.
MIN_ALPHA, MAX_ALPHA = 0.3, 0.9


def scale_bounds(
    pheromone_floor: float, deposit_unit: float, n_deposit_levels: int
) -> tuple[float, float]:
    """The (low, high) concentrations the ramp spans for a world's parameters.

    ``high`` is ten deposits at the highest level, where trails laid over and over
    saturate; ``low`` is the world's floor (below which pheromone is set to zero), or
    a hundred-thousandth of ``high`` when the world has no floor.
    """
    high = 10 * deposit_unit * max(n_deposit_levels - 1, 1)
    low = pheromone_floor if pheromone_floor > 0 else high * 1e-5
    return float(low), float(max(high, low * 10))


def log_scale(field: np.ndarray, low: float, high: float) -> np.ndarray:
    """Concentrations mapped to [0, 1] logarithmically between ``low`` and ``high``.

    Args:
        field: Any shape, pheromone concentrations ≥ 0.
        low: Concentration mapped to 0 (and everything below it).
        high: Concentration mapped to 1 (and everything above it).

    Returns:
        float64 array of ``field``'s shape.
    """
    if not 0 < low < high:
        raise ValueError(f"log_scale needs 0 < low < high; got low={low}, high={high}")
    clipped = np.clip(np.asarray(field, dtype=np.float64), low, high)
    return np.log(clipped / low) / np.log(high / low)


def ramp(level: np.ndarray) -> np.ndarray:
    """Colours of levels in [0, 1] along :data:`RAMP_RGB`; shape ``(*level.shape, 3)`` float64."""
    stops = np.linspace(0.0, 1.0, len(RAMP_RGB))
    flat = np.clip(np.asarray(level, dtype=np.float64), 0.0, 1.0).ravel()
    channels = [np.interp(flat, stops, RAMP_RGB[:, c]) for c in range(3)]
    return np.stack(channels, axis=-1).reshape(*np.shape(level), 3)


def overlay(base: np.ndarray, field: np.ndarray, low: float, high: float) -> np.ndarray:
    """``base`` with the heat map of ``field`` blended over every cell that has pheromone.

    Args:
        base: (h, w, 3) uint8 cell colours.
        field: (h, w) pheromone concentrations; cells ≤ 0 keep their colour exactly.
        low, high: Bounds of the logarithmic scale (see :func:`scale_bounds`).

    Returns:
        (h, w, 3) uint8, a new array.
    """
    if base.shape[:2] != field.shape:
        raise ValueError(f"overlay: base {base.shape[:2]} and field {field.shape} differ in shape")
    present = field > 0
    level = log_scale(field, low, high)
    alpha = (MIN_ALPHA + (MAX_ALPHA - MIN_ALPHA) * level)[..., None]
    blended = (1 - alpha) * base + alpha * ramp(level)
    image = base.copy()
    image[present] = np.rint(blended[present]).astype(np.uint8)
    return image


def colour_bar(length: int, base: tuple[int, int, int] = (255, 255, 255)) -> np.ndarray:
    """(length, 3) uint8 — the heat map over a cell of colour ``base`` (white: the floor),
    at ``length`` levels from the lowest concentration to the highest; for legends and
    for the palettes of GIFs."""
    level = np.linspace(0.0, 1.0, length)
    alpha = (MIN_ALPHA + (MAX_ALPHA - MIN_ALPHA) * level)[:, None]
    return np.rint((1 - alpha) * np.asarray(base) + alpha * ramp(level)).astype(np.uint8)
