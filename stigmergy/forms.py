"""Observation forms: the Dict of sensor readings, or one vector per robot.

``observation_form`` of the environment picks one:

==============  ===========================  ============================================
form            space                        values
==============  ===========================  ============================================
``dict``        ``Dict`` of the readings     the readings (:mod:`stigmergy.spaces`)
``flat``        float32 ``Box``, the Dict's  the readings concatenated in observation
                bounds                       order
``normalised``  float32 ``Box`` in [0, 1]    each reading mapped into [0, 1] (below), in
                                             observation order
``gymnasium``   float64 ``Box``              what ``gymnasium.wrappers.FlattenObservation``
                                             makes of the Dict: keys in alphabetical order
==============  ===========================  ============================================

``"flat"`` and ``"gymnasium"`` hold the same numbers in another order and dtype, so a
model trained on one does not run on the other: a model trained on
``FlattenObservation(gymnasium.make("stigmergy/Foraging-v0"))`` runs on
``observation_form="gymnasium"``, one trained on SuperSuit's vector envs on the form
those were built with.

Normalisation: a reading of bounded range (``laser``, ``colour``, ``heading``,
``carrying``, ``blocked``, ``stage``) is scaled linearly by the bounds of its space,
``(x - low) / (high - low)``: the laser by ``laser_range``, the colour by its full scale
10, the heading by 7. Heat and pheromone have bounds that are far above what a robot
meets, so they saturate instead: ``x / (x + h)`` with ``h`` from :data:`NORMALISING_HALF`
— 1 for heat (a resource's own cell reads 0.5), 1 pheromone unit for both pheromone
windows (one level-1 deposit of the default ``deposit_unit`` reads 0.5). Both maps
keep the order of readings, and neither depends on the team or the resources.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from stigmergy.spaces import OBSERVATION_KEYS, flat_space, flatten_batch

VECTOR_FORMS = ("flat", "normalised", "gymnasium")
OBSERVATION_FORMS = ("dict", *VECTOR_FORMS)

#: The reading that the normalised form maps to 0.5, for the readings that saturate.
NORMALISING_HALF: dict[str, float] = {"thermal": 1.0, "pheromone_own": 1.0, "pheromone_others": 1.0}


def vector_space(form: str, readings: spaces.Dict) -> spaces.Box:
    """The Box of a vector form (see the module docstring).

    Args:
        form: One of :data:`VECTOR_FORMS`.
        readings: The Dict space of the sensor readings.
    """
    if form == "flat":
        return flat_space(readings)
    if form == "normalised":
        size = flat_space(readings).shape[0]
        return spaces.Box(0.0, 1.0, shape=(size,), dtype=np.float32)
    if form == "gymnasium":
        return spaces.flatten_space(readings)
    raise ValueError(f"observation_form={form!r}: must be one of {OBSERVATION_FORMS}")


def encode(form: str, batch: dict[str, np.ndarray], readings: spaces.Dict) -> np.ndarray:
    """(n, D) — every robot's readings in a vector form.

    Args:
        form: One of :data:`VECTOR_FORMS`.
        batch: ``key → (n, ...)`` readings of n robots, the observation's keys.
        readings: The Dict space of the readings (its bounds scale the normalised form).
    """
    if form == "flat":
        return flatten_batch({key: batch[key] for key in OBSERVATION_KEYS})
    n = len(batch[OBSERVATION_KEYS[0]])
    if form == "normalised":
        parts = [_normalised(k, batch[k].reshape(n, -1), readings[k]) for k in OBSERVATION_KEYS]
        return np.concatenate(parts, axis=1).astype(np.float32)
    if form == "gymnasium":
        # A Dict space keeps its keys sorted; flattening concatenates them in that order.
        return np.concatenate(
            [batch[key].reshape(n, -1).astype(np.float64) for key in readings], axis=1
        )
    raise ValueError(f"observation_form={form!r}: must be one of {OBSERVATION_FORMS}")


def _normalised(key: str, values: np.ndarray, space: spaces.Box) -> np.ndarray:
    values = values.astype(np.float64)
    half = NORMALISING_HALF.get(key)
    if half is not None:
        return values / (values + half)
    low, high = space.low.ravel().astype(np.float64), space.high.ravel().astype(np.float64)
    return (values - low) / (high - low)
