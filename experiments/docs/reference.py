"""Generated parts of the documentation: see :mod:`experiments.docs`."""

from __future__ import annotations

from experiments.docs.blocks import Generator

GENERATORS: dict[str, Generator] = {}
