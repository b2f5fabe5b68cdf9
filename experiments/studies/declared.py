"""Comparisons a spec declares before it runs, and the Holm families they fall into.

A study's report tests what its spec declares, so that the correction for multiple tests
covers a family fixed in advance rather than whatever the report happens to print::

    [[compare]]
    policy = "stigmergic"      # a swept dimension and the value compared…
    against = "memory_only"    # …against this value of the same dimension
    family = "pheromone"       # the Holm family (default "main")

Each point whose ``policy`` is ``stigmergic`` is compared with the point of the same
coordinates but ``policy = "memory_only"`` (at every team size and layout of the grid);
Holm runs over all the pairs of one family. A spec without ``[[compare]]`` gets the
report's own comparisons (against the baseline, policy against policy, each control
against the policy it ablates), one Holm family per table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

#: Keys of a ``[[compare]]`` table besides the swept dimension it names.
COMPARE_KEYS = ("against", "family")
DEFAULT_FAMILY = "main"


@dataclass(frozen=True)
class DeclaredComparison:
    """One ``[[compare]]`` table: points with ``dim = value`` against ``dim = against``.

    Attributes:
        dim: The swept dimension whose values are compared.
        value: The value of the configurations compared.
        against: The value of those they are compared against (everything else equal).
        family: The Holm family it belongs to.
    """

    dim: str
    value: Any
    against: Any
    family: str = DEFAULT_FAMILY

    def to_dict(self) -> dict[str, Any]:
        return {"dim": self.dim, "value": self.value, "against": self.against,
                "family": self.family}  # fmt: skip


def declared_comparisons(
    tables: Any, dims: Sequence[str], values: Mapping[str, list[Any]], source: str
) -> tuple[DeclaredComparison, ...]:
    """Validate a spec's ``compare`` array of tables.

    Args:
        tables: The spec's ``compare`` value.
        dims: The study's swept dimensions.
        values: Each dimension's swept values.
        source: What to name in messages (the file).

    Raises:
        ValueError: One line naming the table and what is wrong with it.
    """
    if not isinstance(tables, list) or not tables or not all(isinstance(t, dict) for t in tables):
        raise ValueError(f"{source}: compare must be an array of tables ([[compare]])")
    declared = []
    for index, table in enumerate(tables, start=1):
        where = f"{source}: [[compare]] #{index}"
        named = [key for key in table if key not in COMPARE_KEYS]
        if len(named) != 1 or named[0] not in dims:
            raise ValueError(
                f"{where}: give one swept dimension and its value (swept: "
                f"{', '.join(dims) or 'none'}), 'against' and optionally 'family'; got "
                f"{', '.join(map(repr, named)) or 'no dimension'}"
            )
        dim = named[0]
        if "against" not in table:
            raise ValueError(f"{where}: needs 'against', the {dim} to compare {dim} with")
        for key in (dim, "against"):
            if table[key] not in values[dim]:
                raise ValueError(
                    f"{where}: {key}={table[key]!r} is not one of the swept {dim} values"
                )
        if table[dim] == table["against"]:
            raise ValueError(f"{where}: {dim}={table[dim]!r} is compared against itself")
        family = table.get("family", DEFAULT_FAMILY)
        if not isinstance(family, str) or not family.strip():
            raise ValueError(f"{where}: family={family!r}: must be a non-empty string")
        comparison = DeclaredComparison(dim, table[dim], table["against"], family)
        if any((c.dim, c.value, c.against) == (dim, comparison.value, comparison.against)
               for c in declared):  # fmt: skip
            raise ValueError(f"{where}: repeats an earlier [[compare]] of {dim}")
        declared.append(comparison)
    return tuple(declared)
