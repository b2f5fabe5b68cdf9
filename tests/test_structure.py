"""The shape of the code: short functions, pygame only in the UI package, the world
package free of the policies and the experiments, no import cycles, and tests that
mirror the packages."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("stigmergy", "agents", "experiments")
#: Packages whose every function must fit in :data:`MAX_FUNCTION_LINES`.
SHORT_FUNCTION_PACKAGES = ("agents", "experiments", "stigmergy")
MAX_FUNCTION_LINES = 80


def modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def imported(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports, lazily or not."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", SHORT_FUNCTION_PACKAGES)
def test_no_function_is_longer_than_80_lines(package):
    long = [
        f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)"
        for path in modules(package)
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and (lines := node.end_lineno - node.lineno + 1) > MAX_FUNCTION_LINES
    ]
    assert long == []


def test_only_the_ui_package_imports_pygame():
    importers = [
        str(path.relative_to(ROOT))
        for package in PACKAGES
        for path in modules(package)
        if "pygame" in imported(path)
    ]
    assert importers and all(name.startswith("stigmergy/ui/") for name in importers), importers


def test_the_world_package_imports_neither_policies_nor_experiments():
    offenders = [
        str(path.relative_to(ROOT))
        for path in modules("stigmergy")
        if imported(path) & {"agents", "experiments"}
    ]
    assert offenders == []


#: Two-module cycles known and left for their own change (none: keep it so).
KNOWN_CYCLES: set[tuple[str, str]] = set()


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_imports(path: Path, known: set[str]) -> set[str]:
    """The project modules ``path`` imports, at its top, in a function or for type
    checking alike: ``from package import module`` names the module, not the package."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for alias in node.names:
                child = f"{node.module}.{alias.name}"
                found.add(child if child in known else node.module)
    return found & known


def test_no_two_project_modules_import_each_other():
    paths = [path for package in PACKAGES for path in modules(package)]
    known = {module_name(path) for path in paths}
    imports = {module_name(path): project_imports(path, known) for path in paths}
    cycles = {
        tuple(sorted((a, b)))
        for a, targets in imports.items()
        for b in targets
        if a != b and a in imports.get(b, set())
    }
    assert cycles - KNOWN_CYCLES == set()


def test_every_folder_of_tests_mirrors_a_subpackage():
    """``tests/experiments/studies/`` holds the tests of ``experiments/studies/``: a folder
    of tests names a package of the project at the same path."""
    folders = {
        path.parent.relative_to(ROOT / "tests")
        for package in PACKAGES
        for path in (ROOT / "tests" / package).rglob("test_*.py")
    }
    assert len(folders) > len(PACKAGES)
    strays = sorted(str(f) for f in folders if not (ROOT / f / "__init__.py").is_file())
    assert strays == []
