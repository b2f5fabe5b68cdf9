"""Compiled entry points are cached under the sources they compile, and only those."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from numba import njit

from stigmergy import jit_cache, stepping

#: A project of three files: the entry point's root calls a callee through its module;
#: the plot is compiled by nobody.
FILES = {
    "demo/__init__.py": "",
    "demo/callee.py": "from numba import njit\n\n\n@njit\ndef bump(x):\n    return x + 1\n",
    "demo/root.py": textwrap.dedent(
        """
        from numba import njit

        from demo import callee

        PAIR = (callee.bump,)


        @njit
        def twice(x):
            return callee.bump(x) * 2
        """
    ),
    "demo/plot.py": "def draw():\n    return 'a figure'\n",
}
RUN = textwrap.dedent(
    """
    import warnings
    warnings.simplefilter("always")
    from demo.root import twice
    from stigmergy.jit_cache import compile_module

    body = "@njit(cache=CACHE)\\ndef run(x):\\n    return twice(x) + 1\\n"
    print(compile_module("demo_entry", body, {"twice": twice}).run(3))
    """
)


def run(root: Path, cache: Path) -> subprocess.CompletedProcess:
    environment = dict(
        os.environ, PYTHONPATH=str(root), STIGMERGY_CACHE=str(cache),
        NUMBA_CACHE_DIR=str(root / "numba-cache"),
    )  # fmt: skip
    result = subprocess.run(
        [sys.executable, "-c", RUN], capture_output=True, text=True, env=environment, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return result


def entries(cache: Path) -> list[str]:
    return sorted(p.name for p in (cache / "compiled").glob("*.py"))


@pytest.fixture
def project(tmp_path):
    for name, text in FILES.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    return tmp_path


def test_an_edit_of_a_callee_makes_a_new_entry_and_an_unrelated_edit_none(project):
    cache = project / "cache"
    assert run(project, cache).stdout.split() == ["9"]
    [first] = entries(cache)
    (project / "demo/plot.py").write_text("def draw():\n    return 'another figure'\n")
    assert run(project, cache).stdout.split() == ["9"]
    assert entries(cache) == [first]  # nothing recompiled
    (project / "demo/callee.py").write_text(FILES["demo/callee.py"].replace("x + 1", "x + 2"))
    assert run(project, cache).stdout.split() == ["11"]  # the edit took effect
    assert len(entries(cache)) == 2 and first in entries(cache)


def test_a_comment_or_a_docstring_edited_recompiles_nothing_and_a_constant_does(project):
    """The key is each file's syntax tree without docstrings; a constant the compiled code
    takes in from an imported module keys it too."""
    cache = project / "cache"
    (project / "demo/callee.py").write_text(
        "from numba import njit\n\nSTEP = 1\n\n\n@njit\ndef bump(x):\n    return x + STEP\n"
    )
    (project / "demo/root.py").write_text(
        FILES["demo/root.py"].replace("from demo import callee", "from demo import callee\n"
                                      "from demo.settings import FACTOR").replace(
            "callee.bump(x) * 2", "callee.bump(x) * FACTOR")
    )  # fmt: skip
    (project / "demo/settings.py").write_text("FACTOR = 2\n")
    assert run(project, cache).stdout.split() == ["9"]
    [first] = entries(cache)
    callee = (project / "demo/callee.py").read_text().replace("x + STEP", "x + STEP  # one")
    (project / "demo/callee.py").write_text('"""The callee, documented."""\n# a comment\n' + callee)
    assert run(project, cache).stdout.split() == ["9"] and entries(cache) == [first]
    (project / "demo/settings.py").write_text("FACTOR = 3\n")
    assert run(project, cache).stdout.split() == ["13"]  # the constant's edit took effect
    assert len(entries(cache)) == 2


def test_a_damaged_entry_is_rewritten_with_a_warning(project):
    cache = project / "cache"
    run(project, cache)
    [name] = entries(cache)
    path = cache / "compiled" / name
    text = path.read_text()
    path.write_text(text[: len(text) // 2])  # truncated
    result = run(project, cache)
    assert result.stdout.split() == ["9"] and path.read_text() == text
    assert "not the generated text; rewritten" in result.stderr
    assert len(result.stderr.strip().splitlines()) <= 2  # one warning (and its source line)


def test_without_a_writable_folder_the_entry_compiles_in_memory(project):
    blocker = project / "a file"
    blocker.write_text("")
    assert run(project, blocker / "cache").stdout.split() == ["9"]
    assert blocker.is_file()


def test_a_root_that_is_not_a_numba_function_is_named():
    def plain(x):
        return x

    with pytest.raises(TypeError, match=r"^act=.*plain' is not a numba function"):
        jit_cache.compile_module("plain", "def run(x):\n    return act(x)\n", {"act": plain})


def test_the_sources_of_the_world_step_are_its_callees_and_not_the_rest():
    names = {path.name for path in jit_cache.reachable_sources([stepping.step_world])}
    assert {"stepping.py", "kernels.py", "heat.py", "draws.py"} <= names
    assert not names & {"sensor_table.py", "world.py", "engines.py", "config.py"}


def test_tuples_of_numba_functions_are_followed(project):
    sys.path.insert(0, str(project))
    try:
        from demo import root  # noqa: PLC0415

        @njit
        def through_tuple(x):
            return root.PAIR[0](x)

        names = {path.name for path in jit_cache.reachable_sources([through_tuple])}
        assert "callee.py" in names and "plot.py" not in names
    finally:
        sys.path.remove(str(project))
        for name in [m for m in sys.modules if m == "demo" or m.startswith("demo.")]:
            del sys.modules[name]


DAMAGES = {
    "truncated": lambda data: data[: len(data) // 2],
    "emptied": lambda data: b"",
    "overwritten": lambda data: os.urandom(len(data)),
}


@pytest.mark.parametrize(
    ("damage", "suffix"),
    [("truncated", ".nbi"), ("emptied", ".nbc"), ("overwritten", ".nbi"), ("truncated", ".nbc")],
)
def test_a_damaged_numba_cache_file_is_removed_and_compiled_afresh(project, suffix, damage):
    """numba alone fails every run on these files; here the run goes on, with one
    warning, and the next run finds a sound cache (no warning)."""
    cache, numba_cache = project / "cache", project / "numba-cache"
    run(project, cache)
    files = sorted(numba_cache.rglob(f"*{suffix}"))
    assert files, "the entry point was not cached by numba"
    for path in files:
        path.write_bytes(DAMAGES[damage](path.read_bytes()))
    healed = run(project, cache)
    assert healed.stdout.split() == ["9"]
    warnings = [line for line in healed.stderr.splitlines() if "unreadable numba cache" in line]
    assert warnings and len(warnings) <= len(files), healed.stderr
    assert "Traceback" not in healed.stderr
    again = run(project, cache)
    assert again.stdout.split() == ["9"] and "unreadable" not in again.stderr


def test_a_damaged_cache_of_a_function_outside_the_project_still_raises(tmp_path):
    """Only the project's and the generated modules' caches are healed: numba's loader
    is left as it was for everybody else's functions."""
    (tmp_path / "theirs.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n"
    )
    script = "import stigmergy.jit_cache\nfrom theirs import f\nprint(f(1))\n"
    environment = dict(os.environ, PYTHONPATH=str(tmp_path),
                       NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))  # fmt: skip
    command = [sys.executable, "-c", script]
    first = subprocess.run(command, capture_output=True, text=True, env=environment, timeout=120)
    assert first.stdout.split() == ["2"], first.stderr
    for path in (tmp_path / "numba-cache").rglob("*.nbi"):
        path.write_bytes(b"")
    second = subprocess.run(command, capture_output=True, text=True, env=environment, timeout=120)
    assert second.returncode != 0 and "EOFError" in second.stderr


def test_what_a_source_hashes_to_is_remembered_by_its_stamp_and_read_again_when_edited(
    tmp_path, monkeypatch
):
    """A new process parses only the files that changed: ``sources.json`` in the cache
    folder keeps each file's hash by size and modification time; an unreadable one is
    parsed afresh."""
    monkeypatch.setenv("STIGMERGY_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(jit_cache, "_SOURCES", None)
    source = tmp_path / "mod.py"
    source.write_text("X = 1\n")
    first = jit_cache.code_of(source)
    assert (tmp_path / "cache" / "sources.json").exists()
    monkeypatch.setattr(jit_cache, "_SOURCES", None)  # as a new process would start
    assert jit_cache.code_of(source) == first
    source.write_text("X = 2\n")
    os.utime(source, ns=(1, 10**18))  # a stamp of its own, whatever the clock's grain
    assert jit_cache.code_of(source) != first
    source.write_text('"""Now documented."""\nX = 1\n')
    os.utime(source, ns=(1, 2 * 10**18))
    assert jit_cache.code_of(source) == first  # a docstring changes no compiled code
    (tmp_path / "cache" / "sources.json").write_text("{not json")
    monkeypatch.setattr(jit_cache, "_SOURCES", None)
    assert jit_cache.code_of(source) == first


def test_an_edit_with_its_stamp_set_back_is_read_again_and_damaged_entries_are_not_trusted(
    tmp_path, monkeypatch
):
    import json

    monkeypatch.setenv("STIGMERGY_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(jit_cache, "_SOURCES", None)
    source = tmp_path / "mod.py"
    source.write_text("X = 1\n")
    first = jit_cache.code_of(source)
    status = source.stat()
    source.write_text("X = 2\n")  # same size
    os.utime(source, ns=(status.st_atime_ns, status.st_mtime_ns))  # the old mtime put back
    edited = jit_cache.code_of(source)
    assert edited != first
    for damage in (5, {"stamp": []}, {"stamp": "x", "module": 1, "code": None, "imports": 3}):
        sources = json.loads((tmp_path / "cache" / "sources.json").read_text())
        sources[str(source)] = damage
        (tmp_path / "cache" / "sources.json").write_text(json.dumps(sources))
        monkeypatch.setattr(jit_cache, "_SOURCES", None)
        assert jit_cache.code_of(source) == edited  # parsed afresh, and written back whole
