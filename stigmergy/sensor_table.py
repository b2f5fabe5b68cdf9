"""The sensors as one table: everything the world knows about an observation key.

One :class:`Sensor` per key of the observation, in the order of the observation
(and of its flat form). Each entry names its Gymnasium space (built from the
config), its numpy reference, its noise draw and how the compiled engine reads
it. The spaces (:mod:`stigmergy.spaces`), both engines of
:class:`~stigmergy.world.World`, the documentation tables and the tests all read
:data:`SENSORS`; a new sensor is one entry here, its reference in
:mod:`stigmergy.sensors` and its kernel in :mod:`stigmergy.kernels`.

The noise of every sensor is drawn in table order, so that both engines consume the
sensor stream identically: by :func:`draw_noise` from the numpy Generator on the
reference engine, and on the fast engine when a sensor draws its own noise in Python;
otherwise the fast engine draws the built-in colour and thermal noise in compiled code
(:mod:`stigmergy.stepping`), the same values from a packed copy of the same stream.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from gymnasium import spaces

from stigmergy import sensors
from stigmergy.config import MAX_INTEGER, ForagingConfig
from stigmergy.constants import COLOUR_FULL_SCALE, N_HEADINGS, Item
from stigmergy.dynamics import type_b_is_target
from stigmergy.heat import gradient_offsets
from stigmergy.types import WorldState

#: ``reference(state, config, noise) -> (n, *shape)`` array of the space's dtype.
Reference = Callable[[WorldState, ForagingConfig, "np.ndarray | None"], np.ndarray]
#: ``noise(config, rng, n_robots) -> array or None`` — one sensor's draw for a step.
NoiseDraw = Callable[[ForagingConfig, np.random.Generator, int], "np.ndarray | None"]


@dataclass(frozen=True)
class Sensor:
    """One observation key.

    Attributes:
        name: The key in the observation dict.
        shape: Its per-robot shape, for the documentation (e.g. ``"(k, k)"``).
        meaning: What the reading is, for the documentation.
        space: ``space(config)`` — its :class:`gymnasium.spaces.Box`, whose shape and
            dtype are those of every robot's reading.
        reference: ``reference(state, config, noise)`` — the numpy definition, one
            row per robot, shape ``(n, *space.shape)``.
        noise: ``noise(config, rng, n_robots)`` — this step's draw handed to both
            engines (None: a noiseless sensor; a draw may also return None).
        kernel: A compiled ``kernel(world, noise, out)`` of the fast engine: reads the
            :class:`~stigmergy.kernels.WorldArrays` and writes ``out`` (n, size) in
            place (``noise`` an empty array when none). None: the fast engine uses
            ``reference`` — unless ``fused``.
        fused: Read by :func:`stigmergy.kernels.read_sensors`, into the
            :class:`~stigmergy.kernels.SensorReadings` field of the same name.
    """

    name: str
    shape: str
    meaning: str
    space: Callable[[ForagingConfig], spaces.Box]
    reference: Reference
    noise: NoiseDraw | None = None
    kernel: Callable | None = None
    fused: bool = False


def integer_box(high: int) -> spaces.Box:
    """An int64 reading of shape (1,) in 0 … ``high``."""
    return spaces.Box(0, high, shape=(1,), dtype=np.int64)


def real_box(high: float, shape: tuple[int, ...]) -> spaces.Box:
    """A float32 reading in 0 … ``high``."""
    return spaces.Box(0.0, high, shape=shape, dtype=np.float32)


def max_pheromone(config: ForagingConfig) -> float:
    """Upper bound of any cell of a robot's field, and of the sum of all robots' fields.

    Robots never share a cell, so a step adds at most ``d = (n_deposit_levels - 1) ·
    deposit_unit`` to any cell over all fields together; diffusion averages a cell with
    its neighbours, which never raises the largest value, and evaporation then keeps the
    share ``1 - e``. So after ``t`` steps no cell of the summed field exceeds
    ``d · min(t, (1 - e) / e)``, whatever the team's size: ``d · (1 - e) / e`` unless
    evaporation is so slow that the episode ends first (``t = max_cycles``).
    """
    laid = (config.n_deposit_levels - 1) * config.deposit_unit
    rate = config.evaporation_rate
    kept_steps = float(config.max_cycles)
    if rate > 0:
        kept_steps = min(kept_steps, (1.0 - rate) / rate)
    # The margin covers float32 rounding of the fields; the floor keeps the Box non-empty.
    return float(np.clip(1.01 * laid * kept_steps, 1.0, np.finfo(np.float32).max))


def max_heat(config: ForagingConfig) -> float:
    """Upper bound of a thermal reading: every cell within ``heat_radius`` of the cell
    holding a resource (one resource per cell at most), with the largest noise."""
    _, gradient = gradient_offsets(config.heat_radius)
    return float(gradient.sum()) * (1.0 + config.thermal_noise)


def _window(config: ForagingConfig) -> tuple[int, int]:
    side = 2 * config.pheromone_radius + 1
    return side, side


def _pheromone_space(config: ForagingConfig) -> spaces.Box:
    # A reading is a cell's value times a factor of at most 1 + pheromone_noise.
    high = max_pheromone(config) * (1.0 + config.pheromone_noise)
    high = min(high, float(np.finfo(np.float32).max))
    return real_box(high, _window(config))


def _odometry_space(config: ForagingConfig) -> spaces.Box:
    # The same for every world, like every other space: a recorded step is one cell
    # along each axis at most, and no episode has more steps than an int field holds.
    return spaces.Box(-MAX_INTEGER, MAX_INTEGER, shape=(2,), dtype=np.int64)


def _stage(state: WorldState, config: ForagingConfig, noise: None) -> np.ndarray:
    return np.full((state.n_robots, 1), int(type_b_is_target(state, config)), dtype=np.int64)


def _pheromone_own(
    state: WorldState, config: ForagingConfig, noise: np.ndarray | None
) -> np.ndarray:
    return sensors.noisy_window(sensors.pheromone_window(state, config.pheromone_radius)[0], noise)


def _pheromone_others(
    state: WorldState, config: ForagingConfig, noise: np.ndarray | None
) -> np.ndarray:
    return sensors.noisy_window(sensors.pheromone_window(state, config.pheromone_radius)[1], noise)


def _window_noise(config: ForagingConfig, rng: np.random.Generator, n: int) -> np.ndarray | None:
    side = 2 * config.pheromone_radius + 1
    return sensors.pheromone_noise(config.pheromone_noise, rng, n, side * side)


SENSORS: tuple[Sensor, ...] = (
    Sensor(
        "laser", "(1,)", "free cells ahead, 0 … laser_range",
        space=lambda config: integer_box(config.laser_range),
        reference=lambda state, config, noise: sensors.laser(state, config.laser_range)[:, None],
        fused=True,
    ),
    Sensor(
        "colour", "(2,)", "[green, blue] under the robot, 0 … 10",
        space=lambda config: real_box(COLOUR_FULL_SCALE, (2,)),
        reference=lambda state, config, noise: sensors.colour(sensors.surface_under(state), noise),
        noise=lambda config, rng, n: sensors.colour_noise(config.colour_noise, rng, n),
        fused=True,
    ),
    Sensor(
        "thermal", "(3, 3)", "heat ahead; rows far → near, columns left → right",
        space=lambda config: real_box(max_heat(config), (sensors.THERMAL_DEPTH, 3)),
        reference=lambda state, config, noise: sensors.thermal(state, noise),
        noise=lambda config, rng, n: sensors.thermal_noise(config.thermal_noise, rng, n),
        fused=True,
    ),
    Sensor(
        "heading", "(1,)", "compass, 0 = north … 7 = north-west (clockwise)",
        space=lambda config: integer_box(N_HEADINGS - 1),
        reference=lambda state, config, noise: state.robot_heading.copy()[:, None],
        fused=True,
    ),
    Sensor(
        "carrying", "(1,)", "0 nothing, 1 type A, 2 type B",
        space=lambda config: integer_box(int(max(Item))),
        reference=lambda state, config, noise: state.carried_type()[:, None],
        fused=True,
    ),
    Sensor(
        "blocked", "(1,)", "1 if this step's forward move was blocked",
        space=lambda config: integer_box(1),
        reference=lambda state, config, noise: state.blocked.astype(np.int64)[:, None],
        fused=True,
    ),
    Sensor(
        "stage", "(1,)", "1 once type B has become a target",
        space=lambda config: integer_box(1),
        reference=_stage,
        fused=True,
    ),
    Sensor(
        "pheromone_own", "(k, k)", "own field around the robot, row 0 ahead",
        space=_pheromone_space,
        reference=_pheromone_own,
        noise=_window_noise,
        fused=True,
    ),
    Sensor(
        "pheromone_others", "(k, k)", "sum of the other robots' fields, same window",
        space=_pheromone_space,
        reference=_pheromone_others,
        noise=_window_noise,
        fused=True,
    ),
    Sensor(
        "odometry", "(2,)", "(row, col) from the start cell, by dead reckoning",
        space=_odometry_space,
        reference=lambda state, config, noise: state.odometry.copy(),
        fused=True,
    ),
)  # fmt: skip

#: The observation's keys, in order.
OBSERVATION_KEYS: tuple[str, ...] = tuple(sensor.name for sensor in SENSORS)


@lru_cache(maxsize=64)
def reading_layouts(
    table: tuple[Sensor, ...], config: ForagingConfig
) -> tuple[tuple[str, tuple[int, ...], np.dtype], ...]:
    """``(name, shape, dtype)`` of one robot's reading of every sensor, from its space.

    Cached per table and config: building the spaces costs more than a reset's other
    work, and every world of a config has the same layouts.
    """
    spaces = [(s.name, s.space(config)) for s in table]
    return tuple((name, space.shape, space.dtype) for name, space in spaces)


def draw_noise(
    table: tuple[Sensor, ...], config: ForagingConfig, rng: np.random.Generator, n_robots: int
) -> dict[str, np.ndarray]:
    """This step's noise of every noisy sensor, drawn in table order from ``rng``: the
    numbers the compiled draws of the fast engine make too (module docstring)."""
    drawn = {}
    for sensor in table:
        if sensor.noise is not None:
            value = sensor.noise(config, rng, n_robots)
            if value is not None:
                drawn[sensor.name] = value
    return drawn


def observation_table(table: tuple[Sensor, ...] = SENSORS) -> str:
    """The reStructuredText table of the observation keys, as in :mod:`stigmergy.spaces`."""
    config = ForagingConfig()
    rows = [(f"``{s.name}``", str(s.space(config).dtype), s.shape, s.meaning) for s in table]
    return _grid(("key", "dtype", "shape", "meaning"), rows, (24, 7, 8, 51), rst=True)


def markdown_table(table: tuple[Sensor, ...] = SENSORS) -> str:
    """The same table in Markdown, for the README."""
    config = ForagingConfig()
    rows = [(f"`{s.name}`", str(s.space(config).dtype), s.shape, s.meaning) for s in table]
    return _grid(("key", "dtype", "shape", "meaning"), rows, None, rst=False)


def _grid(header, rows, widths, *, rst: bool) -> str:
    if not rst:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])
    rule = "  ".join("=" * w for w in widths)

    def line(cells):
        return "  ".join(cell.ljust(w) for cell, w in zip(cells, widths, strict=True)).rstrip()

    return "\n".join([rule, line(header), rule, *(line(row) for row in rows), rule])
