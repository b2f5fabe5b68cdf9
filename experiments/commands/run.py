"""``stigmergy run``: one episode with a chosen world, team and seed."""

from __future__ import annotations

import argparse
import json

from experiments.commands.common import add_episode_options, world_and_team
from experiments.episodes.episode import run_episode
from experiments.episodes.team import team_label


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "run", help="run one episode and print its summary",
        description="Run one episode and print a summary (or its full record with --json).",
    )  # fmt: skip
    add_episode_options(parser)
    parser.add_argument("--json", action="store_true", help="print the episode record as JSON")
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    world, team = world_and_team(args)
    record = run_episode(world, team, args.seed)
    if args.json:
        print(json.dumps(record.to_dict(), indent=2))
        return 0
    status = "completed" if record.completed else "truncated (max_cycles reached)"
    print(
        f"{team_label(record.team)} × {record.n_robots} on a {record.config['width']}×"
        f"{record.config['height']} world, seed {record.seed}: {status} after {record.steps} "
        f"steps; delivered {record.delivered}/{record.n_targets}; moves {record.total('moves')}, "
        f"turns {record.total('turns')} ({record.wall_time_s:.2f} s)"
    )
    print(f"{'robot':<10} {'moves':>7} {'turns':>7} {'blocked':>8} {'A':>4} {'B':>4}")
    for robot in record.robots:
        print(
            f"{robot.robot_id:<10} {robot.moves:>7} {robot.turns:>7} {robot.blocked_moves:>8} "
            f"{robot.deliveries_a:>4} {robot.deliveries_b:>4}"
        )
    return 0
