"""Fingerprints of the code and data behind a team: what an episode's key needs besides the
world, the team's specs and the seed, so that a stored result is reused only when the code
that made it is unchanged.

A policy's fingerprint has two parts:

* **source** — for a class outside this project's packages (a user's ``levy:Wander``),
  the SHA-256 of its module's source file; for a class of the project, the SHA-256 of
  every source file of ``agents`` and ``stigmergy`` when the project runs from a source
  tree (an editable install, or a checkout on ``sys.path``), since a developer edits
  those without bumping the version; ``None`` for a regular install, where the version
  in the key already says which code ran.
* **data** — whatever the policy's optional ``fingerprint()`` method returns (a string,
  e.g. the hash of a model file it loads), for data its source does not show.

Only the module that defines the class is hashed, not the modules it imports: a user's
policy split over several files defines ``fingerprint()`` to cover the rest.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import site
import sys
import sysconfig
from collections.abc import Iterable, Mapping, Sequence
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

from experiments.episodes.canonical import stable_hash

#: The project's packages whose sources make a built-in policy's fingerprint in a source tree.
PROJECT_CODE = ("agents", "stigmergy")
#: Every package of the project: a class defined in one of them is "ours".
PROJECT_PACKAGES = ("agents", "stigmergy", "experiments")
#: Hex digits of a fingerprint (80 bits, as the episode keys).
LENGTH = 20


def policy_fingerprint(spec: Mapping[str, Any]) -> dict[str, str | None]:
    """``{"source", "data"}`` of one canonical policy spec (see the module docstring).

    Raises:
        ValueError: when the policy cannot be built, or its ``fingerprint()`` does not
            return a string.
    """
    import agents

    cls = agents.resolve(spec["policy"])
    data = None
    if callable(getattr(cls, "fingerprint", None)):
        params = {k: v for k, v in spec.items() if k != "policy"}
        data = agents.make(spec["policy"], **params).fingerprint()
        if not isinstance(data, str):
            raise ValueError(
                f"policy {spec['policy']!r}: fingerprint() returned {data!r}; it must return a str"
            )
    return {"source": class_source_fingerprint(cls), "data": data}


def team_fingerprints(team: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, str | None]]:
    """Fingerprint of each distinct policy spec of a team, keyed by its canonical hash."""
    return {stable_hash(spec): policy_fingerprint(spec) for spec in _distinct(team)}


def class_source_fingerprint(cls: type) -> str | None:
    """The source part of a policy class's fingerprint (see the module docstring)."""
    module = sys.modules.get(cls.__module__)
    top = cls.__module__.partition(".")[0]
    if top in PROJECT_PACKAGES and _is_project_module(module):
        return project_source_fingerprint() if runs_from_source() else None
    path = getattr(module, "__file__", None)
    if path and Path(path).is_file():
        return file_fingerprint(Path(path))
    try:  # a class made in __main__ or a notebook: its own source, when inspect finds it
        return _digest(inspect.getsource(cls).encode())
    except (OSError, TypeError):
        return None


def runs_from_source() -> bool:
    """Whether the project's code is a source tree that can change under the same version:
    an editable install (``direct_url.json`` says so), or package files that do not lie
    in any site-packages directory (a checkout on ``sys.path``, or no install at all)."""
    try:
        text = metadata.distribution("stigmergy").read_text("direct_url.json")
    except metadata.PackageNotFoundError:
        text = None
    if text and json.loads(text).get("dir_info", {}).get("editable", False):
        return True
    import agents

    package_file = Path(agents.__file__).resolve()
    return not any(package_file.is_relative_to(folder) for folder in _site_folders())


def project_source_fingerprint() -> str:
    """SHA-256 over the path and content of every source file of :data:`PROJECT_CODE`."""
    import importlib

    stamped = []
    for name in PROJECT_CODE:
        folder = Path(importlib.import_module(name).__file__).resolve().parent
        for path in sorted(folder.rglob("*.py")):
            # Named relative to the package, so two checkouts of one commit agree.
            relative = str(path.relative_to(folder.parent))
            stamped.append((relative, str(path), *_stamp(path)))
    return _files_digest(tuple(stamped))


def file_fingerprint(path: Path) -> str:
    """SHA-256 of one file's bytes (re-read only when its size or mtime changes)."""
    return _file_digest(str(path.resolve()), *_stamp(path))


@lru_cache(maxsize=256)
def _file_digest(path: str, size: int, mtime_ns: int) -> str:
    return _digest(Path(path).read_bytes())


@lru_cache(maxsize=8)
def _files_digest(stamped: tuple[tuple[str, str, int, int], ...]) -> str:
    digest = hashlib.sha256()
    for relative, path, _, _ in stamped:
        digest.update(relative.encode() + b"\0" + Path(path).read_bytes() + b"\0")
    return digest.hexdigest()[:LENGTH]


def _stamp(path: Path) -> tuple[int, int]:
    status = path.stat()
    return status.st_size, status.st_mtime_ns


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:LENGTH]


def _is_project_module(module: Any) -> bool:
    path = getattr(module, "__file__", None)
    if not path:
        return False
    import agents

    root = Path(agents.__file__).resolve().parent.parent
    return Path(path).resolve().is_relative_to(root)


def _site_folders() -> Iterable[Path]:
    folders = {sysconfig.get_paths()[key] for key in ("purelib", "platlib")}
    folders.update(getattr(site, "getsitepackages", list)())
    return [Path(folder).resolve() for folder in folders]


def _distinct(team: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    seen: dict[str, Mapping[str, Any]] = {}
    for spec in team:
        seen.setdefault(stable_hash(spec), spec)
    return list(seen.values())
