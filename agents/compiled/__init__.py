"""Compiled twins of built-in policies (numba), and what they share.

:mod:`~agents.compiled.memory` holds what robots learn about cells, and the reactive
ruleset is spread over :mod:`~agents.compiled.layout`, :mod:`~agents.compiled.navigation`,
:mod:`~agents.compiled.movement`, :mod:`~agents.compiled.thermal` and
:mod:`~agents.compiled.reactive_rules`; :mod:`agents.compiled_reactive` is its entry point.
The stigmergic robot's own rules are :mod:`~agents.compiled.stigmergic_rules`, called from
the reactive ones (:mod:`agents.compiled_stigmergic` shares the entry point).

numba's on-disk cache knows a compiled function only by its own file, not the files of
the functions it calls. So only functions that call nothing outside their own file are
cached here, and the entry point, which calls them all, is cached under
:func:`rules_digest`: its module names the digest of this package's sources, and a test
fails (giving the new value) when the two differ, so that an edit of any rule also edits
the entry point's file and so recompiles it. The digest covers the draws the rules make
(:mod:`stigmergy.draws`) too.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from stigmergy import draws


def rules_digest() -> str:
    """16 hex digits of the SHA-256 of this package's sources and of :mod:`stigmergy.draws`
    (names and contents)."""
    digest = hashlib.sha256()
    for path in [*sorted(Path(__file__).parent.glob("*.py")), Path(draws.__file__)]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]
