"""Team specs in their one canonical form: a tuple of ``{"policy": name, **params}``, one per robot.

A team is written as one spec for every robot (``"reactive"`` or
``{"policy": "stigmergic", "deposit_level": 2}``), a list with one spec per robot, or a
mapping ``robot_id → spec``. Records, hashes and tables use the canonical form so that
``"reactive"`` and ``{"policy": "reactive"}`` are the same team.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from experiments.episodes.canonical import plain

PolicySpec = dict[str, Any]


def canonical_policy(spec: Any) -> PolicySpec:
    """One policy spec as ``{"policy": str, **params}`` with plain-JSON params.

    A policy class becomes its import spec ``"module:QualName"``; an instance cannot
    be stored and is refused.
    """
    if isinstance(spec, str):
        return {"policy": spec}
    if isinstance(spec, type):
        return {"policy": f"{spec.__module__}:{spec.__qualname__}"}
    if isinstance(spec, Mapping):
        if "policy" not in spec or not isinstance(spec["policy"], str):
            raise ValueError(f"policy spec {dict(spec)!r}: needs a 'policy' name (a string)")
        return plain(dict(spec))
    raise TypeError(
        f"policy spec {spec!r}: must be a name, 'module:Class', a class or a mapping with "
        "'policy'; a policy instance cannot be recorded"
    )


def canonical_team(team: Any, n_robots: int) -> tuple[PolicySpec, ...]:
    """The team as one canonical spec per robot ``robot_0 … robot_{n-1}``.

    Raises:
        ValueError: when a list or mapping does not name exactly ``n_robots`` robots.
    """
    if isinstance(team, str | type) or (isinstance(team, Mapping) and "policy" in team):
        return tuple(canonical_policy(team) for _ in range(n_robots))
    if isinstance(team, Mapping):
        expected = [f"robot_{i}" for i in range(n_robots)]
        if sorted(team) != sorted(expected):
            raise ValueError(
                f"team names robots {sorted(team)}; a world of {n_robots} robots needs {expected}"
            )
        return tuple(canonical_policy(team[robot]) for robot in expected)
    if isinstance(team, Sequence):
        if len(team) != n_robots:
            raise ValueError(f"team lists {len(team)} policies for {n_robots} robots")
        return tuple(canonical_policy(spec) for spec in team)
    raise TypeError(f"team {team!r}: must be a policy spec, a list of them or a mapping")


def team_label(team: Sequence[PolicySpec]) -> str:
    """Short text of a canonical team: ``"reactive"``, ``"stigmergic(deposit_level=2)"``,
    or ``"reactive×2 + random"`` for a mixed team."""
    parts: list[tuple[str, int]] = []
    for spec in team:
        params = ", ".join(f"{k}={v}" for k, v in sorted(spec.items()) if k != "policy")
        text = spec["policy"] + (f"({params})" if params else "")
        if parts and parts[-1][0] == text:
            parts[-1] = (text, parts[-1][1] + 1)
        else:
            parts.append((text, 1))
    if len(parts) == 1:
        return parts[0][0]
    return " + ".join(text if count == 1 else f"{text}×{count}" for text, count in parts)
