"""Finding policies by name or import spec, and building teams.

A spec is one of:

* a built-in name: ``"random"``, ``"reactive"``, ``"stigmergic"``,
  ``"privileged_planner"``, ``"learned"`` (a trained model, :mod:`agents.learned`),
  or one of the :data:`CONTROLS` or :data:`VARIANTS`;
* an import spec ``"package.module:ClassName"`` naming a :class:`~agents.base.Policy`
  subclass (or any class with ``reset`` and ``act``) or a
  :class:`~agents.batch.BatchPolicy` subclass;
* a mapping ``{"policy": <name or import spec>, **params}`` (a TOML table);
* a Policy class or instance.

The same strings work from Python, TOML files and the command line.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.base import Policy
from agents.batch import BatchPolicy, OneRobot

#: Built-in policies: name → "module:Class", imported on first use.
BUILTINS: dict[str, str] = {
    "random": "agents.random_policy:RandomPolicy",
    "reactive": "agents.reactive:ReactivePolicy",
    "stigmergic": "agents.stigmergic:StigmergicPolicy",
    "privileged_planner": "agents.planner:PrivilegedPlanner",
    "learned": "agents.learned:LearnedPolicy",
}


#: Controls: built-in names for a policy with the parameters that change one mechanism, so
#: that a claim "this mechanism helps" is a comparison with a policy lacking only it.
#: name → (policy it ablates, parameters, what it lacks); the policy may be a built-in, a
#: variant or another control, and the parameters add to that one's.
CONTROLS: dict[str, tuple[str, dict[str, Any], str]] = {
    "memory_only": (
        "reactive", {"restart_sweep": False},
        "reactive that resumes its sweep after a delivery: memory, no pheromone",
    ),
    "no_pheromone": (
        "stigmergic", {"sense_pheromone": False},
        "stigmergic that reads no pheromone: its rules without the field",
    ),
    "no_own_trail": (
        "stigmergic", {"avoid_own": False},
        "stigmergic that does not read its own marks back (it still lays them for others)",
    ),
    "no_avoidance": (
        "stigmergic", {"avoid_others": False},
        "stigmergic that does not read other robots' marks as covered ground",
    ),
    "no_return_trail": (
        "stigmergic", {"follow_trail": False},
        "stigmergic that does not follow its strong trail back after a delivery",
    ),
    "no_recruitment": (
        "stigmergic", {"recruit": False},
        "stigmergic that does not follow other robots' strong trails to their clusters",
    ),
    "no_coverage": (
        "stigmergic", {"avoid_own": False, "avoid_others": False},
        "stigmergic that reads no marks as covered ground, its own or others' (both "
        "coverage reads off; it still follows trails)",
    ),
    "pheromone_matched_off": (
        "pheromone_matched", {"sense_pheromone": False},
        "pheromone_matched reading every pheromone window as empty: memory_only's memory, "
        "the stigmergic rules, no pheromone",
    ),
    "site_fidelity": (
        "memory_only", {"site_fidelity": True},
        "memory_only that walks back by dead reckoning to its last grab after a delivery "
        "and looks round there: the return trail's site memory, no pheromone",
    ),
    "correlated_walk": (
        "reactive", {"random_walk": True},
        "reactive searching by a correlated random walk instead of the sweep: the "
        "non-interacting baseline (grabs what it finds, homes by dead reckoning)",
    ),
    "rich_no_recruitment": (
        "rich_recruitment", {"recruit": False},
        "rich_recruitment that does not follow other robots' trails: its no-recruitment twin",
    ),
}  # fmt: skip


#: Variants: built-in names for a policy with the parameters of a named reading of it.
#: name → (policy, parameters, what it is). See docs/fidelity.md for the paper's robot.
VARIANTS: dict[str, tuple[str, dict[str, Any], str]] = {
    "paper_faithful": (
        "reactive",
        {"diagonal": True, "lap": False, "approach_origin": True, "hot_cell_target": False},
        "reactive as the paper describes it: 45° headings, no lap of the walls, the goal's "
        "(0, 0) approached, the column rule alone steering toward heat",
    ),
    "pheromone_matched": (
        "stigmergic", {"restart_sweep": False},
        "stigmergic resuming its interrupted sweep after a delivery: memory_only's memory "
        "plus the pheromone, the pair of pheromone_matched_off",
    ),
    "rich_recruitment": (
        "stigmergic", {"trail_heat": 2.0, "recruit_threshold": 2.5, "dud_cooldown": 300},
        "stigmergic that lays its strong trail only where heat is left after a grab, is "
        "recruited only by fresher trails and holds off recruitment after a run that led "
        "to no grab (stigmergic itself lays a trail after every grab)",
    ),
}


def _preset(spec: Any) -> tuple[str, dict[str, Any], str] | None:
    """The (policy, parameters, description) a control or variant name stands for."""
    if not isinstance(spec, str):
        return None
    return CONTROLS.get(spec) or VARIANTS.get(spec)


def register(name: str, target: str) -> None:
    """Make ``name`` a built-in spec for the class at import path ``target``."""
    BUILTINS[name] = target


def resolve(spec: str | type) -> type:
    """The policy class a name or import spec refers to.

    Raises:
        ValueError: for an unknown name, or an import spec that does not import.
    """
    if isinstance(spec, type):
        return spec
    preset = _preset(spec)
    if preset is not None:
        return resolve(preset[0])
    target = BUILTINS.get(spec, spec)
    if ":" not in target:
        raise ValueError(
            f"unknown policy {spec!r}: use a built-in name "
            f"({', '.join(sorted((*BUILTINS, *CONTROLS, *VARIANTS)))}) "
            f"or an import spec 'package.module:ClassName'"
        )
    module_name, _, attribute = target.partition(":")
    if not module_name or not attribute:
        raise ValueError(
            f"policy {spec!r}: an import spec names a module and a class, 'package.module:Class'"
        )
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(
            f"policy {spec!r}: cannot import module {module_name!r}: {error}"
        ) from None
    except (Exception, SystemExit) as error:  # noqa: BLE001 - the user's module fails on import
        where = ""
        if isinstance(error, SyntaxError) and error.filename:
            where = f" ({Path(error.filename).name}:{error.lineno})"
        detail = f"{type(error).__name__}: {error}".splitlines()[0]
        raise ValueError(
            f"policy {spec!r}: importing module {module_name!r} failed: {detail}{where}"
        ) from None
    try:
        cls = getattr(module, attribute)
    except AttributeError:
        raise ValueError(f"policy {spec!r}: module {module_name!r} has no {attribute!r}") from None
    if not (isinstance(cls, type) and _acts(cls)):
        raise ValueError(f"policy {spec!r}: {target} is not a policy class (no act method)")
    return cls


def _acts(cls: type) -> bool:
    return callable(getattr(cls, "act", None)) or issubclass(cls, BatchPolicy)


def make(spec: Any, **params: Any) -> Policy:
    """A new policy instance from a spec (see the module docstring); a batch policy
    comes wrapped in :class:`~agents.batch.OneRobot`, to drive one robot."""
    if isinstance(spec, Mapping):
        spec = dict(spec)
        if "policy" not in spec:
            raise ValueError(f"policy table {spec!r} has no 'policy' key")
        name = spec.pop("policy")
        return make(name, **{**spec, **params})
    if not isinstance(spec, (str, type)):
        if params:
            raise ValueError("parameters cannot be given with a policy instance")
        # an instance already; a batch policy drives this one robot
        return OneRobot(spec) if isinstance(spec, BatchPolicy) else spec
    named = _preset(spec)
    if named is not None:
        base, preset, _ = named
        return make(base, **{**preset, **params})
    policy = _build(spec, resolve(spec), params)
    return OneRobot(policy) if isinstance(policy, BatchPolicy) else policy


def _build(spec: Any, cls: type, params: dict[str, Any]) -> Any:
    try:
        return cls(**params)
    except TypeError as error:
        raise ValueError(f"policy {spec!r}: bad parameters {sorted(params)}: {error}") from None
    except ValueError:
        raise  # a policy's own refusal of its parameters, already one line
    except (Exception, SystemExit) as error:  # noqa: BLE001 - the user's constructor failed
        lines = str(error).strip().splitlines()
        what = f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__
        raise ValueError(f"policy {spec!r}: its constructor failed: {what}") from error


def batched(spec: Any, **params: Any) -> BatchPolicy | None:
    """A new batch policy that computes what ``make(spec, **params)`` would for each of
    its robots, or None when the policy has no batched form for these parameters.

    The batched form is a :class:`~agents.batch.BatchPolicy` spec itself, or the import
    spec in the ``batched`` attribute of the policy's own class (not inherited: a
    subclass that changes the rules has no batched form until it names one), when its
    ``supports(params)`` is true.
    """
    if isinstance(spec, Mapping):
        spec = dict(spec)
        name = spec.pop("policy")
        return batched(name, **{**spec, **params})
    preset = _preset(spec)
    if preset is not None:
        base, values, _ = preset
        return batched(base, **{**values, **params})
    if not isinstance(spec, (str, type)):
        return spec if isinstance(spec, BatchPolicy) else None
    cls = resolve(spec)
    if not issubclass(cls, BatchPolicy):
        target = vars(cls).get("batched")
        if not target:
            return None
        cls = resolve(target)
        if not cls.supports(params):
            return None
    return _build(spec, cls, params)


def make_team(team: Any, agent_ids: Sequence[str]) -> dict[str, Policy]:
    """One policy instance per robot.

    Args:
        team: One spec for every robot, a sequence of one spec per robot, or a
            mapping robot id → spec.
        agent_ids: The env's ``possible_agents``.
    """
    if isinstance(team, Mapping) and "policy" not in team:
        missing = [a for a in agent_ids if a not in team]
        unknown = [a for a in team if a not in agent_ids]
        if missing or unknown:
            raise ValueError(f"team mapping: missing robots {missing}, unknown robots {unknown}")
        return {a: make(team[a]) for a in agent_ids}
    if isinstance(team, Sequence) and not isinstance(team, str):
        if len(team) != len(agent_ids):
            raise ValueError(f"team lists {len(team)} policies for {len(agent_ids)} robots")
        return {a: make(spec) for a, spec in zip(agent_ids, team, strict=True)}
    return {a: make(team) for a in agent_ids}
