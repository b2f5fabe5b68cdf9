"""Observation and action spaces, built once per config.

An action is one integer of ``Discrete(6 · n_deposit_levels)``: ``motion + 6 ·
deposit_level`` (:func:`~stigmergy.constants.encode_action`), so that the first six
ids are the bare motions. The environment also takes a ``(motion, deposit_level)``
pair.
An observation is a :class:`gymnasium.spaces.Dict` of the sensor readings below (the
entries of :data:`stigmergy.sensor_table.SENSORS`, which a test holds this table to), or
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
``odometry``              int64    (2,)      (row, col) from the start cell, by dead reckoning
========================  =======  ========  ===================================================

``k = 2 · pheromone_radius + 1``.

The bounds follow from the sensors alone — never from the team, the resources or the
arena — so that one space serves every world with the same sensors: the ranges above;
heat up to :func:`~stigmergy.sensor_table.max_heat` (every cell within ``heat_radius``
holding a resource, with the largest noise: 25.5 for the paper's sensor); both
pheromone windows up to :func:`~stigmergy.sensor_table.max_pheromone` (``d · (1 − e) /
e`` for the largest deposit ``d`` and the evaporation rate ``e``: 300 for the paper's).
Values near those bounds are rare; the ``normalised`` form (:mod:`stigmergy.forms`)
scales readings for learning.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from stigmergy.config import ForagingConfig
from stigmergy.constants import N_MOTIONS
from stigmergy.sensor_table import OBSERVATION_KEYS, SENSORS, Sensor

__all__ = ["OBSERVATION_KEYS", "action_space", "flat_space", "flatten_batch", "observation_space"]


def action_space(config: ForagingConfig) -> spaces.Discrete:
    return spaces.Discrete(N_MOTIONS * config.n_deposit_levels)


def observation_space(config: ForagingConfig, table: tuple[Sensor, ...] = SENSORS) -> spaces.Dict:
    """The Dict space of the sensors of ``table``, in table order."""
    return spaces.Dict({sensor.name: sensor.space(config) for sensor in table})


def flat_space(dict_space: spaces.Dict, keys: tuple[str, ...] = OBSERVATION_KEYS) -> spaces.Box:
    """The float32 Box of a Dict space's values concatenated in the order of ``keys``
    (a Dict space sorts its own keys)."""
    low = np.concatenate([dict_space[k].low.ravel() for k in keys])
    high = np.concatenate([dict_space[k].high.ravel() for k in keys])
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def flatten_batch(batch: dict[str, np.ndarray]) -> np.ndarray:
    """(n, D) float32 — per-robot arrays of a batch concatenated in the batch's key order
    (the observation's order)."""
    n = len(next(iter(batch.values())))
    return np.concatenate([value.reshape(n, -1) for value in batch.values()], axis=1).astype(
        np.float32
    )
