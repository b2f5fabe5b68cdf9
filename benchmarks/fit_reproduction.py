"""Fit the settings the paper leaves unstated, for the reproduction of its robot.

    python benchmarks/fit_reproduction.py [--seeds 8] [--fine-seeds 20] [--workers 2]
                                          [--results DIR]

A small grid search over what the paper does not say — the heat radius, whether its 50×50
includes the walls (a 48×48 arena inside them), the lane spacing of the sweep — for the
paper-faithful robot (``paper_faithful``, docs/fidelity.md), one robot on the paper's
world: a coarse grid (``--seeds`` episodes a point), then a finer one around its best
point (``--fine-seeds`` episodes a point, whose figures replace the coarse ones), on seeds
of their own (root seed
:data:`FIT_ROOT_SEED`), disjoint from the seeds the reproduction reports
(experiments/specs/reproduction.toml; checked here). A point's score is its worse
relative miss of the paper's two means, ``max(|moves / 3041 − 1|, |turns / 1232 − 1|)``;
the table is printed best first, and the best point is compared with the fitted variant
the spec ships. Episodes are stored in the results folder, so a second run reuses them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from experiments.analysis.tables import load
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study, load_study
from experiments.studies.store import ResultStore

PAPER = {"moves": 3041.0, "turns": 1232.0}
FIT_ROOT_SEED = 20_261_213
SPEC = Path(__file__).resolve().parents[1] / "experiments" / "specs" / "reproduction.toml"

#: The unstated settings and the values of the coarse grid.
ARENAS = {"50x50": 50, "48x48": 48}  # the paper's 50×50 as the arena, or with its walls
HEAT_RADII = (4, 6, 8, 10)
LANE_SPACINGS = (9, 13, 17, 21)  # 2 · heat_radius + 1 for each radius above


def fit_table(name: str, seeds: int, radii: tuple[int, ...], spacings: tuple[int, ...]) -> dict:
    """A grid of arenas × heat radii × lane spacings as a study spec table."""
    return {
        "name": name,
        "description": "Grid over the paper's unstated settings, paper-faithful robot.",
        "root_seed": FIT_ROOT_SEED,
        "replicates": seeds,
        "team": "paper_faithful",
        "world": {"n_robots": 1, "max_cycles": 20000},
        "variants": [
            {"name": arena, "world": {"width": side, "height": side}}
            for arena, side in ARENAS.items()
        ],
        "grid": {"heat_radius": list(radii), "team.lane_spacing": list(spacings)},
    }


def score(moves: float, turns: float) -> float:
    """The worse of the two relative misses of the paper's means."""
    return max(abs(moves / PAPER["moves"] - 1), abs(turns / PAPER["turns"] - 1))


def run_grid(table: dict, results: str, workers: int) -> list[tuple]:
    """Run a grid (reusing stored episodes); ``(score, coords, moves, turns, completed)``
    per point."""
    study = build_study(table)
    with ResultStore(results) as store:
        run_study(study, store, workers=workers, progress=False)
    frame = load(results, study.name).episodes
    rows = []
    for point in study.points:
        episodes = frame[frame["label"] == point.label]
        moves, turns = episodes["moves"].mean(), episodes["turns"].mean()
        completed = episodes["completed"].mean()
        rows.append((score(moves, turns), point.coords, moves, turns, completed))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="episodes per coarse point")
    parser.add_argument("--fine-seeds", type=int, default=20, help="episodes per fine point")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument("--results", default="results/fit-reproduction", help="results folder")
    args = parser.parse_args(argv)

    coarse = fit_table("fit-coarse", args.seeds, HEAT_RADII, LANE_SPACINGS)
    reported = load_study(SPEC)
    shared = set(build_study(coarse).seeds()) & set(reported.seeds())
    if shared:
        print(f"fit seeds overlap the reported ones: {sorted(shared)}", file=sys.stderr)
        return 1
    rows = run_grid(coarse, args.results, args.workers)
    # Then a finer grid around the coarse optimum: one radius and two lanes either side.
    radius = min(rows, key=lambda row: row[0])[1]["heat_radius"]
    spacing = min(rows, key=lambda row: row[0])[1]["team.lane_spacing"]
    fine = fit_table(
        "fit-fine",
        args.fine_seeds,
        tuple(r for r in (radius - 1, radius, radius + 1) if r >= 1),
        tuple(s for s in (spacing - 2, spacing, spacing + 2) if s >= 1),
    )
    fine_rows = run_grid(fine, args.results, args.workers)
    refined = {json.dumps(row[1], sort_keys=True) for row in fine_rows}
    rows = fine_rows + [row for row in rows if json.dumps(row[1], sort_keys=True) not in refined]
    rows.sort(key=lambda row: row[0])
    print(
        f"{len(rows)} points, {len(fine_rows)} of them on {args.fine_seeds} seeds and the rest "
        f"on {args.seeds} (root seed {FIT_ROOT_SEED})"
    )
    print(f"{'arena':>6} {'heat_r':>6} {'lanes':>5} {'seeds':>5} {'moves':>7} {'turns':>7} "
          f"{'d_moves':>8} {'d_turns':>8} {'done':>5}")  # fmt: skip
    for row in rows:
        _, coords, moves, turns, done = row
        seeds = args.fine_seeds if row in fine_rows else args.seeds
        print(
            f"{coords['variant']:>6} {coords['heat_radius']:>6} "
            f"{coords['team.lane_spacing']:>5} {seeds:>5} {moves:7.0f} {turns:7.0f} "
            f"{moves / PAPER['moves'] - 1:+8.1%} {turns / PAPER['turns'] - 1:+8.1%} "
            f"{done:5.0%}"
        )
    best = rows[0][1]
    print(f"best: {best} (worse miss {rows[0][0]:.1%})")
    print(spec_agreement(reported, best))
    return 0


def spec_agreement(reported, best: dict) -> str:  # noqa: ANN001 - a Study
    """Whether the spec's fitted variant carries the best point's settings."""
    fitted = [p for p in reported.points if p.coords.get("variant") == "fitted"]
    if not fitted:
        return "the spec has no 'fitted' variant"
    config, team = fitted[0].config, fitted[0].team[0]
    wanted = {
        "width": ARENAS[best["variant"]],
        "height": ARENAS[best["variant"]],
        "heat_radius": best["heat_radius"],
        "lane_spacing": best["team.lane_spacing"],
    }
    shipped = {
        "width": config["width"],
        "height": config["height"],
        "heat_radius": config["heat_radius"],
        "lane_spacing": team.get("lane_spacing"),
    }
    if shipped == wanted:
        return "the spec's fitted variant has these settings"
    return f"the spec's fitted variant differs: it has {shipped}"


if __name__ == "__main__":
    sys.exit(main())
