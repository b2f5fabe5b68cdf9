"""Policies written once, compiled: one robot's rules over named state, run for a team.

A :class:`CompiledPolicy` subclass writes a robot's decision once, as plain Python that
numba compiles, and gets everything else: the same function decides for every robot of
a team inside the compiled episode loop, for a team on the batched path, and for one
robot wherever a per-robot policy is expected (the play window, the per-robot path,
tests, a debugger under ``NUMBA_DISABLE_JIT=1``). The built-in ``reactive`` and
``stigmergic`` robots are written this way, and so is a user's own (see
``docs/extending.md``). A subclass declares:

* ``name`` and ``behaviours``, the label table its decisions index;
* ``params``: its parameters, a tuple of :class:`agents.params.Param` (checked, laid out
  as the record ``params`` the rules read, documented from one declaration);
* ``robot``: the fields of one robot's state, ``(name, dtype)`` or ``(name, dtype,
  shape)``: a record of them per robot, zero at reset (then :meth:`on_reset`);
* ``decide``: an ``@njit`` function ``decide(robot, params, sensed, rng) -> (action id,
  behaviour code)``:

  - ``robot`` — the robot's record: ``robot.steps += 1`` writes its state;
  - ``params`` — the team's parameter record (``params.every``), read only;
  - ``sensed`` — the robot's readings, a named tuple of the observation's keys in the
    sensor table's order: a reading of shape (1,) as a number (``sensed.laser``), the
    others as arrays (``sensed.thermal``, (3, 3));
  - ``rng`` — the robot's generator state, (6,) uint64: draw with
    :func:`stigmergy.draws.uniform` and :func:`~stigmergy.draws.integers`, which give
    the numbers the robot's own ``numpy.random.Generator`` would;
  - it returns the Discrete action id ``motion + 6 · deposit_level`` and an index into
    ``behaviours``.

and optionally ``hooks`` (a named tuple of ``@njit`` functions, passed to ``decide``
first: what a subclass replaces to change a built-in's rules, compiled), ``memory =
True`` (``decide`` then gets the robot's cell memory, :mod:`agents.rules.memory`, after
``params``), ``derived`` with :meth:`derive` (parameter fields computed at reset from the
world's knowledge), :meth:`validate` (checks across parameters), ``counters`` (``(field,
what one count is)`` of integer fields of the robot's record that count events: each
robot's value at the end lands in the episode's records) and ``refcounting =
False`` (for rules that allocate nothing: their array views are then passed without
reference counting, which is faster).

The team step is generated once per class into a small module (cached on disk under a
hash of its text, the class's module and every source file the step compiles, so that
an edit anywhere else recompiles nothing) and is what :meth:`kernel` offers the
compiled episode loop.
"""

from __future__ import annotations

import operator
import types
from collections.abc import Mapping, Sequence
from functools import cache
from typing import Any, ClassVar

import numba
import numpy as np
from numba.core.registry import CPUDispatcher

from agents import params as schema
from agents.batch import BatchPolicy
from agents.params import Param
from stigmergy import draws, jit_cache
from stigmergy.knowledge import Knowledge
from stigmergy.sensor_table import SENSORS


class CompiledPolicy(BatchPolicy):
    """Base class of compiled policies; see the module docstring."""

    name: ClassVar[str] = "compiled"
    behaviours: tuple[str, ...] = ("idle",)
    params: ClassVar[tuple[Param, ...]] = ()
    robot: ClassVar[Sequence[tuple]] = ()
    decide: ClassVar[Any] = None
    hooks: ClassVar[Any] = None
    memory: ClassVar[bool] = False
    derived: ClassVar[Sequence[tuple[str, Any]]] = ()
    refcounting: ClassVar[bool] = True
    counters: ClassVar[Sequence[tuple[str, str]]] = ()

    def __init__(self, **params: Any) -> None:
        BatchPolicy.__init__(self)
        cls = type(self)
        #: The checked parameters, by name (None for an optional one left to the world).
        self.values = schema.check(cls.params, params, cls.name)
        self.validate(self.values)
        self.robots = np.zeros(0, dtype=cls.robot_dtype())
        self.state: tuple = ()

    # -- what a subclass may override ------------------------------------------------

    def validate(self, values: Mapping[str, Any]) -> None:
        """Checks across parameters; raise a one-line ``ValueError``."""

    def derive(self, values: Mapping[str, Any], knowledge: Knowledge) -> dict[str, Any]:
        """Values of the ``derived`` fields (and of optional parameters left None), from
        the parameters and the world's knowledge, at reset."""
        return {}

    def new_memory(self, n: int, params: np.ndarray, knowledge: Knowledge) -> tuple:
        """The team's memory store, for a policy with ``memory = True``."""
        raise NotImplementedError(f"{type(self).__name__} sets memory = True: define new_memory")

    def on_reset(self) -> None:
        """Hook: set robots' initial fields in :attr:`robots` (all zero before)."""

    # -- the dtypes ----------------------------------------------------------------------

    @classmethod
    def robot_dtype(cls) -> np.dtype:
        """The structured dtype of one robot's record (one object per class: numba types an
        array from Python fast only when it has seen its dtype object before)."""
        return _dtype_of(cls.robot)

    @classmethod
    def params_dtype(cls) -> np.dtype:
        """The structured dtype of the parameter record (one object per declaration)."""
        return _params_dtype_of(tuple(cls.params), tuple(cls.derived))

    # -- an episode ----------------------------------------------------------------------

    def prepare_reset(self) -> None:
        """Build the team's state from the checked parameters and the world's knowledge
        (:meth:`BatchPolicy.reset` calls it before :meth:`on_reset`)."""
        cls, n = type(self), self.n_robots
        knowledge = self.knowledge[0]
        if any(k != knowledge for k in self.knowledge):
            raise ValueError(f"{cls.__name__}: its robots must share one world's knowledge")
        self._read = operator.itemgetter(*_reading_names(self.observation_space))
        values = {**self.values, **self.derive(self.values, knowledge)}
        record = np.zeros(1, dtype=cls.params_dtype())
        schema.fill_record(record, values)
        #: Every field of the parameter record, by name, as the rules read it.
        self.resolved = values
        self.params_record = record
        self.robots = np.zeros(n, dtype=cls.robot_dtype())
        self.rng_states = draws.pack(self.rngs)
        store = self.new_memory(n, record, knowledge) if cls.memory else ()
        robots, params = self.robots, record
        if jit_disabled():  # plain Python: records whose fields read as attributes
            robots, params = Records(robots), Records(params)
        self.state = (robots, params, self.rng_states, store)
        self.actions = np.zeros(n, dtype=np.int64)
        self._steps = team_step(cls)

    def robot_state(self, i: int = 0) -> dict[str, Any]:
        """Robot ``i``'s record as plain Python values (arrays as lists), by field."""
        record = self.robots[i]
        return {name: record[name].tolist() for name in self.robots.dtype.names}

    def counter_values(self) -> list[dict[str, int]]:
        """Each robot's :attr:`counters` (fields of its record that count events), by name."""
        names = [name for name, _ in type(self).counters]
        return [{name: int(robot[name]) for name in names} for robot in self.robots]

    def kernel(self) -> tuple[Any, tuple]:
        """``(act, state)``: the compiled team step and its state, for the compiled loop:
        ``state = act(state, readings, actions_out, codes_out)``; hand the last state back
        with :meth:`take_state`."""
        return self._steps.act, self.state

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """(n,) int64 action ids, one per robot; sets :attr:`behaviour_codes`."""
        store = call(self._steps.act_store, self.state, self._read(observations), self.actions,
                     self.behaviour_codes)  # fmt: skip
        if store is not self.state[3]:
            self.state = (*self.state[:3], store)
        return self.actions.copy()

    def act_one(self, observation: Mapping[str, np.ndarray]) -> int:
        """The action id of a policy reset for one robot, from that robot's observation
        (its arrays as the env gives them, no row axis): what :class:`~agents.batch.
        OneRobot` calls, without stacking the readings."""
        robots, params, rngs, store = self.state
        grown = call(self._steps.act_alone, robots, params, rngs, self.actions,
                     self.behaviour_codes, *store, *self._read(observation))  # fmt: skip
        if grown is not None:
            self.state = (*self.state[:3], grown)
        return int(self.actions[0])

    def take_state(self, state: tuple) -> None:
        """Keep ``state``, the one a compiled loop's last call of ``act`` returned."""
        self.state = state

    def sync_generators(self) -> None:
        """Advance the robots' generators to where the compiled draws have taken their
        copies of them."""
        draws.unpack(self.rng_states, self.rngs)

    def overridden_batch(self, observations: Mapping[str, np.ndarray], actions: Any) -> None:
        """This step's actions were chosen by hand (``stigmergy play``): the robots take in
        the readings and the motions as if they had chosen them, with a class's
        ``override_rule`` (``override_rule(..., action)``, the arguments of ``decide`` and
        the action taken); a class without one is left as it was."""
        if self._steps.override is not None:
            actions = np.asarray(actions, dtype=np.int64)
            self.state = (*self.state[:3], call(self._steps.override, self.state,
                                                self._read(observations), actions))  # fmt: skip


@cache
def _dtype_of(fields: Any) -> np.dtype:
    if isinstance(fields, np.dtype):
        return fields
    return np.dtype([tuple(field) for field in fields], align=True)


@cache
def _params_dtype_of(params: tuple, derived: tuple) -> np.dtype:
    return schema.record_dtype(params, derived)


class Records:
    """A structured array whose items read and write their fields as attributes, as numba's
    records do: what the rules get when they run as plain Python (``NUMBA_DISABLE_JIT=1``).
    (numpy's own records would give ``params.diagonal`` its method of that name.)"""

    def __init__(self, array: np.ndarray) -> None:
        self.array, self.shape = array, array.shape

    def __getitem__(self, i: int) -> _Fields:
        return _Fields(self.array, i)


class _Fields:
    __slots__ = ("_array", "_i")

    def __init__(self, array: np.ndarray, i: int) -> None:
        object.__setattr__(self, "_array", array)
        object.__setattr__(self, "_i", i)

    def __getattr__(self, name: str) -> Any:
        return self._array[name][self._i]

    def __setattr__(self, name: str, value: Any) -> None:
        self._array[name][self._i] = value


def _reading_names(observation_space: Any) -> tuple[str, ...]:
    """The observation keys in the sensor table's order (the order of the loop's readings)."""
    keys = set(getattr(observation_space, "spaces", {}) or ())
    names = tuple(s.name for s in SENSORS)
    if not keys:
        raise ValueError("compiled policies read the Dict observation (observation_form='dict')")
    missing = [name for name in names if name not in keys]
    if missing:
        raise ValueError(f"the observation lacks {', '.join(missing)}")
    return names


# -- the generated team step -------------------------------------------------------------


class TeamStep(types.SimpleNamespace):
    """The compiled entries of one policy class: ``act``, ``act_store`` (``act`` for
    Python callers, returning the memory store alone), ``act_alone`` (for one robot, on
    its own observation's arrays) and ``override`` (or None)."""


_STEPS: dict[type, TeamStep] = {}
#: Members of a memory store (:func:`agents.rules.memory.new_store`).
STORE_PARTS = ("grids", "cells", "meta", "visits")

_TEMPLATE = '''from collections import namedtuple

decide = _policy.decide
hooks = _policy.hooks
override_rule = getattr(_policy, "override_rule", None)
Sensed = namedtuple("Sensed", {names!r})


@njit(nogil=True, cache=CACHE{one_flags})
def one(robots, params, rngs, store, readings, actions, codes, i):
    sensed = Sensed({sensed})
    actions[i], codes[i] = decide({call})


@njit(nogil=True, cache=CACHE)
def act(state, readings, actions, codes):
    robots, params, rngs, store = state
    for i in range(robots.shape[0]):
{room}        one(robots, params, rngs, store, readings, actions, codes, i)
    return robots, params, rngs, store


@njit(nogil=True, cache=CACHE)
def act_store(state, readings, actions, codes):
    # From Python: only the memory store comes back (the records cost microseconds to box).
    return act(state, readings, actions, codes)[3]


@njit(nogil=True, cache=CACHE{one_flags})
def one_alone(robots, params, rngs, store, readings, actions, codes):
    i = 0
    sensed = Sensed({sensed_alone})
    actions[0], codes[0] = decide({call})


@njit(nogil=True, cache=CACHE)
def act_alone(robots, params, rngs, actions, codes, {flat_store}{flat_readings}):
    # One robot, its readings as its observation holds them (no row axis), every array an
    # argument of its own (numba types them from Python faster than tuples); the store
    # comes back only when it grew (None costs nothing to hand to Python).
    store = ({flat_store})
    readings = ({flat_readings})
{room_alone}    one_alone(robots, params, rngs, {alone_store}, readings, actions, codes)
    return {grown}
'''

_OVERRIDE = '''

@njit(nogil=True, cache=CACHE{one_flags})
def override_one(robots, params, rngs, store, readings, actions, i):
    sensed = Sensed({sensed})
    override_rule({call}, actions[i])


@njit(nogil=True, cache=CACHE)
def override(state, readings, actions):
    robots, params, rngs, store = state
    for i in range(robots.shape[0]):
{room}        override_one(robots, params, rngs, store, readings, actions, i)
    return store
'''


def team_step(cls: type[CompiledPolicy]) -> TeamStep:
    """The compiled team step of ``cls``, generated and loaded once per process
    (:func:`stigmergy.jit_cache.compile_module`: cached on disk under the sources it
    compiles, the class's module included)."""
    found = _STEPS.get(cls)
    if found is None:
        found = _STEPS[cls] = _generate(cls)
    return found


def _generate(cls: type[CompiledPolicy]) -> TeamStep:
    decide = cls.decide
    if not (isinstance(decide, CPUDispatcher) or jit_disabled() and callable(decide)):
        raise TypeError(
            f"{cls.__name__}.decide must be a numba @njit function, not "
            f"{type(decide).__name__}"
        )
    names = tuple(s.name for s in SENSORS)
    scalar = {name for name, shape in _reading_shapes().items() if shape == (1,)}
    args = (["hooks"] if cls.hooks is not None else []) + ["robots[i]", "params[0]"]
    args += (["memory_of(store, i)"] if cls.memory else []) + ["sensed", "rngs[i]"]
    fields = dict(
        names=names,
        sensed=", ".join(
            f"readings[{k}][i, 0]" if name in scalar else f"readings[{k}][i]"
            for k, name in enumerate(names)
        ),
        call=", ".join(args),
        room="        store = ensure_room(store, robots[i], i)\n" if cls.memory else "",
        room_alone="    grew = ensure_room(store, robots[0], 0)\n" if cls.memory else "",
        alone_store="grew" if cls.memory else "store",
        flat_store="".join(f"store_{k}, " for k in range(len(STORE_PARTS) if cls.memory else 0)),
        flat_readings=", ".join(f"reading_{k}" for k in range(len(names))),
        grown="grew if grew[0].shape != store[0].shape or grew[1].shape != store[1].shape "
        "else None" if cls.memory else "None",
        sensed_alone=", ".join(
            f"readings[{k}][0]" if name in scalar else f"readings[{k}]"
            for k, name in enumerate(names)
        ),
        one_flags="" if cls.refcounting else ", _nrt=False",
    )
    body = _TEMPLATE.format(**fields)
    if getattr(cls, "override_rule", None) is not None:
        body += _OVERRIDE.format(**fields)
    bound: dict[str, Any] = {"_policy": cls}
    if cls.memory:
        from agents.rules import memory

        bound |= {"ensure_room": memory.ensure_room, "memory_of": memory.memory_of}
    stem = f"team_{cls.__module__}_{cls.__qualname__}".replace(".", "_").replace("<", "_")
    module = jit_cache.compile_module(stem.replace(">", "_"), body, bound, _roots(cls))
    return TeamStep(act=module.act, act_store=module.act_store, act_alone=module.act_alone,
                    override=getattr(module, "override", None))  # fmt: skip


def _roots(cls: type[CompiledPolicy]) -> list[Any]:
    """The compiled functions a class's team step reaches: its decision, hooks, override."""
    roots: list[Any] = [cls.decide]
    if cls.hooks is not None:
        roots.append(cls.hooks)
    if getattr(cls, "override_rule", None) is not None:
        roots.append(cls.override_rule)
    return roots


def compiled_sources(cls: type[CompiledPolicy]) -> set[str]:
    """The source files that key the class's cached team step: those its compiled
    functions are written in or import constants from (:mod:`stigmergy.jit_cache`)."""
    return {str(path) for path in jit_cache.reachable_sources(_roots(cls))}


def _reading_shapes() -> dict[str, tuple[int, ...]]:
    """Each sensor's per-robot shape in a world of the default config (the table fixes
    which readings are numbers; their sizes may differ between worlds)."""
    from stigmergy.config import ForagingConfig

    config = ForagingConfig()
    return {s.name: tuple(s.space(config).shape) for s in SENSORS}


def call(function: Any, *args: Any) -> Any:
    """``function(*args)``, a compiled team step called from Python; as plain Python
    (``NUMBA_DISABLE_JIT=1``) with integers wrapping as compiled code wraps them (the
    watchdog's hash, the generator's words)."""
    if _JIT_DISABLED:
        with np.errstate(over="ignore"):
            return function(*args)
    return function(*args)


def jit_disabled() -> bool:
    """Whether numba runs the rules as plain Python (``NUMBA_DISABLE_JIT=1``)."""
    return _JIT_DISABLED


_JIT_DISABLED = bool(numba.config.DISABLE_JIT)  # read by numba once, at its import
