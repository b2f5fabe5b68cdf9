"""Compiled entry points cached on disk under the sources they compile.

numba caches a compiled function by its own file alone: an edit of a function it calls
in another file leaves the cached machine code stale, and a function that calls another
given to it (a policy's step) is not cached at all. :func:`compile_module` closes both
gaps. It takes the text of a small module (``body``) and the numba functions that text
calls by name (``names``), and

1. collects the source files of every numba function reachable from those
   (:func:`reachable_sources`: the names their code uses, its nested functions, the
   globals that are numba functions, the attributes of modules it reads, tuples of
   numba functions and objects that list theirs in ``compiled_functions()``), and of
   every module those files import from outside the installed libraries (a constant
   imported from there is compiled in);
2. writes the module into the cache folder (``$STIGMERGY_CACHE``, else
   ``~/.cache/stigmergy``), in ``compiled/`` under a file name that carries a hash of
   the text and of those sources' contents, so that numba's own cache of the module's
   functions (``cache=CACHE``) is found again only for the same code;
3. checks on load that the file holds that text, and rewrites it if not (a truncated
   or edited file heals, with a one-line warning);
4. compiles in memory, without a cache, when the folder cannot be written or a name
   is not importable from its module (defined in ``__main__``, say).

numba's own cache files heal too: an index (``.nbi``) or an entry (``.nbc``) of a
function of this project or of a generated module that cannot be read (truncated,
emptied, overwritten) is removed with a one-line warning and the function compiled
afresh, where numba itself would fail every run until the file is deleted by hand
(:func:`_load_or_heal`).

Editing a plot, a spec or any module the entry point does not compile changes no hash,
so recompiles nothing, and neither does a comment or a docstring (the hash is of each
file's syntax tree); editing a function it calls gives a new file, compiled afresh.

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

import ast
import contextlib
import dis
import glob
import hashlib
import importlib.util
import inspect
import json
import os
import site
import sys
import sysconfig
import types
import warnings
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path
from typing import Any

import numba
from numba import njit
from numba.core.caching import Cache
from numba.core.registry import CPUDispatcher

__all__ = ["cache_folder", "compile_module", "is_dispatcher", "reachable_sources"]

_LOADED: dict[tuple, types.ModuleType] = {}
#: The project's packages, whose functions' numba caches heal.
_PACKAGES = tuple(str(Path(__file__).resolve().parents[1] / name) for name in
                  ("stigmergy", "agents", "experiments"))  # fmt: skip


def is_dispatcher(value: Any) -> bool:
    """Whether ``value`` is a numba function (``@njit``)."""
    return isinstance(value, CPUDispatcher)


def cache_folder() -> Path:
    """Where generated modules live: ``$STIGMERGY_CACHE`` or ``~/.cache/stigmergy``."""
    return Path(os.environ.get("STIGMERGY_CACHE") or Path.home() / ".cache" / "stigmergy")


def reachable_sources(roots: Iterable[Any]) -> list[Path]:
    """The source files of every numba function reachable from ``roots``, and of the
    modules they import from (module docstring), sorted."""
    seen: set[int] = set()
    modules: set[str] = set()
    files: set[Path] = set()
    pending = [item for root in roots for item in _dispatchers_in(root)]
    while pending:
        dispatcher = pending.pop()
        if id(dispatcher) in seen:
            continue
        seen.add(id(dispatcher))
        function = dispatcher.py_func
        files.add(Path(inspect.getsourcefile(function) or function.__code__.co_filename))
        modules.add(function.__module__)
        for value, module_files in _used_values(function):
            files.update(module_files)
            pending.extend(_dispatchers_in(value))
    files.update(_source_file(name) for name in _imported_closure(modules))
    return sorted(path for path in files if path is not None)


def _imported_closure(names: set[str]) -> set[str]:
    """``names`` and every module they import from (read from their ``import``
    statements), transitively, but for modules outside the project and the user's code
    (the standard library, site-packages)."""
    found: set[str] = set()
    pending = list(names)
    while pending:
        name = pending.pop()
        path = _source_file(name)
        if name in found or path is None:
            continue
        found.add(name)
        pending.extend(_imports_of(name, path))
    return found


def _imports_of(name: str, path: Path) -> list[str]:
    """The loaded modules the source of module ``name`` imports from (absolute names);
    ``from package import module`` needs the module, not the package."""
    imported = [
        module if module in sys.modules else base
        for module, base in _read(path, name)["imports"]
    ]
    return [module for module in imported if module in sys.modules]


def _import_names(tree: ast.Module, name: str, path: Path) -> list[tuple[str, str]]:
    """``(module, base)`` of every name the module imports: ``module`` if it is a module,
    else what it is imported from, ``base`` (for ``import x``, both are ``x``)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    imported: list[tuple[str, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported.extend((alias.name, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{parent}.{base}" if base else parent
            imported.extend((f"{base}.{alias.name}", base) for alias in node.names)
    return imported


def _source_file(name: str) -> Path | None:
    """The source file of the loaded module ``name`` when it is the project's or a
    user's, None for the standard library's and installed libraries'."""
    path = getattr(sys.modules.get(name), "__file__", None)
    if not path or not path.endswith(".py"):
        return None
    resolved = Path(path).resolve()
    if any(resolved.is_relative_to(folder) for folder in _library_folders()):
        return None
    return resolved


@cache
def _library_folders() -> tuple[Path, ...]:
    keys = ("stdlib", "platstdlib", "purelib", "platlib")
    folders = {sysconfig.get_paths()[key] for key in keys}
    folders.update(getattr(site, "getsitepackages", list)())
    return tuple(Path(folder).resolve() for folder in folders)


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


@cache  # a code object is read again by every entry point that reaches it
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
    """The numba functions ``value`` is or holds (a tuple of them, or an object that lists
    its own in ``compiled_functions()``, a set of hooks)."""
    if is_dispatcher(value):
        return [value]
    if isinstance(value, tuple | list):
        return [item for element in value for item in _dispatchers_in(element)]
    listed = getattr(value, "compiled_functions", None)
    if callable(listed) and not isinstance(value, type):
        return [item for element in listed() for item in _dispatchers_in(element)]
    return []


def compile_module(
    stem: str, body: str, names: Mapping[str, Any], roots: Iterable[Any] = ()
) -> types.ModuleType:
    """The module of ``body`` with ``names`` bound, cached on disk (see the module).

    Args:
        stem: The start of the file name (letters, digits, ``_``).
        body: Module text: its functions, decorated ``@njit(cache=CACHE, ...)``.
        names: ``name → value`` the body uses: numba functions, or classes whose compiled
            functions the body reads from them (their module's file keys the module
            too); each must be importable as ``from module import name`` for the
            module to be cached on disk.
        roots: More numba functions (or sets of them) the body reaches through
            ``names``, whose sources key the module (a class's compiled rules).

    Raises:
        TypeError: for a value of ``names`` that is neither a numba function nor a class,
            naming it.
    """
    for name, value in names.items():
        plain = numba.config.DISABLE_JIT and callable(value)  # njit returns the function
        if not (is_dispatcher(value) or isinstance(value, type) or plain):
            raise TypeError(
                f"{name}={getattr(value, '__qualname__', value)!r} is not a numba function: "
                "decorate it with @numba.njit"
            )
    roots = tuple(roots)
    key = (stem, body, tuple((name, id(value)) for name, value in names.items()),
           tuple(id(root) for root in roots))  # fmt: skip
    module = _LOADED.get(key)
    if module is None:
        module = _on_disk(stem, body, names, roots)
        if module is None:
            module = _in_memory(stem, body, names)
        _LOADED[key] = module
    return module


def _importable(value: Any) -> tuple[str, str] | None:
    """``(module, name)`` to import ``value`` by, or None when it cannot be (a function
    of ``__main__``, a class defined inside a function)."""
    target = value if isinstance(value, type) else getattr(value, "py_func", value)
    module = sys.modules.get(target.__module__)
    name = target.__qualname__ if isinstance(value, type) else target.__name__
    if "." in name or not getattr(module, "__file__", None):
        return None
    found = getattr(module, name, None)
    if found is not value:
        return None
    return target.__module__, name


def _imports(names: Mapping[str, Any]) -> str | None:
    """``from module import name as alias`` of every name, or None if one is not
    importable so."""
    lines = []
    for alias, value in names.items():
        where = _importable(value)
        if where is None:
            return None
        lines.append(f"from {where[0]} import {where[1]} as {alias}")
    return "\n".join(sorted(lines))


def _on_disk(
    stem: str, body: str, names: Mapping[str, Any], roots: tuple
) -> types.ModuleType | None:
    imports = _imports(names)
    if imports is None:
        return None
    text = (
        f'"""Compiled entry point {stem}; generated by stigmergy.jit_cache, do not edit."""\n\n'
        f"from numba import njit\n\n{imports}\n\nCACHE = True\n\n\n{body}"
    )
    digest = hashlib.sha256(text.encode())
    classes = [Path(inspect.getsourcefile(v)) for v in names.values() if isinstance(v, type)]
    functions = [v for v in names.values() if is_dispatcher(v)]
    for path in sorted({*reachable_sources([*functions, *roots]), *classes}):
        digest.update(path.name.encode())
        digest.update(code_of(path).encode())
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


def code_of(path: Path) -> str:
    """What of a source file its compiled code depends on: the hash of its syntax tree
    without docstrings (a comment or a docstring edited changes no compiled function)."""
    return _read(path)["code"]


#: What :func:`_read` learnt of each source file: ``{path: {"stamp", "module", "code",
#: "imports"}}``, kept in the cache folder (``sources.json``) so that a new process
#: parses only the files that changed since (a parse of every source the compiled entry
#: points reach costs a second).
_SOURCES: dict[str, dict[str, Any]] | None = None


def _read(path: Path, module: str = "") -> dict[str, Any]:
    """The hash of ``path``'s code and its imports as module ``module``, remembered by
    the file's size and modification time."""
    global _SOURCES
    if _SOURCES is None:
        _SOURCES = _load_sources()
    key, stamp = str(path), list(_stamp(path))
    known = _SOURCES.get(key)
    if _sound(known) and known["stamp"] == stamp and (not module or known["module"] == module):
        return known
    tree = ast.parse(path.read_text(encoding="utf-8"))
    imports = _import_names(tree, module, path) if module else []
    known = {"stamp": stamp, "module": module, "code": _code_hash(tree), "imports": imports}
    _SOURCES[key] = known
    _save_sources(_SOURCES)
    return known


def _sound(entry: Any) -> bool:
    """Whether a remembered entry has the shape :func:`_read` writes (a damaged or edited
    ``sources.json`` is read afresh, entry by entry, never trusted)."""
    return (
        isinstance(entry, dict)
        and isinstance(entry.get("stamp"), list)
        and isinstance(entry.get("module"), str)
        and isinstance(entry.get("code"), str)
        and isinstance(entry.get("imports"), list)
        and all(isinstance(pair, list | tuple) and len(pair) == 2 for pair in entry["imports"])
    )


def _load_sources() -> dict[str, dict[str, Any]]:
    try:
        found = json.loads((cache_folder() / "sources.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}  # none yet, or unreadable: every file is parsed again
    return found if isinstance(found, dict) and found.get("version") == 1 else {}


def _save_sources(sources: dict[str, dict[str, Any]]) -> None:
    path = cache_folder() / "sources.json"
    with contextlib.suppress(OSError):  # a folder that cannot be written: parsed each time
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_text(json.dumps({**sources, "version": 1}), encoding="utf-8")
        temporary.replace(path)


def _code_hash(tree: ast.Module) -> str:
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return hashlib.sha256(ast.dump(tree).encode()).hexdigest()


def _stamp(path: Path) -> tuple[int, ...]:
    """What changes whenever a file's content may have: its size, its modification time,
    and its status change time and inode, which no ``touch`` or ``os.utime`` sets back."""
    status = path.stat()
    return status.st_size, status.st_mtime_ns, status.st_ctime_ns, status.st_ino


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


# -- numba's cache files, healed -------------------------------------------------------

_numba_load_overload = Cache.load_overload


def _load_or_heal(cache: Cache, sig: Any, target_context: Any) -> Any:
    """numba's ``Cache.load_overload``, but an unreadable index or entry of one of the
    project's functions (or of a generated module's) is removed, with a one-line
    warning, and None returned: numba then compiles the function and writes its cache
    anew. numba has no hook for this (its loader raises ``UnpicklingError``,
    ``EOFError`` or worse on a damaged file), so its method is wrapped; for every other
    function it is left as it was."""
    try:
        return _numba_load_overload(cache, sig, target_context)
    except Exception as error:
        if not _heals(cache):
            raise
        index = Path(cache._cache_file._index_path)
        warnings.warn(
            f"{index.parent / index.stem}.*: unreadable numba cache "
            f"({type(error).__name__}); removed, compiling afresh",
            stacklevel=2,
        )
        for path in index.parent.glob(f"{glob.escape(index.stem)}.*.nbc"):
            path.unlink(missing_ok=True)
        index.unlink(missing_ok=True)
        return None


def _heals(cache: Cache) -> bool:
    """Whether ``cache`` belongs to a function of the project or of a generated module."""
    source = getattr(getattr(cache, "_py_func", None), "__code__", None)
    filename = os.path.abspath(source.co_filename) if source else ""
    folder = str(cache_folder().resolve())
    return filename.startswith(_PACKAGES) or filename.startswith(folder)


Cache.load_overload = _load_or_heal
