"""A grid of two or more factors analysed as the factorial design it is.

Comparing each point with a baseline answers "does this setting differ from that one";
it cannot say whether a factor matters on its own or only together with another. The
design analysis fits one linear model to every episode of the grid::

    log(steps) ~ A + B + … + A:B + … + seed

with every swept dimension a categorical factor, every two-way interaction, and — when
every point ran on the same replicate seeds — the seed as a block (each seed is one
world that every point meets, the paired design in model form). The log makes effects
multiplicative (a factor that slows every team by 20 % is one effect, whatever the
world's size) and steadies the variance of a positive, right-skewed time. The ANOVA
table is of type II: each term's sum of squares given every other term not containing it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

#: Episodes' figures that can be log-transformed (positive by construction).
LOG_METRICS = ("steps", "moves", "turns")


@dataclass(frozen=True)
class DesignAnalysis:
    """The fitted model's ANOVA table and what it was fitted on.

    Attributes:
        factors: The swept dimensions, as factors.
        response: ``"log(steps)"`` or the metric's name when it is not logged.
        blocked: The replicate seed entered as a block.
        table: One row per term: ``term``, ``df``, ``sum_sq``, ``F``, ``p``, and
            ``share`` (its share of the total sum of squares); the residual last.
        n: Episodes fitted.
    """

    factors: tuple[str, ...]
    response: str
    blocked: bool
    table: pd.DataFrame
    n: int

    def term(self, *factors: str) -> pd.Series:
        """The row of a main effect (one factor) or an interaction (two)."""
        return self.table.set_index("term").loc[INTERACTION.join(factors)]


INTERACTION = " × "


def swept_factors(dims: Sequence[str], coords: Sequence[dict]) -> tuple[str, ...]:
    """The dimensions that take more than one value over the points."""
    return tuple(d for d in dims if len({repr(c[d]) for c in coords}) > 1)


def analyse(
    episodes: pd.DataFrame, factors: Sequence[str], metric: str = "steps"
) -> DesignAnalysis | None:
    """Fit the factorial model to the episodes of a grid (see the module docstring).

    Args:
        episodes: One row per episode with ``coord.<factor>``, ``seed`` and ``metric``.
        factors: Two or more swept dimensions.
        metric: The response.

    Returns:
        The analysis, or None when there are fewer than two factors, a factor whose
        episodes all have one level (the others failed), or too few episodes to leave a
        residual degree of freedom.
    """
    if len(factors) < 2 or episodes.empty:
        return None
    if any(episodes[f"coord.{factor}"].map(repr).nunique() < 2 for factor in factors):
        return None  # a factor seen at one level only (its other points failed): no contrast
    values = episodes[metric].to_numpy(dtype=float)
    logged = metric in LOG_METRICS and bool(np.all(values > 0))
    response = f"log({metric})" if logged else metric
    return _fit(episodes, np.log(values) if logged else values, factors, response)


def analyse_gain(
    pairs: pd.DataFrame, factors: Sequence[str], response: str
) -> DesignAnalysis | None:
    """Fit the factorial model to per-seed log-ratios of a comparison across a grid:
    a factor's main effect says the gain depends on it (see :func:`analyse`).

    Args:
        pairs: One row per (cell, seed) with ``coord.<factor>``, ``seed`` and
            ``log_ratio`` (the compared point's log metric minus its control's).
        factors: One or more swept dimensions of the cells.
        response: How to name the response, e.g. ``"log(steps ratio)"``.
    """
    if not factors or pairs.empty:
        return None
    if any(pairs[f"coord.{factor}"].map(repr).nunique() < 2 for factor in factors):
        return None
    return _fit(pairs, pairs["log_ratio"].to_numpy(dtype=float), factors, response)


def _fit(
    frame: pd.DataFrame, y: np.ndarray, factors: Sequence[str], response: str
) -> DesignAnalysis | None:
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm

    data = pd.DataFrame({"y": y})
    names = [f"f{i}" for i in range(len(factors))]
    for name, factor in zip(names, factors, strict=True):
        data[name] = frame[f"coord.{factor}"].map(repr).to_numpy()
    data["seed"] = frame["seed"].to_numpy()
    cells = frame.groupby([f"coord.{f}" for f in factors], dropna=False)["seed"]
    blocked = cells.apply(frozenset).nunique() == 1 and data["seed"].nunique() > 1
    terms = [f"C({n})" for n in names]
    terms += [f"C({a}):C({b})" for i, a in enumerate(names) for b in names[i + 1 :]]
    if blocked:
        terms.append("C(seed)")
    model = smf.ols("y ~ " + " + ".join(terms), data=data).fit()
    if model.df_resid < 1:
        return None
    anova = anova_lm(model, typ=2)
    readable = dict(zip(names, factors, strict=True))
    rows = []
    for term, row in anova.iterrows():
        rows.append(
            {
                "term": _term_name(str(term), readable),
                "df": float(row["df"]),
                "sum_sq": float(row["sum_sq"]),
                "F": float(row["F"]),
                "p": float(row["PR(>F)"]),
            }
        )
    # Effects first, then the block, then the residual (patsy orders terms by degree).
    rows.sort(key=lambda row: {"seed (block)": 1, "residual": 2}.get(row["term"], 0))
    table = pd.DataFrame(rows)
    table["share"] = table["sum_sq"] / table["sum_sq"].sum()
    return DesignAnalysis(tuple(factors), response, bool(blocked), table, int(len(data)))


def _term_name(term: str, readable: dict[str, str]) -> str:
    if term == "Residual":
        return "residual"
    if term == "C(seed)":
        return "seed (block)"
    parts = [part.removeprefix("C(").removesuffix(")") for part in term.split(":")]
    return INTERACTION.join(readable[p] for p in parts)
