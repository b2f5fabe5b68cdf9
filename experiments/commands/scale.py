"""``stigmergy scale``: single- versus multi-robot scaling on the paper's world.

Team sizes 1 to 64 by default, each policy on the same replicate seeds: the paper's
``reactive`` robot, the ``memory_only`` control (reactive that resumes its sweep: memory
without pheromone) and ``stigmergic``; every policy is compared with the first at the same
team size, and the others with each other, so the report tells memory from pheromone.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from experiments.commands.common import (
    add_run_options,
    add_world_options,
    counting_number,
    dry_run,
    execute_and_report,
    world_params,
)
from experiments.studies.spec import MAX_EPISODES, Study, build_study

DEFAULT_TEAMS = (1, 2, 4, 8, 16, 32, 64)
DEFAULT_POLICIES = ("reactive", "memory_only", "stigmergic")
#: Seeds per configuration: the fewest with which a paired test can still be significant
#: after Holm's correction over the 14 comparisons with reactive (two-sided exact p ≥ 2/2¹⁰,
#: × 14 = 0.027), and about 100 s of episodes on two cores.
DEFAULT_REPLICATES = 10
#: Upper bound and batch of seeds under --precision.
PRECISION_MAX = 200
PRECISION_BATCH = 10
DEFAULT_RESULTS = "results/scale"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "scale", help="single- versus multi-robot scaling on the paper's world",
        description="Run each policy with each team size on the paper's world (flags change "
        "the world), print the results table, and write plots and a Markdown report.",
    )  # fmt: skip
    parser.add_argument(
        "--teams", type=counting_number(1), nargs="+", default=list(DEFAULT_TEAMS), metavar="N",
        help=f"team sizes (default: {' '.join(map(str, DEFAULT_TEAMS))})",
    )  # fmt: skip
    parser.add_argument(
        "--policies", nargs="+", default=list(DEFAULT_POLICIES), metavar="POLICY",
        help="policies; the first is the baseline (default: "
        f"{' '.join(DEFAULT_POLICIES)})",
    )  # fmt: skip
    parser.add_argument(
        "--replicates", type=counting_number(1), default=DEFAULT_REPLICATES,
        help=f"seeds per configuration (default: {DEFAULT_REPLICATES}); with --precision, "
        "the seeds every configuration starts with",
    )  # fmt: skip
    parser.add_argument(
        "--precision", type=float, default=None, metavar="FRACTION",
        help="add seeds in batches of 10 (up to 200) until the 95 %% CI of every "
        "configuration's median steps is within ±FRACTION of it, e.g. 0.05",
    )  # fmt: skip
    parser.add_argument(
        "--max-cycles", type=counting_number(1), default=None,
        help="steps before an episode is truncated (default: the world's, 20000)",
    )  # fmt: skip
    parser.add_argument(
        "--root-seed", type=counting_number(0), default=2026, help="root of the replicate seeds"
    )
    parser.add_argument(
        "--dry-run", action="store_true",
        help="list the configurations and count the episodes stored and still to run; "
        "run nothing",
    )  # fmt: skip
    add_world_options(parser)
    add_run_options(parser, default_results=DEFAULT_RESULTS)
    parser.set_defaults(handler=handle)


def scaling_study(
    teams: list[int],
    policies: list[str],
    *,
    replicates: int = DEFAULT_REPLICATES,
    root_seed: int = 2026,
    world: dict[str, Any] | None = None,
    max_episodes: int = MAX_EPISODES,
    precision: float | None = None,
) -> Study:
    """The scaling study: ``policies × teams`` on ``world`` (the paper's by default);
    with ``precision``, ``replicates`` seeds to start with and more until that precision."""
    if len(set(policies)) > 1:
        baseline: dict[str, Any] = {"policy": policies[0]}
    else:
        baseline = {"n_robots": min(teams)}
    table = {
        "name": "scale",
        "description": (
            "Single- versus multi-robot foraging: steps to deliver every target and "
            "deliveries per robot-step against team size."
        ),
        "root_seed": root_seed,
        "replicates": replicates
        if precision is None
        else {
            "precision": precision,
            "min": replicates,
            "max": max(replicates, PRECISION_MAX),
            "batch": PRECISION_BATCH,
        },
        "metric": "steps",
        "baseline": baseline,
        "world": dict(world or {}),
        "team": policies[0],
        "grid": {"policy": list(dict.fromkeys(policies)), "n_robots": sorted(set(teams))},
    }
    return build_study(table, source="stigmergy scale", max_episodes=max_episodes)


def handle(args: argparse.Namespace) -> int:
    world = world_params(args)
    if args.max_cycles is not None:
        world["max_cycles"] = args.max_cycles
    study = scaling_study(
        args.teams,
        args.policies,
        replicates=args.replicates,
        root_seed=args.root_seed,
        world=world,
        precision=args.precision,
        max_episodes=args.max_episodes,
    )
    results = args.results or Path(DEFAULT_RESULTS)
    if args.dry_run:
        return dry_run(study, results)
    return execute_and_report(study, args, results)
