"""Generated parts of the documentation: see :mod:`experiments.docs`.

The tables of the reference pages, each written from the one table in the code that
defines what it lists: the sensors (:data:`stigmergy.sensor_table.SENSORS`), the
counters (:data:`stigmergy.counters.COUNTER_SPECS`), the world's fields
(:class:`stigmergy.ForagingConfig` and its :data:`~stigmergy.config.RANGES`), the
controls and variants (:data:`agents.CONTROLS`, :data:`agents.VARIANTS`), the keys of a
study spec (:mod:`experiments.studies.spec`) and the modules of the API reference.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from pathlib import Path
from typing import Any

from experiments.docs.blocks import Generator

PACKAGES = ("stigmergy", "agents", "experiments")


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    cells = (" | ".join(cell.replace("|", "\\|") for cell in row) for row in rows)
    return "\n".join(lines + [f"| {line} |" for line in cells]) + "\n"


def observations(root: Path) -> str:
    """The observation keys, in order, with dtype, shape and meaning."""
    from stigmergy.sensor_table import markdown_table

    return markdown_table() + "\n"


def counters(root: Path) -> str:
    """Every per-robot counter, in column order."""
    from stigmergy.counters import COUNTER_SPECS, GOAL_CROWD_RADIUS

    rows = [
        (f"`{spec.name}`", spec.description.replace("GOAL_CROWD_RADIUS", str(GOAL_CROWD_RADIUS)))
        for spec in COUNTER_SPECS
    ]
    return _table(("counter", "what one count is"), rows)


def _attribute_docs(cls: type) -> dict[str, str]:
    """``name → text`` of the ``Attributes:`` section of a Google-style class docstring."""
    text = inspect.cleandoc(cls.__doc__ or "").split("Attributes:", 1)[1]
    found: dict[str, list[str]] = {}
    name = None
    for line in text.splitlines():
        match = re.match(r"^    (\w+): (.*)$", line)
        if match:
            name = match[1]
            found[name] = [match[2]]
        elif name and line.startswith("        "):
            found[name].append(line.strip())
        elif line.strip() and not line.startswith(" "):
            break
    return {key: " ".join(parts) for key, parts in found.items()}


def _markdown(text: str) -> str:
    """reStructuredText literals and roles of a docstring as Markdown code."""
    text = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", text)
    return text.replace("``", "`")


def _allowed(name: str, config_module: Any) -> str:
    if name in config_module.CHOICES:
        return ", ".join(f'`"{choice}"`' for choice in config_module.CHOICES[name])
    if name not in config_module.RANGES:
        return "true or false"
    low, high = config_module.RANGES[name]
    if high is None:
        return f"≥ {low}"
    return f"{low} … {high}"


def config_fields(root: Path) -> str:
    """Every field of the world's config: its default, what it may be, what it is."""
    from stigmergy import config as config_module

    meanings = _attribute_docs(config_module.ForagingConfig)
    rows = []
    for field in dataclasses.fields(config_module.ForagingConfig):
        default = field.default
        shown = f'"{default}"' if isinstance(default, str) else repr(default).lower()
        if isinstance(default, bool):
            shown = str(default).lower()
        rows.append(
            (
                f"`{field.name}`",
                f"`{shown}`",
                _allowed(field.name, config_module),
                _markdown(meanings[field.name]),
            )
        )
    return _table(("field", "default", "allowed", "meaning"), rows)


def _toml(value: Any) -> str:
    """``value`` as TOML writes it (a spec's policy parameter)."""
    if isinstance(value, bool):
        return str(value).lower()
    return f'"{value}"' if isinstance(value, str) else repr(value)


def _preset_rows(presets: dict[str, tuple[str, dict[str, Any], str]]) -> list[tuple[str, ...]]:
    rows = []
    for name, (policy, params, what) in presets.items():
        settings = ", ".join(f"`{key} = {_toml(value)}`" for key, value in params.items())
        rows.append((f"`{name}`", f"`{policy}`", settings, what))
    return rows


def controls(root: Path) -> str:
    """Every control: the policy it ablates, the parameters it sets, what it lacks."""
    import agents

    header = ("control", "ablates", "parameters", "what it is")
    return _table(header, _preset_rows(agents.CONTROLS))


def variants(root: Path) -> str:
    """Every named variant: its policy, its parameters, what it is."""
    import agents

    header = ("variant", "of", "parameters", "what it is")
    return _table(header, _preset_rows(agents.VARIANTS))


#: What each key of a study spec means. The keys themselves come from
#: :mod:`experiments.studies.spec`; :func:`spec_keys` refuses a key without its meaning
#: here, or a meaning of a key the spec no longer takes.
SPEC_KEY_MEANINGS = {
    "name": "the study's name: its results are stored under it",
    "description": "a sentence for the report",
    "root_seed": "the seed every replicate seed is derived from",
    "replicates": "seeds per point: a number, or a `{ precision, min, max, batch }` table (below)",
    "metric": "the record's figure compared against the baseline (default `steps`)",
    "baseline": "the coordinates every point is compared at (a table), or a variant's name",
    "world": "world fields (`ForagingConfig`) every point starts from",
    "team": "the team: a policy spec, a list of them (one per robot) or a table "
    "`{ policy = ..., param = ... }`",
    "grid": "the dimensions swept, each a list: world fields, `policy`, or a policy "
    'parameter as `"team.NAME"`; every combination is a point',
    "variants": "named variants (`[[variants]]`), each crossed with the grid",
    "reference": "published figures shown beside the study's (`moves = 3041`)",
    "per_robot": "world counts derived from each point's team size (below)",
    "episode_time_limit": "seconds after which an episode is failed",
    "compare": "comparisons declared in advance (`[[compare]]`, below)",
    "invariant": "a control the listed swept world fields cannot change (`[invariant]`: "
    '`policy = "..."`, `fields = [...]`): its points keep them at the world\'s value and '
    "run once per seed",
}


def spec_keys(root: Path) -> str:
    """The keys a study spec accepts, table by table."""
    from experiments.studies import declared, spec

    if set(SPEC_KEY_MEANINGS) != set(spec.TOP_LEVEL_KEYS):
        raise ValueError(
            "SPEC_KEY_MEANINGS differs from experiments.studies.spec.TOP_LEVEL_KEYS: "
            f"{sorted(set(SPEC_KEY_MEANINGS) ^ set(spec.TOP_LEVEL_KEYS))}"
        )
    precision = spec.Precision(0.05)
    content = " or ".join(f"`{key}`" for key in spec.CONTENT_KEYS)
    out = [
        "Top-level keys (a spec gives at least one of " + content + "; any other key is an error):",
        "",
        _table(
            ("key", "what it is"),
            [(f"`{key}`", SPEC_KEY_MEANINGS[key]) for key in spec.TOP_LEVEL_KEYS],
        ),
        "A `[[variants]]` table: "
        + ", ".join(f"`{key}`" for key in spec.VARIANT_KEYS)
        + " (a variant's `world` and `per_robot` override the spec's).",
        "",
        "`replicates` as a table: "
        + ", ".join(
            f"`{key}`" + (f" (default {getattr(precision, key)})" if key != "precision" else "")
            for key in spec.PRECISION_KEYS
        )
        + "; `precision` is a fraction in (0, 1).",
        "",
        "`per_robot` fields (counts only): "
        + ", ".join(f"`{key}`" for key in spec.PER_ROBOT_FIELDS)
        + ".",
        "",
        'A `[[compare]]` table: one swept dimension and its value (`policy = "stigmergic"`), '
        + ", ".join(f"`{key}`" for key in declared.COMPARE_KEYS)
        + f' (`family` defaults to `"{declared.DEFAULT_FAMILY}"`).',
        "",
        f"`episode_time_limit` defaults to {spec.DEFAULT_EPISODE_TIME_LIMIT_S:g} s; a study "
        f"holds at most {spec.MAX_EPISODES:,} episodes unless `--max-episodes` raises it.",
    ]
    return "\n".join(out) + "\n"


def modules(package: str, root: Path) -> list[str]:
    """Every module of ``package`` under ``root``, dotted, the package first."""
    base = root / package
    names = []
    for path in sorted(base.rglob("*.py")):
        parts = path.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(part.startswith("_") for part in parts):
            continue
        names.append(".".join(parts))
    return sorted(names, key=lambda name: (name != package, name))


def api(package: str) -> Generator:
    """The API reference of ``package``: one mkdocstrings block per module."""

    def generate(root: Path) -> str:
        return "\n".join(f"::: {name}\n" for name in modules(package, root))

    return generate


GENERATORS: dict[str, Generator] = {
    "observations": observations,
    "counters": counters,
    "config_fields": config_fields,
    "controls": controls,
    "variants": variants,
    "spec_keys": spec_keys,
    **{f"api/{package}": api(package) for package in PACKAGES},
}
