"""``stigmergy play``: watch an episode in a window, drive robots by hand, or film it.

Takes the world and team options of ``stigmergy run``; with the same seed and no
manual control it shows the very episode ``run`` records. ``--record out.gif`` (or
``.mp4``) films it without opening a window.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from experiments.commands.common import add_episode_options, world_and_team
from experiments.episodes.session import Session
from stigmergy.ui.controls import DEFAULT_SPEED, KEYS, keys_help, watch
from stigmergy.ui.recording import DEFAULT_MAX_FRAMES, record


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "play", help="watch an episode in a window, take over robots, or record a GIF/MP4",
        description=(
            "Watch one episode in a window of the paper's panels (map, pheromone overlay,\n"
            "legend, status, compass); take manual control of any robot at any moment; or,\n"
            "with --record, film the episode to a GIF or MP4 without opening a window.\n"
            "Needs pygame: pip install 'stigmergy[ui]'."
        ),
        epilog="keys in the window:\n" + keys_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    add_episode_options(parser)
    view = parser.add_argument_group("view")
    view.add_argument(
        "--overlay", choices=("off", "own", "all"), default="off",
        help="pheromone overlay: none, the selected robot's field, every field (default off)",
    )  # fmt: skip
    view.add_argument("--select", type=int, default=0, metavar="N", help="select robot_N first")
    view.add_argument(
        "--speed", type=float, default=DEFAULT_SPEED,
        help=f"steps per second in the window (default {DEFAULT_SPEED})",
    )  # fmt: skip
    view.add_argument("--paused", action="store_true", help="open the window paused")
    film = parser.add_argument_group("recording")
    film.add_argument(
        "--record", type=Path, default=None, metavar="FILE",
        help="film the episode to FILE.gif or FILE.mp4 (MP4 needs imageio-ffmpeg), or save "
        "one frame as FILE.png; opens no window",
    )  # fmt: skip
    film.add_argument(
        "--start", type=int, default=0, metavar="STEP",
        help="run unfilmed until STEP; the frame a .png shows (default 0)",
    )  # fmt: skip
    film.add_argument("--fps", type=float, default=10, help="playback frames per second (10)")
    film.add_argument("--every", type=int, default=1, help="film every N-th step (default 1)")
    film.add_argument(
        "--max-frames", type=int, default=DEFAULT_MAX_FRAMES,
        help=f"stop filming after this many frames (default {DEFAULT_MAX_FRAMES})",
    )  # fmt: skip
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from gymnasium.error import DependencyNotInstalled

    try:
        return play(args)
    except DependencyNotInstalled as error:
        print(f"stigmergy play: error: {error}", file=sys.stderr)
        return 2


def play(args: argparse.Namespace) -> int:
    world, team = world_and_team(args)
    robots = int(world.get("n_robots", 1))
    if not 0 <= args.select < robots:
        raise ValueError(f"--select {args.select}: must be a robot 0…{robots - 1}")
    if args.start < 0:
        raise ValueError(f"--start {args.start}: must be a step >= 0")
    if not math.isfinite(args.fps) or args.fps <= 0:
        raise ValueError(f"--fps {args.fps}: must be a positive number of frames per second")
    if args.record is not None:
        return film(args, world, team)
    session = Session(world, team, args.seed, render_mode="human")
    try:
        watch(
            session, speed=args.speed, paused=args.paused, overlay=args.overlay,
            selected=args.select,
        )  # fmt: skip
    except KeyboardInterrupt:
        return 130
    finally:
        session.close()
    return 0


def film(args: argparse.Namespace, world: dict[str, Any], team: Any) -> int:
    session = Session(world, team, args.seed, render_mode="rgb_array")
    try:
        result = record(
            session, args.record, fps=args.fps, every=args.every, max_frames=args.max_frames,
            overlay=args.overlay, selected=args.select, start=args.start, keys=KEYS,
        )  # fmt: skip
    finally:
        session.close()
    ending = (
        "the episode's end"
        if result.episode_over
        else "--max-frames (raise it, or film --every N-th step)"
    )
    if result.path.suffix.lower() == ".png":
        print(f"{result.path}: the frame of step {result.last_step}")
        return 0
    print(
        f"{result.path}: {result.frames} frames of steps {result.first_step}…{result.last_step}"
        f" at {args.fps:g} fps; stopped at {ending}"
    )
    return 0
