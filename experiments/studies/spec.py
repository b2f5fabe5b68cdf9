"""Study specs: a TOML file (or a mapping) → a validated :class:`Study` of points × seeds.

A spec names a base world and team, then sweeps any world field or policy parameter::

    name = "pheromone-sweep"
    root_seed = 2026
    replicates = 10                         # or { precision = 0.05, min = 10, max = 200 }
    metric = "steps"                       # the figure compared against the baseline
    baseline = { evaporation_rate = 0.01 }  # or the name of a variant

    [world]                                 # ForagingConfig fields
    width = 30
    [team]                                  # or team = "reactive" / team = ["a", "b"]
    policy = "stigmergic"
    [grid]                                  # Cartesian product of every list
    evaporation_rate = [0.0, 0.01, 0.1]
    policy = ["reactive", "stigmergic"]     # the team's policy
    "team.deposit_level" = [1, 3]           # a policy parameter
    [per_robot]                             # world counts that grow with the team
    n_type_a = 1.0                          # at least one type-A resource per robot
    [[variants]]                            # optional named variants, × the grid
    name = "no-obstacles"
    world = { n_obstacles = 0 }
    per_robot = { n_type_b = 0.5 }          # a variant's own, over the spec's
    [reference]                             # published figures shown beside the study's
    moves = 3041
    [[compare]]                             # comparisons declared in advance (optional)
    policy = "stigmergic"                   # each point of this policy…
    against = "reactive"                    # …against the same point with this one
    family = "main"                         # Holm runs over each family's pairs
    [invariant]                             # a control the swept fields cannot change
    policy = "reactive"                     # the points of this policy…
    fields = ["evaporation_rate"]           # …keep these at the [world]'s value

A ``per_robot`` field is derived from each point's team size: ``n_type_a = 1.0`` makes
``n_type_a = max(w, ceil(1.0 × n_robots))`` with ``w`` the point's own value (from
``[world]``, the variant or the grid), so the world's value is the least it takes. Only
the world's counts scale (:data:`PER_ROBOT_FIELDS`).

With ``replicates`` a table, seeds are added to each point in batches until the 95 % CI
of its median (of ``metric``) lies within ± ``precision`` of the median, or ``max`` seeds
(:mod:`experiments.studies.precision`).

Every point's baseline is the point with the same coordinates except those the
``baseline`` table fixes. ``[[compare]]`` tables (:mod:`experiments.studies.declared`)
fix the report's comparisons and their Holm families in advance. An ``[invariant]``
table names a control that the listed swept world fields cannot affect (a robot that
reads no pheromone, in a sweep of the pheromone's physics): its points keep those
fields at the ``[world]``'s value, so their episodes are the same in every cell and run
once per seed, and every cell is compared with the same control episodes. Everything is checked
when the spec is loaded — unknown keys, bad values, policies that do not import — and
every error names the file and the key.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from experiments.episodes.canonical import plain, stable_hash
from experiments.episodes.episode import METRICS, episode_key
from experiments.episodes.fingerprint import team_fingerprints
from experiments.episodes.seeds import replicate_seed
from experiments.episodes.team import PolicySpec, canonical_policy, canonical_team, team_label
from experiments.studies.declared import DeclaredComparison, declared_comparisons

TOP_LEVEL_KEYS = (
    "name", "description", "root_seed", "replicates", "metric", "baseline",
    "world", "team", "grid", "variants", "reference", "per_robot", "episode_time_limit",
    "compare", "invariant",
)  # fmt: skip
VARIANT_KEYS = ("name", "world", "team", "per_robot")
#: World fields a spec may derive from the team size (``per_robot``): counts of things.
PER_ROBOT_FIELDS = ("n_type_a", "n_type_b", "n_clusters", "n_obstacles")
#: Most episodes a study may hold unless the caller raises the limit (``--max-episodes``).
MAX_EPISODES = 100_000
#: Seconds after which a sweep's episode is failed unless the spec
#: (``episode_time_limit``) or the command line says otherwise: well beyond the longest
#: shipped episode (a 1024-robot pheromone episode, about 9 minutes), well short of a
#: hang's "for ever".
DEFAULT_EPISODE_TIME_LIMIT_S = 1800.0
#: Keys of which a spec must give one: a spec with none of them says nothing to run.
CONTENT_KEYS = ("world", "team", "grid", "variants")


@dataclass(frozen=True)
class Point:
    """One configuration of a study.

    Attributes:
        label: Unique readable name, e.g. ``"policy=reactive, n_robots=4"``.
        coords: Value of each swept dimension at this point.
        config: Every world parameter.
        team: Canonical policy spec of each robot.
    """

    label: str
    coords: dict[str, Any]
    config: dict[str, Any]
    team: tuple[PolicySpec, ...]


@dataclass(frozen=True)
class Trial:
    """One episode to run: a point and a replicate seed."""

    key: str
    label: str
    replicate: int
    seed: int
    config: dict[str, Any]
    team: tuple[PolicySpec, ...]


PRECISION_KEYS = ("precision", "min", "max", "batch")


@dataclass(frozen=True)
class Precision:
    """Replicates chosen by precision: seeds are added ``batch`` at a time from ``min`` until
    the 95 % CI of a point's median is within ± ``precision`` (a fraction) of it, or ``max``."""

    precision: float
    min: int = 10
    max: int = 200
    batch: int = 10

    def __post_init__(self) -> None:
        if not 0 < self.precision < 1:
            raise ValueError(f"precision={self.precision!r}: must be a fraction in (0, 1)")
        if not 1 <= self.min <= self.max or self.batch < 1:
            raise ValueError(
                f"min={self.min}, max={self.max}, batch={self.batch}: need 1 <= min <= max "
                "and batch >= 1"
            )


@dataclass(frozen=True)
class Study:
    """A validated batch of episodes: points × replicate seeds, and how to compare them."""

    name: str
    points: tuple[Point, ...]
    dims: tuple[str, ...]
    root_seed: int = 0
    replicates: int = 10
    metric: str = "steps"
    baseline: dict[str, Any] | None = None
    description: str = ""
    reference: dict[str, float] = field(default_factory=dict)
    code: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: With a precision rule, ``replicates`` is its ``max``.
    precision: Precision | None = None
    #: The spec's ``[[compare]]`` tables, in order (empty: the report's own comparisons).
    comparisons: tuple[DeclaredComparison, ...] = ()
    #: The spec's ``[invariant]``: a control and the swept fields held for it, or None.
    invariant: Invariant | None = None
    #: Seeds each point has so far under a precision rule (label → count; ``min`` when
    #: absent); state of a run, not part of the study's identity.
    progress: dict[str, int] = field(default_factory=dict, compare=False)
    #: Seconds after which an episode is failed (``episode_time_limit``), or None: how
    #: to run, not part of the study's identity.
    episode_time_limit: float | None = field(default=None, compare=False)

    @property
    def study_id(self) -> str:
        """Stable hash of the whole study; names its set of episodes in the store."""
        return stable_hash(self.to_dict())

    def seeds(self) -> tuple[int, ...]:
        return tuple(replicate_seed(self.root_seed, i) for i in range(self.replicates))

    def replicates_of(self, label: str) -> int:
        """Seeds point ``label`` runs: all of them, or as far as its precision rule got."""
        if self.precision is None:
            return self.replicates
        return self.progress.get(label, self.precision.min)

    def trials(self) -> list[Trial]:
        """Every episode of the study, replicate-major so that early results cover every point."""
        code = {point.label: self.code_of(point.team) for point in self.points}
        counts = {point.label: self.replicates_of(point.label) for point in self.points}
        return [
            Trial(
                key=episode_key(point.config, point.team, seed, code[point.label]),
                label=point.label,
                replicate=replicate,
                seed=seed,
                config=point.config,
                team=point.team,
            )
            for replicate, seed in enumerate(self.seeds())
            for point in self.points
            if replicate < counts[point.label]
        ]

    def code_of(self, team: Sequence[PolicySpec]) -> dict[str, dict[str, Any]]:
        """The fingerprints of a team's policies, as they were when the study was built."""
        wanted = {stable_hash(spec): spec for spec in team}
        if any(key not in self.code for key in wanted):
            return team_fingerprints(team)
        return {key: self.code[key] for key in wanted}

    def point(self, label: str) -> Point:
        for point in self.points:
            if point.label == label:
                return point
        raise KeyError(label)

    def baseline_of(self, point: Point) -> Point | None:
        """The point this one is compared against (itself for a baseline point)."""
        if not self.baseline:
            return None
        wanted = point.coords | self.baseline
        for candidate in self.points:
            if candidate.coords == wanted:
                return candidate
        return None

    def declared_pairs(self) -> list[tuple[str, str, str]]:
        """``(family, label, against_label)`` of every declared comparison, family by family
        in the order the families first appear, each family's pairs in the order of its
        tables and then of the points."""
        families = list(dict.fromkeys(c.family for c in self.comparisons))
        by_coords = {repr(sorted(p.coords.items())): p for p in self.points}
        pairs = []
        for family in families:
            for comparison in (c for c in self.comparisons if c.family == family):
                for point in self.points:
                    if point.coords[comparison.dim] != comparison.value:
                        continue
                    wanted = point.coords | {comparison.dim: comparison.against}
                    other = by_coords.get(repr(sorted(wanted.items())))
                    if other is not None:
                        pairs.append((family, point.label, other.label))
        return pairs

    def to_dict(self) -> dict[str, Any]:
        # Declared comparisons only when there are some: a study without keeps its id.
        declared = {"comparisons": [c.to_dict() for c in self.comparisons]}
        held = {"invariant": self.invariant.to_dict()} if self.invariant else {}
        return plain(
            {
                "name": self.name,
                "description": self.description,
                "root_seed": self.root_seed,
                "replicates": self.replicates,
                "precision": None if self.precision is None else self.precision.__dict__,
                "metric": self.metric,
                "baseline": self.baseline,
                "reference": self.reference,
                "code": self.code,
                "dims": list(self.dims),
                "points": [
                    {"label": p.label, "coords": p.coords, "config": p.config, "team": list(p.team)}
                    for p in self.points
                ],
            }
            | (declared if self.comparisons else {})
            | held
        )

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Study:
        points = tuple(
            Point(p["label"], dict(p["coords"]), dict(p["config"]), tuple(p["team"]))
            for p in data["points"]
        )
        return cls(
            name=data["name"],
            points=points,
            dims=tuple(data["dims"]),
            root_seed=data["root_seed"],
            replicates=data["replicates"],
            metric=data["metric"],
            baseline=data["baseline"],
            description=data.get("description", ""),
            reference=dict(data.get("reference", {})),
            code=dict(data.get("code", {})),
            precision=Precision(**data["precision"]) if data.get("precision") else None,
            comparisons=tuple(DeclaredComparison(**c) for c in data.get("comparisons", [])),
            invariant=Invariant.from_dict(data["invariant"]) if data.get("invariant") else None,
        )


def load_study(
    path: str | Path, *, replicates: int | None = None, max_episodes: int = MAX_EPISODES
) -> Study:
    """Read and validate a TOML spec; ``replicates`` overrides the file's value.

    Raises:
        ValueError: naming the file — and the key and its line, when one is at fault.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ValueError(f"{path}: cannot be read: {error.strerror}") from None
    table = parse_toml(data, str(path))
    if replicates is not None:
        table["replicates"] = replicates
    table.setdefault("name", path.stem)
    try:
        return build_study(table, source=str(path), max_episodes=max_episodes)
    except ValueError as error:
        raise ValueError(with_line(str(error), str(path), data)) from None


def parse_toml(data: bytes, source: str) -> dict[str, Any]:
    """The table of a TOML file's bytes, or a ValueError naming the file and the fault."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ValueError(
            f"{source}: not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{source}: not valid TOML: {error}") from None
    except RecursionError:  # the parser recurses once per level of nesting
        raise ValueError(f"{source}: its arrays or tables are nested too deeply to read") from None


def with_line(message: str, source: str, data: bytes) -> str:
    """``message`` with the line of the key it names after ``source`` (``spec.toml:7:``)."""
    if not message.startswith(f"{source}:"):
        return message
    named = re.sub(r"point '[^']*': ", "", message[len(source) :])
    found = re.search(r"([A-Za-z_][\w.]*)=|'([A-Za-z_][\w.]*)'", named)
    if found is None:
        return message
    key = (found.group(1) or found.group(2)).split(".")[-1]
    text = data.decode("utf-8", errors="replace")
    pattern = re.compile(rf'^\s*"?(?:[\w.]+\.)?{re.escape(key)}"?\s*=', re.MULTILINE)
    line = pattern.search(text)
    if line is None:
        return message
    number = text.count("\n", 0, line.start()) + 1
    return f"{source}:{number}:{message[len(source) + 1 :]}"


def count_points(table: Mapping[str, Any]) -> int:
    """Points a spec expands into, counted without building them (0 if malformed)."""
    grid = table.get("grid", {})
    variants = table.get("variants", [])
    if not isinstance(grid, Mapping) or not isinstance(variants, list):
        return 0
    sizes = [len(values) if isinstance(values, list) else 1 for values in grid.values()]
    return max(len(variants), 1) * math.prod(sizes)


def safe_name(name: str) -> str:
    """``name`` as one folder name that stays where it is put: no separators, no
    ``..``, nothing but letters, digits, ``.``, ``_`` and ``-``."""
    cleaned = re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip(".-")
    return cleaned or "study"


def build_study(
    table: Mapping[str, Any], *, source: str = "<spec>", max_episodes: int = MAX_EPISODES
) -> Study:
    """Validate a spec mapping (a parsed TOML file) and expand it into a :class:`Study`.

    Args:
        table: The spec.
        source: What to name in messages (the file).
        max_episodes: Most episodes (points × replicates) the study may hold; checked
            before any point is built.
    """
    from stigmergy.config import check_keys

    check_keys(table, TOP_LEVEL_KEYS, what="spec key", source=source)
    if not any(key in table for key in CONTENT_KEYS):
        raise ValueError(
            f"{source}: the spec gives none of {', '.join(CONTENT_KEYS)}: say what to run "
            '(e.g. team = "reactive", or a [world] table)'
        )
    name = _typed(table, "name", str, source, "study")
    root_seed = _typed(table, "root_seed", int, source, 0)
    precision = _precision(table.get("replicates"), source)
    replicates = precision.max if precision else _typed(table, "replicates", int, source, 10)
    if not 0 <= root_seed < 2**63 or replicates < 1:
        raise ValueError(f"{source}: root_seed must be in [0, 2**63) and replicates >= 1")
    episodes = count_points(table) * replicates
    if episodes > max_episodes:
        raise ValueError(
            f"{source}: {count_points(table):,} configurations × {replicates} seeds = "
            f"{episodes:,} episodes, above the limit of {max_episodes:,}: pass "
            f"--max-episodes {episodes} to run them all"
        )
    metric = _typed(table, "metric", str, source, "steps")
    if metric not in METRICS:
        raise ValueError(f"{source}: metric={metric!r}: must be one of {', '.join(METRICS)}")
    world = _typed(table, "world", dict, source, {})
    team = table.get("team", "random")
    grid = _typed(table, "grid", dict, source, {})
    _check_grid(grid, source)
    variants = _variants(table["variants"], source) if "variants" in table else []
    per_robot = per_robot_rates(table.get("per_robot", {}), f"{source}: per_robot")
    dims = (("variant",) if variants else ()) + tuple(grid)
    invariant = _invariant(table["invariant"], grid, source) if "invariant" in table else None
    points = []
    for variant in variants or [{}]:
        rates = per_robot | variant.get("per_robot", {})
        for values in itertools.product(*grid.values()):
            swept = dict(zip(grid, values, strict=True))
            coords = ({"variant": variant["name"]} if variant else {}) | swept
            held = invariant.fields if invariant and invariant.holds(coords) else ()
            points.append(_point(world, team, variant, coords, source, rates, held))
    _check_policies(points, source)
    baseline = _baseline(table.get("baseline"), dims, points, source)
    comparisons = ()
    if "compare" in table:
        swept = {dim: [p.coords[dim] for p in points] for dim in dims}
        comparisons = declared_comparisons(table["compare"], dims, swept, source)
    reference = _reference(_typed(table, "reference", dict, source, {}), source)
    limit = table.get("episode_time_limit")
    if limit is not None and not (
        isinstance(limit, int | float) and not isinstance(limit, bool) and 0 < limit < 1e9
    ):
        raise ValueError(f"{source}: episode_time_limit={limit!r}: must be a number of "
                         "seconds > 0")  # fmt: skip
    return Study(
        episode_time_limit=None if limit is None else float(limit),
        name=name,
        points=tuple(points),
        dims=dims,
        root_seed=root_seed,
        replicates=replicates,
        metric=metric,
        baseline=baseline,
        description=_typed(table, "description", str, source, ""),
        reference=reference,
        code=team_fingerprints([spec for point in points for spec in point.team]),
        precision=precision,
        comparisons=comparisons,
        invariant=invariant,
    )


@dataclass(frozen=True)
class Invariant:
    """A control whose episodes the swept ``fields`` cannot change (``[invariant]``).

    Attributes:
        dim: The swept dimension that picks the control's points (e.g. ``policy``).
        value: Its value at those points.
        fields: Swept world fields those points keep at the ``[world]``'s value.
    """

    dim: str
    value: Any
    fields: tuple[str, ...]

    def holds(self, coords: Mapping[str, Any]) -> bool:
        """Whether the point at ``coords`` is one of the control's."""
        return self.dim in coords and coords[self.dim] == self.value

    def to_dict(self) -> dict[str, Any]:
        return {"dim": self.dim, "value": self.value, "fields": list(self.fields)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Invariant:
        return cls(data["dim"], data["value"], tuple(data["fields"]))


def _invariant(table: Any, grid: Mapping[str, Any], source: str) -> Invariant:
    """Validate the ``[invariant]`` table against the grid."""
    where = f"{source}: [invariant]"
    if not isinstance(table, dict):
        raise ValueError(f"{where}: must be a table (dimension = value, fields = [...])")
    named = [key for key in table if key != "fields"]
    if len(named) != 1 or named[0] not in grid:
        raise ValueError(
            f"{where}: give one swept dimension and its control's value (swept: "
            f"{', '.join(grid) or 'none'}) and fields; got {', '.join(map(repr, named)) or 'none'}"
        )
    dim = named[0]
    if table[dim] not in grid[dim]:
        raise ValueError(f"{where}: {dim}={table[dim]!r} is not one of the swept {dim} values")
    fields = table.get("fields")
    if not isinstance(fields, list) or not fields or not all(isinstance(f, str) for f in fields):
        raise ValueError(f"{where}: fields must be a non-empty list of swept world fields")
    for name in fields:
        if name not in grid or name == dim or name == "policy" or name.startswith("team."):
            raise ValueError(
                f"{where}: fields: {name!r} is not a swept world field other than {dim}"
            )
    return Invariant(dim, table[dim], tuple(dict.fromkeys(fields)))


def _precision(value: Any, source: str) -> Precision | None:
    """The precision rule of a ``replicates`` table; None for a number of replicates."""
    from stigmergy.config import check_keys

    if not isinstance(value, dict):
        return None
    where = f"{source}: replicates"
    check_keys(value, PRECISION_KEYS, what="replicates key", source=where)
    if "precision" not in value:
        raise ValueError(f"{where}: a table needs 'precision' (e.g. precision = 0.05)")
    for key, kind in (("precision", float), ("min", int), ("max", int), ("batch", int)):
        item = value.get(key)
        if item is not None and (isinstance(item, bool) or not isinstance(item, kind | int)):
            raise ValueError(f"{where}: {key}={item!r}: must be a {kind.__name__}")
        if kind is int and isinstance(item, float):
            raise ValueError(f"{where}: {key}={item!r}: must be an int")
    try:
        return Precision(**{k: value[k] for k in PRECISION_KEYS if k in value})
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None


def _reference(reference: Mapping[str, Any], source: str) -> dict[str, float]:
    figures = {}
    for key, value in reference.items():
        number = value if isinstance(value, int | float) and not isinstance(value, bool) else None
        if number is None or not math.isfinite(number):
            raise ValueError(f"{source}: [reference] {key}={value!r}: must be a finite number")
        figures[str(key)] = float(number)
    return figures


def _typed(table: Mapping[str, Any], key: str, kind: type, source: str, default: Any) -> Any:
    value = table.get(key, default)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ValueError(f"{source}: {key}={value!r}: must be a {kind.__name__}")
    return value


def _check_grid(grid: Mapping[str, Any], source: str) -> None:
    from stigmergy import ForagingConfig
    from stigmergy.config import check_keys

    world_names = ForagingConfig.field_names()
    unknown = {k: v for k, v in grid.items() if k not in (*world_names, "policy")}
    unknown = {k: v for k, v in unknown.items() if not k.startswith("team.")}
    valid = (*world_names, "policy", "team.<param>")
    check_keys(unknown, valid, what="grid key", source=f"{source}: [grid]")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"{source}: [grid] {key}={values!r}: must be a non-empty list")
        try:
            # 2 and 2.0 are one value: a world field takes either as the same number
            hashes = {_number(v) if _number(v) is not None else stable_hash(v) for v in values}
        except (TypeError, ValueError, RecursionError) as error:
            raise ValueError(f"{source}: [grid] {key}: {error}") from None
        if len(hashes) != len(values):
            raise ValueError(f"{source}: [grid] {key}={values!r}: repeats a value")


def _number(value: Any) -> float | None:
    """``value`` as a float if it is a finite number (not a boolean), else None."""
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return None


def _variants(variants: Any, source: str) -> list[dict[str, Any]]:
    from stigmergy.config import check_keys

    if not isinstance(variants, list):
        raise ValueError(f"{source}: variants must be an array of tables ([[variants]])")
    if not variants:
        raise ValueError(f"{source}: variants = []: give one [[variants]] table per variant, "
                         "or no variants key")  # fmt: skip
    names = set()
    for index, variant in enumerate(variants):
        where = f"{source}: variants[{index}]"
        if not isinstance(variant, dict):
            raise ValueError(f"{where}: must be a table")
        check_keys(variant, VARIANT_KEYS, what="variant key", source=where)
        for key in ("world", "per_robot"):
            if key in variant and not isinstance(variant[key], dict):
                raise ValueError(f"{where}: {key} must be a table of fields ([variants.{key}])")
        if not isinstance(variant.get("name"), str) or variant["name"] in names:
            raise ValueError(f"{where}: needs a unique string 'name'")
        names.add(variant["name"])
    return [
        dict(variant)
        | {"per_robot": per_robot_rates(variant.get("per_robot", {}), f"{where}.per_robot")}
        for where, variant in ((f"{source}: variants[{i}]", v) for i, v in enumerate(variants))
    ]


#: The most of a thing per robot a spec may ask for (more would not fit any world).
PER_ROBOT_MOST = 1e6


def per_robot_rates(table: Any, where: str) -> dict[str, float]:
    """The ``per_robot`` table checked: fields of :data:`PER_ROBOT_FIELDS`, each with a
    positive finite number of that thing per robot.

    Raises:
        ValueError: naming ``where`` and the field or value at fault.
    """
    from stigmergy.config import check_keys

    if not isinstance(table, Mapping):
        raise ValueError(f"{where}: must be a table of field = count per robot")
    check_keys(table, PER_ROBOT_FIELDS, what="per_robot field", source=where)
    rates = {}
    for name, rate in table.items():
        number = isinstance(rate, int | float) and not isinstance(rate, bool)
        if not number or not math.isfinite(rate) or rate <= 0 or rate > PER_ROBOT_MOST:
            raise ValueError(
                f"{where}: {name}={rate!r}: must be a positive number per robot, at most "
                f"{PER_ROBOT_MOST:g}"
            )
        rates[name] = float(rate)
    return rates


def scaled_to_team(params: Mapping[str, Any], rates: Mapping[str, float]) -> dict[str, Any]:
    """``params`` with every field of ``rates`` raised to ``ceil(rate × n_robots)`` where
    that is more than its value (the config's default when ``params`` does not set it)."""
    from stigmergy import ForagingConfig

    if not rates:
        return dict(params)
    defaults = ForagingConfig()
    robots = params.get("n_robots", defaults.n_robots)
    scaled = dict(params)
    for name, rate in rates.items():
        least = params.get(name, getattr(defaults, name))
        # A value of the wrong type is left for the config to name.
        if _is_count(robots) and _is_count(least):
            # 1e-9 keeps a rate exact in decimal (0.1 × 30) from rounding up past 3.
            scaled[name] = max(least, math.ceil(rate * robots - 1e-9))
    return scaled


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _point(
    world: Mapping[str, Any],
    team: Any,
    variant: Mapping[str, Any],
    coords: Mapping[str, Any],
    source: str,
    rates: Mapping[str, float] | None = None,
    held: Sequence[str] = (),
) -> Point:
    from stigmergy import ForagingConfig

    params = dict(world) | dict(variant.get("world", {}))
    team = variant.get("team", team)
    label = ", ".join(
        f"{k}={coordinate_text(v)}" if k != "variant" else str(v) for k, v in coords.items()
    )
    where = f"{source}: point {label or 'base'!r}"
    try:
        for key, value in coords.items():
            if key == "policy":
                team = _with_policy(team, value)
            elif key.startswith("team."):
                team = _with_param(team, key.removeprefix("team."), value)
            elif key != "variant" and key not in held:
                params[key] = value
        config = ForagingConfig.from_mapping(scaled_to_team(params, rates or {}), source=where)
        specs = canonical_team(team, config.n_robots)
    except (TypeError, ValueError) as error:
        message = str(error)
        raise ValueError(message if message.startswith(source) else f"{where}: {message}") from None
    return Point(label or team_label(specs), dict(coords), config.to_dict(), specs)


def coordinate_text(value: Any) -> str:
    """A swept value as text for labels and table cells: a policy table as its team label
    (``learned(model=ppo.zip)``), any other table or list as JSON, a scalar as itself."""
    if isinstance(value, Mapping) and isinstance(value.get("policy"), str):
        return team_label((canonical_policy(value),))
    if isinstance(value, Mapping | list):
        return json.dumps(plain(value), sort_keys=True)
    return str(value)


def _with_policy(team: Any, policy: Any) -> Any:
    if not isinstance(policy, str | Mapping | list):
        raise ValueError(
            f"grid policy value {policy!r}: must be a policy name or spec "
            '("reactive", "my_module:MyPolicy") or a table with a "policy" key'
        )
    if isinstance(team, Mapping) and "policy" in team:
        return dict(team) | {"policy": policy}
    return policy if isinstance(policy, str | Mapping) else team


def _with_param(team: Any, name: str, value: Any) -> Any:
    if isinstance(team, str):
        return {"policy": team, name: value}
    if isinstance(team, Mapping) and "policy" in team:
        return dict(team) | {name: value}
    if isinstance(team, Sequence):
        return [_with_param(spec, name, value) for spec in team]
    if not isinstance(team, Mapping):
        raise ValueError(
            f"team={team!r}: a grid of team.{name} needs a team of policies to set it on"
        )
    return {robot: _with_param(spec, name, value) for robot, spec in team.items()}


def _check_policies(points: Sequence[Point], source: str) -> None:
    """Build every distinct policy once, so a bad spec fails before any episode runs."""
    import agents

    seen = set()
    for point in points:
        for spec in point.team:
            key = stable_hash(spec)
            if key in seen:
                continue
            seen.add(key)
            params = {k: v for k, v in spec.items() if k != "policy"}
            try:
                agents.make(spec["policy"], **params)
            except Exception as error:  # noqa: BLE001 - any failure to build is the user's to fix
                raise ValueError(
                    f"{source}: team policy {spec!r} (point {point.label!r}) cannot be built: "
                    f"{type(error).__name__}: {error}"
                ) from None


def _baseline(
    baseline: Any, dims: Sequence[str], points: Sequence[Point], source: str
) -> dict[str, Any] | None:
    if baseline is None:
        return None
    if isinstance(baseline, str):
        baseline = {"variant": baseline}
    if not isinstance(baseline, dict) or not baseline:
        raise ValueError(f"{source}: baseline={baseline!r}: must be a variant name or a table")
    for key, value in baseline.items():
        if key not in dims:
            raise ValueError(
                f"{source}: baseline key {key!r} is not swept; swept dimensions: "
                f"{', '.join(dims) or 'none'}"
            )
        if all(point.coords[key] != value for point in points):
            raise ValueError(f"{source}: baseline {key}={value!r} is not one of the swept values")
    return dict(baseline)
