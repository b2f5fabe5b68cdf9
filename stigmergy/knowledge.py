"""What a robot knows before it senses anything (paper §3).

The paper's robot knows that the goal lies along a wall and how many resources it
must collect; a policy also knows the ranges of its own sensors and how many
deposit levels its actuator has, and the arena's size, a constant of the paper's
simulation (§2) that a robot may use or learn for itself. The environment holds it
as its ``knowledge`` attribute, a :class:`Knowledge`, which the experiments hand to
each policy's ``reset``; it is not in the ``infos``, whose keys stay the same at reset
and after every step (libraries such as TorchRL take the first infos' keys for
per-step quantities). :meth:`Knowledge.from_mapping` reads one from plain keys.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

from stigmergy.config import ForagingConfig


@dataclass(frozen=True)
class Knowledge:
    """A robot's a-priori knowledge.

    Attributes:
        n_targets: Resources that must be delivered for the episode to end.
        collect_type_b: Whether type B becomes a target once all of type A is delivered.
        goal_along_wall: The goal cells lie along the arena's wall.
        laser_range: Longest distance the laser reports, in cells.
        heat_radius: Cells over which a resource's heat falls to zero.
        n_deposit_levels: Deposit levels of the action, 0 … n − 1.
        pheromone_radius: Radius of the pheromone window, in cells.
        arena_width: Arena width in cells, walls excluded (columns).
        arena_height: Arena height in cells, walls excluded (rows).
    """

    n_targets: int
    collect_type_b: bool
    goal_along_wall: bool
    laser_range: int
    heat_radius: int
    n_deposit_levels: int
    pheromone_radius: int
    arena_width: int
    arena_height: int

    @classmethod
    def from_config(cls, config: ForagingConfig) -> Knowledge:
        """The knowledge every robot of a world with ``config`` is given."""
        return cls(
            n_targets=config.n_targets,
            collect_type_b=config.collect_type_b,
            goal_along_wall=True,
            laser_range=config.laser_range,
            heat_radius=config.heat_radius,
            n_deposit_levels=config.n_deposit_levels,
            pheromone_radius=config.pheromone_radius,
            arena_width=config.width,
            arena_height=config.height,
        )

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> Knowledge:
        """Read from a mapping holding (at least) every field, e.g. :meth:`to_dict`'s.

        Raises:
            KeyError: naming the fields that are missing.
        """
        if isinstance(values, Knowledge):
            return values
        names = [f.name for f in fields(cls)]
        missing = [name for name in names if name not in values]
        if missing:
            raise KeyError(f"knowledge lacks {', '.join(missing)}")
        kinds = {f.name: f.type for f in fields(cls)}
        return cls(
            **{
                name: (bool(values[name]) if kinds[name] == "bool" else int(values[name]))
                for name in names
            }
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain keys and values, one per field."""
        return asdict(self)
