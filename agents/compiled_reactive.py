"""``reactive`` compiled over all its robots: :class:`ReactiveBatch`.

:class:`ReactiveBatch` is the batched twin of :class:`agents.reactive.ReactivePolicy`
(and so of ``memory_only``, which is ``reactive`` with ``restart_sweep=False``): the
same parameters, checked the same way, and for every robot the same actions and
behaviour labels as a ``ReactivePolicy`` reset with that robot's generator and
knowledge, step for step over whole episodes (``tests/agents/test_compiled_reactive.py``
drives both on the same observations). The rules are compiled with numba
(:mod:`agents.compiled.reactive_rules`); the Python policy stays the readable
reference. The same compiled step serves
:class:`~agents.compiled_stigmergic.StigmergicBatch`, whose robots are reactive robots
with the pheromone switches on (:mod:`agents.compiled.stigmergic_rules`).

Each robot's random draws come from a copy of its own generator's PCG64 state
(:mod:`stigmergy.draws`), so they are the numbers the Python policy draws;
:meth:`ReactiveBatch.sync_generators` writes the advanced states back.

## The compiled entry point
:meth:`ReactiveBatch.kernel` returns ``(act_all, state)`` for loops that are compiled
themselves (:meth:`stigmergy.world.World.run`). ``act_all`` is an ``@njit`` function,
callable from Python or from another ``@njit`` function, as::

    act_all(state, readings, actions_out, codes_out)

* ``state``: the tuple of the policy's arrays (``agents.compiled.layout.STATE_NAMES``
  names them), updated in place; pass the same tuple every step.
* ``readings``: the tuple of every sensor's reading array, in the order of the sensor
  table (:data:`stigmergy.sensor_table.SENSORS`), rows in the order of the robots given
  to ``reset``. The built-in sensors lead it, in the order of
  :class:`stigmergy.kernels.SensorReadings` (:data:`OBSERVATION_KEYS`): ``laser,
  colour, thermal, heading, carrying, blocked, stage, pheromone_own,
  pheromone_others``; a custom sensor's reading follows them and is not read here.
* ``actions_out``: (n,) int64, receives the Discrete action ids (with the deposit
  level, 0 for the reactive robot); ``codes_out``: (n,) int64, receives indices into
  :attr:`ReactiveBatch.behaviours`.

It returns nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit

from agents.batch import BatchPolicy
from agents.compiled import layout, memory, reactive_rules, stigmergic_rules
from agents.compiled.layout import BOX_COL_MAX, BOX_ROW_MIN, COL, LAST_MOTION, ROW
from agents.reactive import ReactivePolicy
from stigmergy import draws
from stigmergy.constants import N_MOTIONS
from stigmergy.kernels import SensorReadings

#: ``agents.compiled.rules_digest()`` of the rules this entry point was compiled from: an
#: edit of a rule must change this file too, or numba would load the stale compiled entry
#: point from its cache (a test holds the two equal).
RULES_DIGEST = "29a0076c61a79a26"

#: Parameters of ReactivePolicy that the compiled rules implement.
_COMPILED_PARAMS = frozenset(
    {
        "watchdog", "watchdog_repeats", "watchdog_window", "lane_spacing", "waypoint_step",
        "resource_heat", "min_heat", "heat_patience", "wall_wait", "restart_sweep",
    }
)  # fmt: skip
#: Switches of ReactivePolicy to other readings of the paper, which the compiled rules
#: implement only at these values (the defaults: today's robot).
_DEFAULT_ONLY = {"diagonal": False, "lap": True, "approach_origin": False, "hot_cell_target": True}
#: The observation keys a kernel takes, in its argument order (module docstring).
OBSERVATION_KEYS = SensorReadings._fields


class ReactiveBatch(BatchPolicy):
    """``reactive`` for many robots at once, compiled; see the module docstring.

    Args:
        **params: The parameters of :class:`~agents.reactive.ReactivePolicy`, with its
            defaults and its checks (a bad value raises the same ``ValueError``).

    Raises:
        ValueError: for a parameter the compiled rules do not implement (see
            :meth:`supports`).
    """

    name = "reactive"
    behaviours = layout.REACTIVE_LABELS
    #: The per-robot policy it is the twin of, and that policy's parameters it compiles.
    reference_class: type[ReactivePolicy] = ReactivePolicy
    compiled_params = _COMPILED_PARAMS

    def __init__(self, **params: Any) -> None:
        super().__init__()
        unknown = self._not_compiled(params)
        if unknown:
            raise ValueError(
                f"{type(self).__name__} does not implement {', '.join(unknown)}: "
                f"run {self.reference_class.__name__} per robot"
            )
        # The reference policy checks the parameters and derives what the rules use.
        self.reference = self.reference_class(**params)
        self.params = dict(params)

    @classmethod
    def supports(cls, params: Mapping[str, Any]) -> bool:
        """Whether the compiled rules compute ``reference_class(**params)`` exactly: every
        parameter is one they implement."""
        return not cls._not_compiled(params)

    @classmethod
    def _not_compiled(cls, params: Mapping[str, Any]) -> list[str]:
        """The parameters (as ``name`` or ``name=value``) the compiled rules do not
        implement."""
        unknown = []
        for name, value in sorted(params.items()):
            if name in _DEFAULT_ONLY:
                if not (isinstance(value, bool) and value == _DEFAULT_ONLY[name]):
                    unknown.append(f"{name}={value!r}")
            elif name not in cls.compiled_params:
                unknown.append(name)
        return unknown

    def on_reset(self) -> None:
        knowledge = self.knowledge[0]
        if any(k != knowledge for k in self.knowledge):
            raise ValueError(f"{type(self).__name__}: its robots must share one world's knowledge")
        reference, n = self.reference, self.n_robots
        reference.knowledge = knowledge
        reference.on_reset()  # checks what depends on the world, derives the rest
        params = np.zeros(layout.N_PARAMS, dtype=np.int64)
        params[layout.P_WATCHDOG] = reference.use_watchdog
        params[layout.P_REPEATS] = reference.watchdog_repeats
        params[layout.P_WINDOW] = reference.watchdog_window
        params[layout.P_SPACING] = reference.spacing
        params[layout.P_HALF_WIDTH] = reference.half_width
        params[layout.P_WAYPOINT_STEP] = reference.waypoint_step
        params[layout.P_HEAT_PATIENCE] = reference.heat_patience
        params[layout.P_WALL_WAIT] = reference.wall_wait
        params[layout.P_RESTART_SWEEP] = reference.restart_sweep
        params[layout.P_COLLECT_B] = reference.collect_type_b
        params[layout.P_HEAT_RADIUS] = reference.heat_radius
        thresholds = np.zeros(layout.N_THRESHOLDS, dtype=np.float64)
        thresholds[layout.T_RESOURCE_HEAT] = reference.resource_heat
        thresholds[layout.T_MIN_HEAT] = reference.min_heat
        self.set_parameters(params, thresholds)
        b_heat = np.array(reference._b_heat, dtype=np.float64)
        store, origin, counts = memory.new_memory(n)
        # Cells within heat_radius + 4 of a robot: the most known type B near it.
        reach_cells = (2 * (reference.heat_radius + 4) + 1) ** 2
        self.rng_states = draws.pack(self.rngs)
        self.state = (
            params, thresholds, b_heat, layout.initial_ints(n),
            np.zeros((n, layout.QUEUE_CAPACITY), dtype=np.int64), store, origin, counts,
            *memory.new_watchdog(n, reference.watchdog_window), self.rng_states,
            np.zeros(9, dtype=np.float64), np.zeros((reach_cells, 2), dtype=np.int64),
        )  # fmt: skip
        self.actions = np.zeros(n, dtype=np.int64)

    def set_parameters(self, params: np.ndarray, thresholds: np.ndarray) -> None:
        """Write the subclass's own parameter columns (``P_``, ``T_``) from
        :attr:`reference`, reset; the reactive robot's stay 0."""

    def kernel(self) -> tuple[Any, tuple]:
        """``(act_all, state)``: the compiled step and its state (module docstring)."""
        return act_all, self.state

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """(n,) int64 action ids, one per robot; sets :attr:`behaviour_codes`."""
        readings = (observations[key] for key in OBSERVATION_KEYS)
        _act_all_flat(*self.state, *readings, self.actions, self.behaviour_codes)
        return self.actions.copy()

    def sync_generators(self) -> None:
        """Advance the robots' generators to where the compiled draws have taken their
        copies (as the per-robot policies would have advanced them)."""
        draws.unpack(self.rng_states, self.rngs)

    @property
    def watchdog_detections(self) -> np.ndarray:
        """(n,) int64 — loops each robot's watchdog has detected this episode."""
        return self.state[12][:, memory.WD_DETECTIONS].copy()


@njit(cache=True, nogil=True)
def act_all(state, readings, actions_out, codes_out) -> None:
    """Every robot's decision this step (see the module docstring for the arguments)."""
    (params, thresholds, b_heat, ints, queue, store, origin, counts,
     wd_keys, wd_visits, wd_slots, wd_meta, rng, work, near) = state  # fmt: skip
    laser, colour, thermal, heading, carrying, blocked, stage = readings[:7]
    pheromone_own, pheromone_others = readings[7], readings[8]
    grids, cells = store[0], store[1]
    for i in range(ints.shape[0]):
        if not memory.has_room(grids, cells, origin, counts, i, ints[i, ROW], ints[i, COL]):
            memory.make_room(store, origin, counts, i, ints[i, BOX_ROW_MIN : BOX_COL_MAX + 1])
            grids, cells = store[0], store[1]
        _act_one(
            params, thresholds, b_heat, ints, queue, grids, origin, cells, counts,
            wd_keys, wd_visits, wd_slots, wd_meta, rng, work, near, laser, colour, thermal,
            heading, carrying, blocked, stage, pheromone_own, pheromone_others, actions_out,
            codes_out, i,
        )  # fmt: skip


@njit(cache=True, nogil=True)
def _act_all_flat(
    params, thresholds, b_heat, ints, queue, store, origin, counts,
    wd_keys, wd_visits, wd_slots, wd_meta, rng, work, near, *arrays,
) -> None:  # fmt: skip
    """:func:`act_all` from flat arguments, the readings and outputs last: numba types a
    typed List (the memory ``store``) slowly from Python in a tuple or among star
    arguments, fast as a named argument."""
    state = (
        params, thresholds, b_heat, ints, queue, store, origin, counts,
        wd_keys, wd_visits, wd_slots, wd_meta, rng, work, near,
    )  # fmt: skip
    act_all(state, arrays[:9], arrays[9], arrays[10])


@njit(nogil=True, _nrt=False)
def _act_one(
    params, thresholds, b_heat, ints, queue, grids, origin, cells, counts,
    wd_keys, wd_visits, wd_slots, wd_meta, rng, work, near, laser, colour, thermal,
    heading, carrying, blocked, stage, pheromone_own, pheromone_others, actions_out,
    codes_out, i,
) -> None:  # fmt: skip
    """Robot ``i``'s decision, its memory made room for (no reference counting here)."""
    s = (
        params, thresholds, b_heat, ints, queue, grids[i], origin, cells[i, 0], cells[i, 1],
        cells[i, 2], counts, wd_keys, wd_visits, wd_slots, wd_meta, rng, work, near,
    )  # fmt: skip
    reactive_rules.read_observation(s, i, laser, colour, heading, carrying, blocked, stage)
    motion, label = reactive_rules.decide(s, i, thermal, pheromone_own[i], pheromone_others[i])
    ints[i, LAST_MOTION] = motion
    # encode_action(motion, level): the reactive robot's level is always 0
    actions_out[i] = motion + N_MOTIONS * stigmergic_rules.deposit_level(s, i, motion)
    codes_out[i] = label
