"""Rewrite, or check, every generated part of the README and the documentation pages.

Each module of :data:`SOURCES` holds a ``GENERATORS`` mapping of part names to
generators, or a function ``generators(root)`` giving one for the repository at ``root``;
a part's name is unique over all of them.
"""

from __future__ import annotations

import importlib
from pathlib import Path

from experiments.docs.blocks import Generator, Stale, fill, parts

SOURCES = (
    "experiments.docs.reference",
    "experiments.docs.results",
    "experiments.docs.benchmarks",
)

ROOT = Path(__file__).resolve().parents[2]


def generators(root: Path = ROOT) -> dict[str, Generator]:
    """Every generator of the repository at ``root`` by the name of its part."""
    found: dict[str, Generator] = {}
    for name in SOURCES:
        module = importlib.import_module(name)
        source = module.generators(root) if hasattr(module, "generators") else module.GENERATORS
        for part, generator in source.items():
            if part in found:
                raise ValueError(f"generated part {part!r} is defined twice (again in {name})")
            found[part] = generator
    return found


def pages(root: Path = ROOT) -> list[Path]:
    """The Markdown pages that may hold generated parts: the README, BENCHMARKS.md and
    ``docs/``."""
    top = [root / name for name in ("README.md", "BENCHMARKS.md") if (root / name).is_file()]
    return [*top, *sorted((root / "docs").rglob("*.md"))]


def regenerate(root: Path = ROOT, *, write: bool = True) -> list[Stale]:
    """Fill every page's generated parts from their sources; returns the pages that
    differed (and, with ``write``, were rewritten)."""
    known = generators(root)
    cache: dict[str, str] = {}
    stale = []
    for page in pages(root):
        text = page.read_text(encoding="utf-8")
        names = [name for name, _ in parts(text)]
        if not names:
            continue
        bodies = {}
        for name in names:
            if name not in known:
                raise KeyError(
                    f"{page.relative_to(root)}: no generator {name!r}; known: "
                    + ", ".join(sorted(known))
                )
            if name not in cache:
                cache[name] = known[name](root)
            bodies[name] = cache[name]
        new = fill(text, bodies, page=page)
        if new != text:
            old = dict(parts(text))
            changed = tuple(n for n, body in parts(new) if old.get(n) != body)
            stale.append(Stale(page.relative_to(root), changed))
            if write:
                page.write_text(new, encoding="utf-8")
    return stale
