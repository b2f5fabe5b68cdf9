"""The frozen, validated configuration of a foraging world.

Every number of the paper's world is a field here, with the paper's value as the
default (a 50×50 arena inside walls, two 4×4 obstacles, 20 type-A and 10 type-B
resources, goals of 10 cells along a wall, one robot). Variants come from
:func:`dataclasses.replace` or :meth:`ForagingConfig.from_mapping`; an impossible
world fails here, when the config is built, and never mid-episode.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from stigmergy.tiles import STORAGES, choose_storage, tiled_bytes

LAYOUTS = ("uniform", "clustered", "power_law")

#: Largest integer a field may hold: counts and sizes index int64 arrays, and a bound
#: here keeps every product of two of them exact.
MAX_INTEGER = 2**31 - 1

#: Most deposit levels a robot may choose from; the action space holds 6 per level, and
#: policies keep a table per level.
MAX_DEPOSIT_LEVELS = 256

#: The range of each numeric field, ``name → (least, most)``, both inclusive (``None``: no
#: upper bound but :data:`MAX_INTEGER` and what :func:`check_bounded` allows). Validation
#: and the documentation's table of fields both read it.
RANGES: dict[str, tuple[float, float | None]] = {
    "n_robots": (1, None),
    "width": (2, None),
    "height": (2, None),
    "n_obstacles": (0, None),
    "obstacle_size": (1, None),
    "n_type_a": (1, None),
    "n_type_b": (0, None),
    "goal_length": (1, None),
    "n_clusters": (1, None),
    "cluster_radius": (0, None),
    "n_deposit_levels": (1, None),
    "pheromone_radius": (0, None),
    "laser_range": (1, None),
    "heat_radius": (1, None),
    "max_cycles": (1, None),
    "failure_window": (1, None),
    "evaporation_rate": (0, 1),
    "diffusion_rate": (0, 1),
    "colour_noise": (0, 1),
    "thermal_noise": (0, 1),
    "pheromone_noise": (0, 1),
    "odometry_drift": (0, 1),
    "failure_fraction": (0, 1),
    "pheromone_floor": (0, None),
    "deposit_unit": (0, None),
    "pile_exponent": (0, 10),
}

#: The values each field of a fixed set of choices may take.
CHOICES: dict[str, tuple[str, ...]] = {"layout": LAYOUTS, "pheromone_storage": STORAGES}

#: Largest pheromone value a float32 field can hold.
FLOAT32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class ForagingConfig:
    """Parameters of one foraging world.

    Attributes:
        n_robots: Robots in the arena (agent ids ``robot_0 … robot_{n-1}``).
        width: Arena width in cells, walls excluded.
        height: Arena height in cells, walls excluded.
        n_obstacles: Square obstacles placed at random.
        obstacle_size: Side of each obstacle, in cells.
        n_type_a: Type-A resources (always targets).
        n_type_b: Type-B resources (to be avoided unless ``collect_type_b``).
        goal_length: Cells of each goal, a straight run along one wall.
        layout: ``"uniform"`` (the paper: resources anywhere), ``"clustered"``
            (type A in ``n_clusters`` patches, type B anywhere) or ``"power_law"``
            (type A in piles whose sizes follow a power law, as in the CPFA
            experiments: many single resources, few large piles; type B anywhere).
        n_clusters: Patches of type A in the clustered layout.
        cluster_radius: Chebyshev radius of a patch, in cells.
        pile_exponent: The power law's exponent ``a`` of the power-law layout: a pile
            of ``s`` resources is drawn with weight ``s**-a``, ``s = 1 … n_type_a``
            (0: every size alike; 2 and above: mostly single resources).
        collect_type_b: Make type B a target once every type A is delivered
            (the paper's "later stages").
        evaporation_rate: Share of every pheromone value lost per step, in [0, 1].
        diffusion_rate: Share of a cell's pheromone spread to its 8 neighbours
            per step, in [0, 1].
        pheromone_floor: Values below this are set to zero after each step.
        deposit_unit: Pheromone added by deposit level 1; level k adds k units.
        n_deposit_levels: Deposit levels a robot can choose, 0 (none) included.
        pheromone_radius: Radius of the pheromone window a robot senses; the
            window is ``(2r+1) × (2r+1)`` cells.
        laser_range: Longest distance the laser range finder reports, in cells.
        colour_noise: Standard deviation of the colour sensors' noise, as a
            share of their full scale (10).
        thermal_noise: Half-width of the thermal sensor's uniform multiplicative
            noise per cell (0.1 is ±10 %).
        pheromone_noise: Half-width of the uniform multiplicative noise of every cell
            of both pheromone windows a robot reads (0.2 is ±20 %); 0, the default,
            reads the fields exactly. An empty cell reads empty.
        heat_radius: Distance (Euclidean, cells) beyond which a resource's heat
            gradient is zero.
        odometry_drift: Probability per forward move that a robot's odometry
            records the step turned 45° to a random side, in [0, 1]: the robot's
            dead reckoning (the ``odometry`` reading) drifts from the truth, which
            the world keeps; 0 is exact odometry.
        failure_fraction: Probability that a robot fails during the episode, in
            [0, 1]; a failed robot stays where it is and does nothing (its actions
            are ignored, its pheromone evaporates).
        failure_window: A failing robot fails at a step drawn uniformly from
            1 … failure_window (a step beyond the episode's end never comes).
        max_cycles: Steps after which an episode is truncated.
        pheromone_storage: How the fields are kept — ``"dense"`` (one array of
            ``n_robots × H × W``), ``"tiled"`` (only the tiles a trail covers, same
            values; see :mod:`stigmergy.tiles`) or ``"auto"``, the faster of the two.
    """

    n_robots: int = 1
    width: int = 50
    height: int = 50
    n_obstacles: int = 2
    obstacle_size: int = 4
    n_type_a: int = 20
    n_type_b: int = 10
    goal_length: int = 10
    layout: str = "uniform"
    n_clusters: int = 3
    cluster_radius: int = 3
    pile_exponent: float = 1.5
    collect_type_b: bool = False
    evaporation_rate: float = 0.01
    diffusion_rate: float = 0.05
    pheromone_floor: float = 1e-4
    deposit_unit: float = 1.0
    n_deposit_levels: int = 4
    pheromone_radius: int = 1
    laser_range: int = 6
    colour_noise: float = 0.02
    thermal_noise: float = 0.10
    pheromone_noise: float = 0.0
    heat_radius: int = 4
    odometry_drift: float = 0.0
    failure_fraction: float = 0.0
    failure_window: int = 1000
    max_cycles: int = 20_000
    pheromone_storage: str = "auto"

    def __post_init__(self) -> None:
        for f in fields(self):
            # Plain Python values keep configs hashable, comparable and JSON-ready.
            object.__setattr__(self, f.name, _normalised(f.name, getattr(self, f.name), f.type))
        for name, (low, high) in RANGES.items():
            _in_range(name, getattr(self, name), low, high)
        for name, allowed in CHOICES.items():
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"{name}={getattr(self, name)!r}: must be one of {', '.join(allowed)}"
                )
        check_bounded(self)
        self._check_fits()

    def _check_fits(self) -> None:
        longest_wall = max(self.width, self.height)
        if self.goal_length > longest_wall:
            raise ValueError(
                f"goal_length={self.goal_length}: longer than the longest wall "
                f"({longest_wall} cells); must be <= {longest_wall}"
            )
        # Obstacles keep one free cell from the walls so that the border stays a ring
        # of free cells, which is what keeps every free cell reachable.
        room = min(self.width, self.height) - 2
        if self.n_obstacles and self.obstacle_size > room:
            raise ValueError(
                f"obstacle_size={self.obstacle_size}: an obstacle must leave a free "
                f"cell to every wall; must be <= {room} for a {self.width}×{self.height} arena"
            )
        goal_cells = 2 * self.goal_length
        # Obstacles keep a free ring of one cell around each other too; a lattice of
        # that pitch is the densest packing the generator is guaranteed to find.
        capacity = obstacle_capacity(self.width, self.height, self.obstacle_size)
        if self.n_obstacles > capacity:
            raise ValueError(
                f"n_obstacles={self.n_obstacles}: at most {capacity} obstacles of "
                f"{self.obstacle_size}×{self.obstacle_size}, each with a free ring around "
                f"it, fit a {self.width}×{self.height} arena"
            )
        free = self.width * self.height - self.n_obstacles * self.obstacle_size**2 - goal_cells
        resources = self.n_type_a + self.n_type_b
        if resources > free:
            raise ValueError(
                f"n_type_a + n_type_b = {resources}: more resources than free non-goal "
                f"cells ({free})"
            )
        if self.n_robots > free - resources:
            raise ValueError(
                f"n_robots={self.n_robots}: more robots than the free cells left by goals "
                f"and resources ({free - resources})"
            )
        if self.layout == "clustered":
            self._check_clusters_fit(free)

    def _check_clusters_fit(self, free: int) -> None:
        """The clustered layout keeps at most half of its patches' cells for type A."""
        arena = f"a {self.width}×{self.height} arena"
        if self.n_clusters > free:
            raise ValueError(
                f"n_clusters={self.n_clusters}: more patch centres than the free non-goal "
                f"cells of {arena} ({free}); lower n_clusters"
            )
        if 2 * self.n_type_a > free:
            raise ValueError(
                f"n_type_a={self.n_type_a}: the clustered layout fills at most half of the "
                f"cells around its patches, and {arena} with {self.n_obstacles} obstacles "
                f"and two goals of {self.goal_length} cells has {free} free cells "
                f"({2 * self.n_type_a} needed); lower n_type_a or use layout='uniform'"
            )
        patch = self.n_clusters * (2 * self.cluster_radius + 1) ** 2
        if self.n_type_a > patch // 2:
            raise ValueError(
                f"n_type_a={self.n_type_a}: {self.n_clusters} patches of radius "
                f"{self.cluster_radius} hold {patch} cells; at most half of them "
                f"({patch // 2}) may carry resources — raise n_clusters or cluster_radius"
            )

    @property
    def n_targets(self) -> int:
        """Resources that must be delivered before the episode ends."""
        return self.n_type_a + (self.n_type_b if self.collect_type_b else 0)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, params: Mapping[str, Any], *, source: str = "") -> ForagingConfig:
        """Build a config from a mapping (a TOML table, keyword arguments).

        Raises:
            ValueError: for a key that is not a field (the message lists the valid
                names and the closest match) or a value out of range.
        """
        check_keys(params, cls.field_names(), what="world parameter", source=source)
        return cls(**dict(params))

    def replace(self, **changes: Any) -> ForagingConfig:
        """A copy with some fields changed, validated like a new config."""
        check_keys(changes, self.field_names(), what="world parameter")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def check_bounded(config: ForagingConfig) -> None:
    """Refuse worlds that validation by range alone would let fail deep inside numpy: sizes
    beyond :data:`MAX_INTEGER`, too many deposit levels, pheromone that would overflow
    float32, and worlds whose arrays need more memory than this machine has.

    Raises:
        ValueError: naming the field (or the fields) and the bound.
    """
    for f in fields(config):
        value = getattr(config, f.name)
        if isinstance(value, int) and not isinstance(value, bool) and value > MAX_INTEGER:
            raise ValueError(f"{f.name}={value!r}: must be <= {MAX_INTEGER} (2**31 - 1)")
    if config.n_deposit_levels > MAX_DEPOSIT_LEVELS:
        raise ValueError(
            f"n_deposit_levels={config.n_deposit_levels}: must be <= {MAX_DEPOSIT_LEVELS}"
        )
    # What one field can hold, summed over the team: a cell gains at most a full
    # deposit per robot and step, and loses a share evaporation_rate of it per step.
    kept_steps = float(config.max_cycles)
    if config.evaporation_rate > 0:
        kept_steps = min(kept_steps, 1.0 / config.evaporation_rate)
    highest = (config.n_deposit_levels - 1) * config.deposit_unit * config.n_robots * kept_steps
    if highest >= FLOAT32_MAX / 10:
        raise ValueError(
            f"deposit_unit={config.deposit_unit!r}: with n_deposit_levels="
            f"{config.n_deposit_levels} and n_robots={config.n_robots} a cell could reach "
            f"{highest:.3g} pheromone, beyond what float32 holds ({FLOAT32_MAX:.3g})"
        )
    check_memory(config)


#: The fields each part of :func:`memory_estimate` grows with.
MEMORY_PARTS = {
    "pheromone fields": ("n_robots", "width", "height"),
    "grids": ("width", "height"),
    "heat stamps": ("heat_radius",),
    "pheromone windows": ("n_robots", "pheromone_radius"),
    "laser sightlines": ("laser_range",),
}


def memory_estimate(config: ForagingConfig) -> dict[str, int]:
    """Bytes the largest arrays of a world of ``config`` take, by part (see
    :data:`MEMORY_PARTS`); computed in Python integers, before anything is allocated."""
    cells = (config.width + 2) * (config.height + 2)
    window = (2 * config.pheromone_radius + 1) ** 2
    stamp = (2 * config.heat_radius + 1) ** 2
    sources = config.n_type_a + config.n_type_b
    return {
        # float32 fields, with the spare stack or the scratch of the physics step; in
        # tiles, those a trail is expected to cover.
        "pheromone fields": (
            tiled_bytes(config)
            if choose_storage(config) == "tiled"
            else 2 * 4 * config.n_robots * cells
        ),
        # floor, occupancy, heat, claims and the others' sum (8 B each), and masks.
        "grids": 42 * cells,
        # Offsets and gradient of a stamp, the sight-line samples (about 2r per offset)
        # while a stamp is built, and one cached stamp per resource cell.
        "heat stamps": stamp * (32 + 16 * 2 * (config.heat_radius + 1)) + 16 * stamp * sources,
        # Own and others' windows, and the window's offsets.
        "pheromone windows": 4 * 3 * config.n_robots * window + 16 * window,
        "laser sightlines": 16 * 8 * config.laser_range,
    }


def machine_memory() -> int:
    """Physical memory of this machine in bytes (1 TiB when the system does not say)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 2**40


def check_memory(config: ForagingConfig, available: int | None = None) -> None:
    """Raise a ValueError naming the part and its fields when a world of ``config`` needs
    more than ``available`` bytes (this machine's memory by default)."""
    available = machine_memory() if available is None else available
    parts = memory_estimate(config)
    total = sum(parts.values())
    if total <= available:
        return
    part = max(parts, key=parts.__getitem__)
    named = ", ".join(f"{name}={getattr(config, name)}" for name in MEMORY_PARTS[part])
    raise ValueError(
        f"this world needs {_gib(parts[part])} GiB for its {part} ({named}), "
        f"{_gib(total)} GiB in all; this machine has {_gib(available)} GiB"
    )


def _gib(size: int) -> str:
    gib = size / 2**30
    return f"{gib:.1f}" if gib < 1e5 else f"{gib:.3g}"


def obstacle_capacity(width: int, height: int, size: int) -> int:
    """Obstacles of side ``size`` that fit with one free cell to the walls and each other."""
    per_axis = [max((side - 2 - size) // (size + 1) + 1, 0) for side in (width, height)]
    return per_axis[0] * per_axis[1]


def check_keys(
    params: Mapping[str, Any], valid: tuple[str, ...], *, what: str, source: str = ""
) -> None:
    """Raise a ValueError naming every key of ``params`` not in ``valid``."""
    unknown = [key for key in params if key not in valid]
    if not unknown:
        return
    where = f"{source}: " if source else ""
    hints = []
    for key in unknown:
        close = difflib.get_close_matches(key, valid, n=1)
        hints.append(f"{key!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
    raise ValueError(
        f"{where}unknown {what} {', '.join(hints)}; valid names are: {', '.join(valid)}"
    )


def _normalised(name: str, value: Any, annotation: Any) -> Any:
    """``value`` as the plain Python type of the field, or a TypeError naming it."""
    kind = str(annotation)
    if kind == "bool":
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise TypeError(f"{name}={value!r}: must be true or false")
    if kind == "str":
        if isinstance(value, str):
            return value
        raise TypeError(f"{name}={value!r}: must be a string")
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}={value!r}: must be a number, not a bool")
    if kind == "int":
        if isinstance(value, numbers.Integral):
            return int(value)
        if isinstance(value, float) and value.is_integer():
            raise TypeError(f"{name}={value!r}: must be an integer (write {int(value)})")
        raise TypeError(f"{name}={value!r}: must be an integer")
    if isinstance(value, numbers.Real):
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{name}={value!r}: must be a finite number")
        return value
    raise TypeError(f"{name}={value!r}: must be a number")


def _in_range(name: str, value: float, low: float, high: float | None) -> None:
    """Refuse ``value`` outside ``[low, high]`` (``[low, ∞)`` without ``high``)."""
    if high is None and value < low:
        raise ValueError(f"{name}={value!r}: must be >= {low}")
    if high is not None and not low <= value <= high:
        raise ValueError(f"{name}={value!r}: must lie in [{low}, {high}]")
