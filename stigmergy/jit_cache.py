"""Compiled entry points cached on disk under the sources they compile.

numba caches a compiled function by its own file alone: an edit of a function it calls
in another file leaves the cached machine code stale, and a function that calls another
given to it (a policy's step) is not cached at all. :func:`compile_module` closes both
gaps. It takes the text of a small module (``body``) and the numba functions that text
calls by name (``names``), and

1. collects the source files of every numba function reachable from those
   (:func:`reachable_sources`: the names their code uses, its nested functions, the
   globals that are numba functions, the attributes of modules it reads, and tuples of
   numba functions);
2. writes the module into the cache folder (``$STIGMERGY_CACHE``, else
   ``~/.cache/stigmergy``), in ``compiled/`` under a file name that carries a hash of
   the text and of those sources' contents, so that numba's own cache of the module's
   functions (``cache=CACHE``) is found again only for the same code;
3. checks on load that the file holds that text, and rewrites it if not (a truncated
   or edited file heals, with a one-line warning);
4. compiles in memory, without a cache, when the folder cannot be written or a name
   is not importable from its module (defined in ``__main__``, say).

Editing a plot, a spec or any module the entry point does not compile changes no hash,
so recompiles nothing; editing a function it calls gives a new file, compiled afresh.

Example::

    module = compile_module(
        "double_step",
        "@njit(cache=CACHE)\\ndef run(x):\\n    return step(step(x))\\n",
        {"step": step},
    )
    module.run(3)

``body`` sees ``njit``, ``CACHE`` (True when the module is on disk) and ``names``.
"""

from __future__ import annotations

import dis
import hashlib
import importlib.util
import inspect
import os
import sys
import types
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from numba import njit
from numba.core.registry import CPUDispatcher

__all__ = ["cache_folder", "compile_module", "is_dispatcher", "reachable_sources"]

_LOADED: dict[tuple, types.ModuleType] = {}


def is_dispatcher(value: Any) -> bool:
    """Whether ``value`` is a numba function (``@njit``)."""
    return isinstance(value, CPUDispatcher)


def cache_folder() -> Path:
    """Where generated modules live: ``$STIGMERGY_CACHE`` or ``~/.cache/stigmergy``."""
    return Path(os.environ.get("STIGMERGY_CACHE") or Path.home() / ".cache" / "stigmergy")


def reachable_sources(roots: Iterable[Any]) -> list[Path]:
    """The source files of every numba function reachable from ``roots``, sorted."""
    seen: set[int] = set()
    files: set[Path] = set()
    pending = [root for root in roots]
    while pending:
        dispatcher = pending.pop()
        if id(dispatcher) in seen:
            continue
        seen.add(id(dispatcher))
        function = dispatcher.py_func
        files.add(Path(inspect.getsourcefile(function) or function.__code__.co_filename))
        for value, module_files in _used_values(function):
            files.update(module_files)
            pending.extend(_dispatchers_in(value))
    return sorted(files)


def _used_values(function: types.FunctionType) -> Iterable[tuple[Any, list[Path]]]:
    """What ``function``'s code reads by name, with the files of the modules read."""
    namespace = dict(function.__globals__)
    cells = zip(function.__code__.co_freevars, function.__closure__ or (), strict=True)
    namespace.update((name, cell.cell_contents) for name, cell in cells if _filled(cell))
    for code in _code_objects(function.__code__):
        for name in set(code.co_names) | set(code.co_freevars):
            if name not in namespace:
                continue
            value = namespace[name]
            if isinstance(value, types.ModuleType):
                # `module.attribute`: the attributes its code reads, and the module's file
                attributes = [getattr(value, a) for a in _attribute_reads(code, name)]
                if any(_dispatchers_in(a) for a in attributes):
                    yield attributes, [Path(value.__file__)] if value.__file__ else []
            else:
                yield value, []


def _filled(cell: Any) -> bool:
    try:
        cell.cell_contents  # noqa: B018 (an empty cell raises)
    except ValueError:
        return False
    return True


def _code_objects(code: types.CodeType) -> Iterable[types.CodeType]:
    yield code
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            yield from _code_objects(constant)


def _attribute_reads(code: types.CodeType, module_name: str) -> set[str]:
    """Attributes read from the global ``module_name`` in ``code``."""
    reads: set[str] = set()
    instructions = list(dis.get_instructions(code))
    for load, attribute in zip(instructions, instructions[1:], strict=False):
        if load.opname in ("LOAD_GLOBAL", "LOAD_DEREF") and load.argval == module_name:
            if attribute.opname in ("LOAD_ATTR", "LOAD_METHOD"):
                reads.add(attribute.argval)
    return reads


def _dispatchers_in(value: Any) -> list[Any]:
    """The numba functions ``value`` is or holds (a tuple or named tuple of them)."""
    if is_dispatcher(value):
        return [value]
    if isinstance(value, tuple | list):
        return [item for element in value for item in _dispatchers_in(element)]
    return []


def compile_module(stem: str, body: str, names: Mapping[str, Any]) -> types.ModuleType:
    """The module of ``body`` with ``names`` bound, cached on disk (see the module).

    Args:
        stem: The start of the file name (letters, digits, ``_``).
        body: Module text: its functions, decorated ``@njit(cache=CACHE, ...)``.
        names: ``name → numba function`` the body calls; each must be importable as
            ``from module import name`` for the module to be cached on disk.

    Raises:
        TypeError: for a value of ``names`` that is not a numba function, naming it.
    """
    for name, value in names.items():
        if not is_dispatcher(value):
            raise TypeError(
                f"{name}={getattr(value, '__qualname__', value)!r} is not a numba function: "
                "decorate it with @numba.njit"
            )
    key = (stem, body, tuple((name, id(value)) for name, value in names.items()))
    module = _LOADED.get(key)
    if module is None:
        module = _on_disk(stem, body, names)
        if module is None:
            module = _in_memory(stem, body, names)
        _LOADED[key] = module
    return module


def _imports(names: Mapping[str, Any]) -> str | None:
    """``from module import name as alias`` of every name, or None if one is not
    importable so."""
    lines = []
    for alias, value in names.items():
        function = value.py_func
        module = sys.modules.get(function.__module__)
        if getattr(module, function.__name__, None) is not value or not getattr(
            module, "__file__", None
        ):
            return None
        lines.append(f"from {function.__module__} import {function.__name__} as {alias}")
    return "\n".join(sorted(lines))


def _on_disk(stem: str, body: str, names: Mapping[str, Any]) -> types.ModuleType | None:
    imports = _imports(names)
    if imports is None:
        return None
    text = (
        f'"""Compiled entry point {stem}; generated by stigmergy.jit_cache, do not edit."""\n\n'
        f"from numba import njit\n\n{imports}\n\nCACHE = True\n\n\n{body}"
    )
    digest = hashlib.sha256(text.encode())
    for path in reachable_sources(names.values()):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    path = cache_folder() / "compiled" / f"{stem}_{digest.hexdigest()[:16]}.py"
    try:
        _write_checked(path, text)
    except OSError:
        return None  # no cache folder to write: compiled in this process only
    spec = importlib.util.spec_from_file_location(f"_stigmergy_compiled_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # numba's cache finds the module by name
    spec.loader.exec_module(module)
    return module


def _write_checked(path: Path, text: str) -> None:
    """Make ``path`` hold ``text``: written if missing, rewritten if it holds another."""
    try:
        found = path.read_text() if path.exists() else None
    except (OSError, UnicodeDecodeError):
        found = ""
    if found == text:
        return
    if found is not None:
        warnings.warn(f"{path}: not the generated text; rewritten", stacklevel=4)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(f".{os.getpid()}.tmp")
    temporary.write_text(text)
    temporary.replace(path)  # atomic: parallel workers may write it at once


def _in_memory(stem: str, body: str, names: Mapping[str, Any]) -> types.ModuleType:
    module = types.ModuleType(f"_stigmergy_compiled_{stem}")
    module.__dict__.update(names, njit=njit, CACHE=False)
    exec(compile(body, f"<compiled entry point {stem}>", "exec"), module.__dict__)
    return module
