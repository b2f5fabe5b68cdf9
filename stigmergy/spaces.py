"""Observation and action spaces, built once per config.

An action is one integer of ``Discrete(6 · n_deposit_levels)``: ``motion + 6 ·
deposit_level`` (:func:`~stigmergy.constants.encode_action`), so that the first six
ids are the bare motions. The environment also takes a ``(motion, deposit_level)``
pair.
An observation is a :class:`gymnasium.spaces.Dict` of the sensor readings below, or
(``observation_form="flat"``) the same values concatenated, in this order, into one
float32 :class:`~gymnasium.spaces.Box`; :mod:`stigmergy.forms` has the other vector
forms (normalised, and the order and dtype of gymnasium's ``FlattenObservation``).

========================  =======  ========  ===================================================
key                       dtype    shape     meaning
========================  =======  ========  ===================================================
``laser``                 int64    (1,)      free cells ahead, 0 … laser_range
``colour``                float32  (2,)      [green, blue] under the robot, 0 … 10
``thermal``               float32  (3, 3)    heat ahead; rows far → near, columns left → right
``heading``               int64    (1,)      compass, 0 = north … 7 = north-west (clockwise)
``carrying``              int64    (1,)      0 nothing, 1 type A, 2 type B
``blocked``               int64    (1,)      1 if this step's forward move was blocked
``stage``                 int64    (1,)      1 once type B has become a target
``pheromone_own``         float32  (k, k)    own field around the robot, row 0 ahead
``pheromone_others``      float32  (k, k)    sum of the other robots' fields, same window
========================  =======  ========  ===================================================

``k = 2 · pheromone_radius + 1``.

The bounds follow from the sensors alone — never from the team, the resources or the
arena — so that one space serves every world with the same sensors: the ranges above;
heat up to :func:`max_heat` (every cell within ``heat_radius`` holding a resource, with
the largest noise: 25.5 for the paper's sensor); both pheromone windows up to
:func:`max_pheromone` (``d · (1 − e) / e`` for the largest deposit ``d`` and the
evaporation rate ``e``: 300 for the paper's). Values near those bounds are rare; the
``normalised`` form (:mod:`stigmergy.forms`) scales readings for learning.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from stigmergy.config import ForagingConfig
from stigmergy.constants import COLOUR_FULL_SCALE, N_HEADINGS, N_MOTIONS
from stigmergy.heat import gradient_offsets
from stigmergy.sensors import THERMAL_DEPTH

OBSERVATION_KEYS = (
    "laser",
    "colour",
    "thermal",
    "heading",
    "carrying",
    "blocked",
    "stage",
    "pheromone_own",
    "pheromone_others",
)


def action_space(config: ForagingConfig) -> spaces.Discrete:
    return spaces.Discrete(N_MOTIONS * config.n_deposit_levels)


def max_pheromone(config: ForagingConfig) -> float:
    """Upper bound of any cell of a robot's field, and of the sum of all robots' fields.

    Robots never share a cell, so a step adds at most ``d = (n_deposit_levels - 1) ·
    deposit_unit`` to any cell over all fields together; diffusion averages a cell with
    its neighbours, which never raises the largest value, and evaporation then keeps the
    share ``1 - e``. So after ``t`` steps no cell of the summed field exceeds
    ``d · min(t, (1 - e) / e)``, whatever the team's size: ``d · (1 - e) / e`` unless
    evaporation is so slow that the episode ends first (``t = max_cycles``).
    """
    laid = (config.n_deposit_levels - 1) * config.deposit_unit
    rate = config.evaporation_rate
    kept_steps = float(config.max_cycles)
    if rate > 0:
        kept_steps = min(kept_steps, (1.0 - rate) / rate)
    # The margin covers float32 rounding of the fields; the floor keeps the Box non-empty.
    return float(np.clip(1.01 * laid * kept_steps, 1.0, np.finfo(np.float32).max))


def max_heat(config: ForagingConfig) -> float:
    """Upper bound of a thermal reading: every cell within ``heat_radius`` of the cell
    holding a resource (one resource per cell at most), with the largest noise."""
    _, gradient = gradient_offsets(config.heat_radius)
    return float(gradient.sum()) * (1.0 + config.thermal_noise)


def observation_space(config: ForagingConfig) -> spaces.Dict:
    """The Dict space of the readings; its bounds depend only on the sensors' physics
    (ranges, noise, the pheromone's deposit and evaporation), never on the team, the
    resources or the arena, so that a model trained in one world loads into another
    with the same sensors."""
    side = 2 * config.pheromone_radius + 1
    most_pheromone = max_pheromone(config)

    def integer(high: int) -> spaces.Box:
        return spaces.Box(0, high, shape=(1,), dtype=np.int64)

    def real(high: float, shape: tuple[int, ...]) -> spaces.Box:
        return spaces.Box(0.0, high, shape=shape, dtype=np.float32)

    return spaces.Dict(
        {
            "laser": integer(config.laser_range),
            "colour": real(COLOUR_FULL_SCALE, (2,)),
            "thermal": real(max_heat(config), (THERMAL_DEPTH, 3)),
            "heading": integer(N_HEADINGS - 1),
            "carrying": integer(2),
            "blocked": integer(1),
            "stage": integer(1),
            "pheromone_own": real(most_pheromone, (side, side)),
            "pheromone_others": real(most_pheromone, (side, side)),
        }
    )


def flat_space(dict_space: spaces.Dict) -> spaces.Box:
    """The float32 Box of a Dict space's values concatenated in OBSERVATION_KEYS order."""
    low = np.concatenate([dict_space[k].low.ravel() for k in OBSERVATION_KEYS])
    high = np.concatenate([dict_space[k].high.ravel() for k in OBSERVATION_KEYS])
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def flatten_batch(batch: dict[str, np.ndarray]) -> np.ndarray:
    """(n, D) float32 — per-robot arrays of a batch concatenated in OBSERVATION_KEYS order."""
    n = len(batch["laser"])
    return np.concatenate([batch[k].reshape(n, -1) for k in OBSERVATION_KEYS], axis=1).astype(
        np.float32
    )
