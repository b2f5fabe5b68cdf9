"""µs per robot-step of whole compiled episodes: users' compiled policies beside the
built-ins, measured side by side in one process.

* ``wanderer`` — the compiled robot of docs/extending.md ("Your own robot, compiled"):
  without its marks against ``reactive`` (neither lays pheromone, so the world's share
  of a step is alike), with them against ``stigmergic`` (both keep their fields live);
* ``stigmergic, one hook replaced`` — a subclass of ``stigmergic`` whose
  ``covered_ahead`` hook is replaced by a copy of its own (the same rule, compiled anew),
  against ``stigmergic``.

Each is the best of ``--repeats`` episodes of the same seeds on the paper's world,
compiled beforehand (the first episode of each is not timed); CPU time of this process::

    python benchmarks/user_policies.py --robots 64 --json docs/data/benchmarks/user_policies.json
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from agents.rules import stigmergic as stigmergic_rules
from agents.stigmergic import StigmergicPolicy
from experiments.episodes.episode import simulate

#: The guide's example, as docs/extending.md writes it.
WANDERER = Path(__file__).resolve().parents[1] / "docs" / "extending.md"

covered_ahead = stigmergic_rules.covered_ahead.__class__(
    py_func=stigmergic_rules.covered_ahead.py_func,
    locals={},
    targetoptions=dict(stigmergic_rules.covered_ahead.targetoptions),
)


class OneHook(StigmergicPolicy):
    """stigmergic with its covered_ahead hook replaced (by the same rule, compiled anew)."""

    name = "one_hook"
    hooks = StigmergicPolicy.hooks.replace(covered_ahead=covered_ahead)


def _wanderer_module() -> str:
    text = WANDERER.read_text(encoding="utf-8")
    block = text.split("<!-- new file: wanderer.py -->\n```python\n", 1)[1].split("```", 1)[0]
    folder = Path(tempfile.mkdtemp())
    (folder / "wanderer.py").write_text(textwrap.dedent(block), encoding="utf-8")
    sys.path.insert(0, str(folder))
    return "wanderer:Wanderer"


def per_robot_step(world: dict, team, seeds: range, repeats: int) -> float:
    """Best CPU µs per robot-step over ``repeats`` runs of the episodes of ``seeds``."""
    simulate(world, team, seeds[0])  # compiled (or loaded) before timing
    best = float("inf")
    for _ in range(repeats):
        started, robot_steps = time.process_time(), 0
        for seed in seeds:
            record, _ = simulate(world, team, seed)
            assert record.path == "compiled", record.path_note
            robot_steps += record.steps * record.n_robots
        best = min(best, (time.process_time() - started) / robot_steps * 1e6)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=64)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--max-cycles", type=int, default=3000)
    parser.add_argument("--json", help="also store the run in this file")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    world = {"n_robots": args.robots, "max_cycles": args.max_cycles}
    seeds = range(1, 1 + args.seeds)
    wanderer = _wanderer_module()
    unmarked = {"policy": wanderer, "mark_every": 10**9}
    cases = (  # (name, team, the built-in it is compared with)
        ("reactive", "reactive", "reactive"),
        ("wanderer, no marks (docs/extending.md)", unmarked, "reactive"),
        ("stigmergic", "stigmergic", "stigmergic"),
        ("wanderer, marking (docs/extending.md)", wanderer, "stigmergic"),
        ("stigmergic, one hook replaced", OneHook, "stigmergic"),
    )
    times = {name: per_robot_step(world, team, seeds, args.repeats) for name, team, _ in cases}
    print(f"{args.robots} robots, the paper's world, {args.seeds} seeds, best of {args.repeats}")
    print("| policy | µs per robot-step | against | ratio |")
    print("|---|---:|---|---:|")
    for name, _, base in cases:
        us = times[name]
        print(f"| {name} | {us:.3f} | {base} | {us / times[base]:.2f} |")
    if args.json:
        write_run(args.json, "user_policies", {
            "robots": args.robots, "seeds": args.seeds, "repeats": args.repeats,
            "max_cycles": args.max_cycles,
            "rows": [{"policy": name, "us_per_robot_step": times[name], "against": base}
                     for name, _, base in cases],
        }, meta=meta)  # fmt: skip


if __name__ == "__main__":
    main()
