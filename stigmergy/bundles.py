"""Buffers handed to compiled code as one argument.

Each call from Python into a numba function checks the type of every argument and
unpacks it: about 0.1 µs per array, so that a world's step with its 50 to 60 arrays
(the world's, its buffers, tables and streams) paid 6–15 µs a call before any work —
a third of a 16-robot world's step. A bundle is a numba structref made once, when the
buffers are allocated, that holds them all: a call checks and unpacks one object, and
compiled code reads its members as attributes (``bundle.world``), the same arrays the
caller holds.

A bundle is built by compiled code whose machine code is cached on disk (the proxy's
own constructor is compiled afresh in every process, in seconds). Where numba compiles
nothing (``NUMBA_DISABLE_JIT``), a bundle is a plain namespace with the same members.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numba
from numba import njit, types
from numba.experimental import structref


class _Members(types.StructRef):
    """The numba type of a bundle: its members' types, literals widened."""

    def preprocess_fields(self, fields: Any) -> tuple:
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


@structref.register
class EngineBundleType(_Members):
    """The numba type of an :class:`EngineBundle`."""


@structref.register
class VectorBundleType(_Members):
    """The numba type of a :class:`VectorBundle`."""


#: The members of an engine's bundle (:class:`stigmergy.engines.FastEngine`): the
#: groups of :func:`stigmergy.stepping.step_world` and :func:`~stigmergy.stepping.observe_world`.
ENGINE_MEMBERS = ("physics", "rules", "world", "buffers", "noise", "tables")
#: The members of a vector env's bundle (:class:`stigmergy.vector.VectorForagingEnv`).
VECTOR_MEMBERS = (
    "actions", "n_actions", "motion", "level", "rewards", "ended", "terminated", "truncated",
    "step_of", "fields", "spare", "parity", "physics", "rules", "world", "buffers", "noise",
    "tables", "readings", "status", "max_cycles",
)  # fmt: skip


class EngineBundle(structref.StructRefProxy):
    """An engine's step and observation arguments (:data:`ENGINE_MEMBERS`)."""


class VectorBundle(structref.StructRefProxy):
    """A vector env's buffers, every world's (:data:`VECTOR_MEMBERS`)."""


structref.define_proxy(EngineBundle, EngineBundleType, list(ENGINE_MEMBERS))
structref.define_proxy(VectorBundle, VectorBundleType, list(VECTOR_MEMBERS))


@njit(cache=True)
def _engine_bundle(physics, rules, world, buffers, noise, tables):
    return EngineBundle(physics, rules, world, buffers, noise, tables)


@njit(cache=True)
def _vector_bundle(
    actions, n_actions, motion, level, rewards, ended, terminated, truncated, step_of, fields,
    spare, parity, physics, rules, world, buffers, noise, tables, readings, status, max_cycles,
):  # fmt: skip
    return VectorBundle(
        actions, n_actions, motion, level, rewards, ended, terminated, truncated, step_of,
        fields, spare, parity, physics, rules, world, buffers, noise, tables, readings, status,
        max_cycles,
    )  # fmt: skip


def engine_bundle(**members: Any) -> Any:
    """The bundle of an engine's :data:`ENGINE_MEMBERS`, given by name."""
    return _bundle(_engine_bundle, ENGINE_MEMBERS, members)


def vector_bundle(**members: Any) -> Any:
    """The bundle of a vector env's :data:`VECTOR_MEMBERS`, given by name."""
    return _bundle(_vector_bundle, VECTOR_MEMBERS, members)


def _bundle(build: Any, names: tuple[str, ...], members: dict[str, Any]) -> Any:
    if set(members) != set(names):
        missing, extra = sorted(set(names) - set(members)), sorted(set(members) - set(names))
        raise TypeError(f"a bundle of {names}: missing {missing}, unknown {extra}")
    ordered = [members[name] for name in names]
    if numba.config.DISABLE_JIT:
        return SimpleNamespace(**dict(zip(names, ordered, strict=True)))
    return build(*ordered)
