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
world's knowledge), :meth:`validate` (checks across parameters) and ``refcounting =
False`` (for rules that allocate nothing: their array views are then passed without
reference counting, which is faster).

The team step is generated once per class into a small module (cached on disk under a
hash of its text, the class's module and every source file the step compiles, so that
an edit anywhere else recompiles nothing) and is what :meth:`kernel` offers the
compiled episode loop.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import inspect
import os
import sys
import types
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numba
import numpy as np
from numba.core.registry import CPUDispatcher

from agents import params as schema
from agents.batch import BatchPolicy
from agents.params import Param
from agents.rules.compiler import Hooks
from stigmergy import draws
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
        """The structured dtype of one robot's record."""
        fields = cls.robot
        if isinstance(fields, np.dtype):
            return fields
        return np.dtype([tuple(field) for field in fields], align=True)

    @classmethod
    def params_dtype(cls) -> np.dtype:
        """The structured dtype of the parameter record."""
        return schema.record_dtype(cls.params, cls.derived)

    # -- an episode ----------------------------------------------------------------------

    def prepare_reset(self) -> None:
        """Build the team's state from the checked parameters and the world's knowledge
        (:meth:`BatchPolicy.reset` calls it before :meth:`on_reset`)."""
        cls, n = type(self), self.n_robots
        knowledge = self.knowledge[0]
        if any(k != knowledge for k in self.knowledge):
            raise ValueError(f"{cls.__name__}: its robots must share one world's knowledge")
        self._layout = _reading_names(self.observation_space)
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

    def kernel(self) -> tuple[Any, tuple]:
        """``(act, state)``: the compiled team step and its state, for the compiled loop:
        ``state = act(state, readings, actions_out, codes_out)``; hand the last state back
        with :meth:`take_state`."""
        return self._steps.act, self.state

    def act_batch(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """(n,) int64 action ids, one per robot; sets :attr:`behaviour_codes`."""
        readings = tuple(observations[name] for name in self._layout)
        store = call(self._steps.act_store, self.state, readings, self.actions,
                     self.behaviour_codes)  # fmt: skip
        if store is not self.state[3]:
            self.state = (*self.state[:3], store)
        return self.actions.copy()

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
            readings = tuple(observations[name] for name in self._layout)
            actions = np.asarray(actions, dtype=np.int64)
            self.state = (*self.state[:3], call(self._steps.override, self.state, readings,
                                                actions))  # fmt: skip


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
    Python callers, returning the memory store alone) and ``override`` (or None)."""


_STEPS: dict[type, TeamStep] = {}

_TEMPLATE = '''"""The compiled team step of {owner}; generated, do not edit."""

from collections import namedtuple

from numba import njit

{policy_import}{memory_import}
decide = _policy.__dict__.get("decide") or _policy.decide
hooks = _policy.hooks
override_rule = getattr(_policy, "override_rule", None)
Sensed = namedtuple("Sensed", {names!r})


@njit(nogil=True, cache={cache}{one_flags})
def one(robots, params, rngs, store, readings, actions, codes, i):
    sensed = Sensed({sensed})
    actions[i], codes[i] = decide({call})


@njit(nogil=True, cache={cache})
def act(state, readings, actions, codes):
    robots, params, rngs, store = state
    for i in range(robots.shape[0]):
{room}        one(robots, params, rngs, store, readings, actions, codes, i)
    return robots, params, rngs, store


@njit(nogil=True, cache={cache})
def act_store(state, readings, actions, codes):
    # From Python: only the memory store comes back (the records cost microseconds to box).
    return act(state, readings, actions, codes)[3]
'''

_OVERRIDE = '''

@njit(nogil=True, cache={cache}{one_flags})
def override_one(robots, params, rngs, store, readings, actions, i):
    sensed = Sensed({sensed})
    override_rule({call}, actions[i])


@njit(nogil=True, cache={cache})
def override(state, readings, actions):
    robots, params, rngs, store = state
    for i in range(robots.shape[0]):
{room}        override_one(robots, params, rngs, store, readings, actions, i)
    return store
'''


def team_step(cls: type[CompiledPolicy]) -> TeamStep:
    """The compiled team step of ``cls``, generated and loaded once per process."""
    found = _STEPS.get(cls)
    if found is None:
        found = _STEPS[cls] = _generate(cls)
    return found


def _generate(cls: type[CompiledPolicy]) -> TeamStep:
    """Write, load (cached when the class is importable) and return the team step."""
    decide = cls.__dict__.get("decide") or cls.decide
    if not (isinstance(decide, CPUDispatcher) or jit_disabled() and callable(decide)):
        raise TypeError(
            f"{cls.__name__}.decide must be a numba @njit function, not "
            f"{type(decide).__name__}"
        )
    names = tuple(s.name for s in SENSORS)
    scalar = {name for name, shape in _reading_shapes().items() if shape == (1,)}
    args = (["hooks"] if cls.hooks is not None else []) + ["robots[i]", "params[0]"]
    args += (["memory_of(store, i)"] if cls.memory else []) + ["sensed", "rngs[i]"]
    module, qualname = cls.__module__, cls.__qualname__
    importable = bool(
        "." not in qualname
        and getattr(sys.modules.get(module), qualname, None) is cls
        and getattr(sys.modules.get(module), "__file__", None)
    )
    fields = dict(
        owner=f"{module}:{qualname}",
        policy_import=f"from {module} import {qualname} as _policy\n" if importable else "",
        memory_import=(
            "from agents.rules.memory import ensure_room, memory_of\n"
            if cls.memory
            else ""
        ),
        names=names,
        sensed=", ".join(
            f"readings[{k}][i, 0]" if name in scalar else f"readings[{k}][i]"
            for k, name in enumerate(names)
        ),
        call=", ".join(args),
        room="        store = ensure_room(store, robots[i], i)\n" if cls.memory else "",
        one_flags="" if cls.refcounting else ", _nrt=False",
    )
    has_override = getattr(cls, "override_rule", None) is not None
    text = _TEMPLATE.format(cache=importable, **fields)
    if has_override:
        text += _OVERRIDE.format(cache=importable, **fields)
    if importable:
        try:
            loaded = _load_cached(cls, text)
            return TeamStep(act=loaded.act, act_store=loaded.act_store,
                            override=getattr(loaded, "override", None))  # fmt: skip
        except OSError:  # no cache folder: compiled in this process
            text = text.replace("cache=True", "cache=False")
    namespace: dict[str, Any] = {"_policy": cls}
    exec(compile(text, f"<team step of {qualname}>", "exec"), namespace)
    return TeamStep(act=namespace["act"], act_store=namespace["act_store"],
                    override=namespace.get("override"))  # fmt: skip


def _reading_shapes() -> dict[str, tuple[int, ...]]:
    """Each sensor's per-robot shape in a world of the default config (the table fixes
    which readings are numbers; their sizes may differ between worlds)."""
    from stigmergy.config import ForagingConfig

    config = ForagingConfig()
    return {s.name: tuple(s.space(config).shape) for s in SENSORS}


def _load_cached(cls: type, text: str) -> Any:
    """Import the generated module ``text``, written under a name that hashes it, the
    class's module and every source file its functions compile."""
    digest = hashlib.sha256(text.encode())
    for path in sorted({inspect.getsourcefile(cls), *compiled_sources(cls)}):
        digest.update(path.encode() + b"\0" + Path(path).read_bytes())
    stem = f"team_{cls.__module__.replace('.', '_')}_{cls.__qualname__}_{digest.hexdigest()[:16]}"
    folder = Path(os.environ.get("STIGMERGY_CACHE") or Path.home() / ".cache" / "stigmergy")
    path = folder / "team_steps" / f"{stem}.py"
    if not path.is_file() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_text(text)
        temporary.replace(path)
    name = f"_stigmergy_{stem}"
    loaded = sys.modules.get(name)
    if loaded is not None:
        return loaded
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def compiled_sources(cls: type) -> set[str]:
    """The source files the class's team step may compile or take values from: the file
    of every compiled function it may call, and of every module those files import from
    (their constants are compiled in too), outside the installed libraries."""
    roots: list[Any] = [cls.__dict__.get("decide") or cls.decide]
    if cls.hooks is not None:
        roots.extend(cls.hooks.functions())
    override = getattr(cls, "override_rule", None)
    if override is not None:
        roots.append(override)
    if cls.memory:
        from agents.rules import memory

        roots.extend((memory.ensure_room, memory.memory_of))
    roots.append(draws.uniform)
    modules: set[str] = set()
    seen: set[int] = set()
    while roots:
        function = roots.pop()
        if id(function) in seen or not isinstance(function, CPUDispatcher):
            continue
        seen.add(id(function))
        python = function.py_func
        modules.add(python.__module__)
        roots.extend(_callees(python.__code__, python.__globals__))
    return {path for name in _imported_closure(modules) if (path := _source_of(name))}


def _callees(code: types.CodeType, namespace: Mapping[str, Any]) -> list[Any]:
    """Compiled functions a code object names: globals, attributes of module globals,
    members of global hooks, in nested code objects too."""
    found: list[Any] = []
    names = set(code.co_names)
    for name in names:
        value = namespace.get(name)
        if isinstance(value, CPUDispatcher):
            found.append(value)
        elif isinstance(value, Hooks):
            found.extend(value.functions())
        elif isinstance(value, types.ModuleType):
            for attribute in names:
                member = getattr(value, attribute, None)
                if isinstance(member, CPUDispatcher):
                    found.append(member)
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            found.extend(_callees(constant, namespace))
    return found


def _imported_closure(names: set[str]) -> set[str]:
    """``names`` and every module they import from (read from their ``import``
    statements), transitively, leaving out modules outside the project and the user's
    code (the standard library, site-packages)."""
    found: set[str] = set()
    pending = list(names)
    while pending:
        name = pending.pop()
        path = _source_of(name)
        if name in found or path is None:
            continue
        found.add(name)
        pending.extend(_imports_of(name, Path(path)))
    return found


def _imports_of(name: str, path: Path) -> list[str]:
    """The modules the source of module ``name`` imports from (absolute names)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    imported: list[str] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            imported.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}" if base else parent
            for alias in node.names:
                # ``from package import module`` needs the module, not the package
                module = f"{base}.{alias.name}"
                imported.append(module if module in sys.modules else base)
    return [module for module in imported if module in sys.modules]


def _source_of(name: str) -> str | None:
    """The source file of module ``name`` when it is the project's or a user's (not the
    standard library's or an installed library's), else None."""
    module = sys.modules.get(name)
    path = getattr(module, "__file__", None)
    if not path or not path.endswith(".py"):
        return None
    resolved = Path(path).resolve()
    if any(resolved.is_relative_to(folder) for folder in _library_folders()):
        return None
    return str(resolved)


def _library_folders() -> list[Path]:
    import site
    import sysconfig

    folders = {sysconfig.get_paths()[key] for key in ("stdlib", "platstdlib", "purelib", "platlib")}
    folders.update(getattr(site, "getsitepackages", list)())
    return [Path(folder).resolve() for folder in folders]


def call(function: Any, *args: Any) -> Any:
    """``function(*args)``, a compiled team step called from Python; as plain Python
    (``NUMBA_DISABLE_JIT=1``) with integers wrapping as compiled code wraps them (the
    watchdog's hash, the generator's words)."""
    if jit_disabled():
        with np.errstate(over="ignore"):
            return function(*args)
    return function(*args)


def jit_disabled() -> bool:
    """Whether numba runs the rules as plain Python (``NUMBA_DISABLE_JIT=1``)."""
    return bool(numba.config.DISABLE_JIT)
