"""A large swarm with tiled pheromone fields against the dense stack, in one run.

Each storage runs in a fresh process, so that its peak resident memory (VmHWM) is its
own: the tiled world a whole episode, the dense world as many steps as it takes to
time it (its step costs robots × cells whatever the trails, so a few steps measure
it). The robots are :class:`experiments.bench.bench.StraightMover`, a vectorised stand-in
for stigmergic robots with their deposit levels (straight runs: the longest trails).
Times are CPU time per step (world step and every robot's sensors)::

    python benchmarks/swarm_tiles.py                   # 1024 robots, 400×400, 2000 steps
    python benchmarks/swarm_tiles.py --steps 1000 --scaling 8 32 128 512 1024 \
        --json docs/data/benchmarks/swarm_tiles.json
    python benchmarks/swarm_tiles.py --robots 256 --side 200 --steps 500
    python benchmarks/swarm_tiles.py --scaling 8 32 128 512 1024
    python benchmarks/swarm_tiles.py --crossover 50 100 150 200 300 --robots 32 --steps 1200

``--scaling`` adds the tiled step time at each team size (same arena, same steps),
and the exponent of its growth. ``--crossover`` runs instead both storages on arenas
of each side, whole episodes, and prints where tiles become the faster storage.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import numpy as np

RUN = r"""
import json, sys
import numpy as np
from experiments.bench.bench import swarm_step_times, swarm_world

def status(key):
    line = [l for l in open('/proc/self/status') if l.startswith(key)]
    return int(line[0].split()[1]) / 1024

robots, side, storage, steps, every = json.loads(sys.argv[1])
# The kernels loaded (from numba's cache), nothing of this world allocated yet.
swarm_step_times(swarm_world(2, 20, storage), 3)
floor = status('VmRSS')
world = swarm_world(robots, side, storage)
times = swarm_step_times(world, steps, every)
fields = world.state.pheromone
print(json.dumps({
    "storage": world.storage, "times": times, "floor_mb": floor, "peak_mb": status('VmHWM'),
    "store_mb": getattr(fields, "nbytes", 0) / 2**20,
    "open_tiles": getattr(fields, "open_tiles", -1),
}))
"""


def run(robots: int, side: int, storage: str, steps: int, every: int) -> dict:
    """One storage's figures, from a fresh process."""
    out = subprocess.run(
        [sys.executable, "-c", RUN, json.dumps([robots, side, storage, steps, every])],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=1024)
    parser.add_argument("--side", type=int, default=400)
    parser.add_argument("--steps", type=int, default=2000, help="steps of the tiled episode")
    parser.add_argument("--dense-steps", type=int, default=20, help="steps timed on dense")
    parser.add_argument("--scaling", type=int, nargs="*", default=[], help="team sizes")
    parser.add_argument("--crossover", type=int, nargs="*", default=[], help="arena sides")
    parser.add_argument("--only-scaling", action="store_true", help="run the --scaling sizes alone")
    parser.add_argument("--json", help="also store the run in this file")
    args = parser.parse_args()
    from experiments.bench.record import metadata, write_run

    meta = metadata()
    run(2, 20, "tiled", 3, 0)  # fills numba's cache, whose compiling would count as memory
    if args.crossover:
        crossover(args.robots, args.crossover, args.steps)
        return
    n, side = args.robots, args.side
    every = max(args.steps // 10, 1)
    if args.only_scaling:
        scaling(args.scaling, side, args.steps, every)
        return
    tiled = run(n, side, "tiled", args.steps, every)
    dense = run(n, side, "dense", args.dense_steps, 0)
    stack_mb = n * (side + 2) ** 2 * 4 / 2**20
    # Steady state: the last fifth of the episode, once the oldest marks flush.
    tiled_us = float(np.mean(tiled["times"][-max(len(tiled["times"]) // 5, 1) :]))
    dense_us = float(np.median(dense["times"][1:] or dense["times"]))
    figures = {"robots": n, "side": side, "steps": args.steps, "tiled": tiled, "dense": dense}
    print(f"{n} robots on {side}×{side}; dense stack {stack_mb:.0f} MB, doubled {2 * stack_mb:.0f}")
    print(f"tiled, {args.steps} steps, CPU ms per step every {every} steps:")
    print("  " + " ".join(f"{t / 1e3:.1f}" for t in tiled["times"]))
    print(
        f"  open tiles at the end {tiled['open_tiles']:,} "
        f"({tiled['open_tiles'] / n:.0f} per robot), store {tiled['store_mb']:.0f} MB"
    )
    for name, fig in (("tiled", tiled), ("dense", dense)):
        print(
            f"{name}: peak RSS {fig['peak_mb']:.0f} MB (process floor {fig['floor_mb']:.0f} MB, "
            f"above it {fig['peak_mb'] - fig['floor_mb']:.0f} MB) = "
            f"{fig['peak_mb'] / stack_mb:.1%} of one dense stack"
        )
    print(
        f"step: tiled {tiled_us / 1e3:.1f} ms (steady state), dense {dense_us / 1e3:.1f} ms "
        f"({len(dense['times'])} steps): tiled {dense_us / tiled_us:.1f}× faster"
    )
    figures.update(tiled_us=tiled_us, dense_us=dense_us, stack_mb=stack_mb)
    if args.scaling:
        figures.update(scaling(args.scaling, side, args.steps, every))
    if args.json:
        write_run(args.json, "swarm_tiles", figures, meta=meta)


def scaling(team_sizes: list[int], side: int, steps: int, every: int) -> dict:
    """Steady-state tiled step time per team size, and the exponent of its growth."""
    from experiments.bench.bench import fitted_exponent

    steady = []
    for robots in team_sizes:
        times = run(robots, side, "tiled", steps, every)["times"]
        steady.append(float(np.mean(times[-max(len(times) // 5, 1) :])))
        print(f"  tiled, {robots} robots: {steady[-1] / 1e3:.2f} ms per step", flush=True)
    exponent = fitted_exponent(team_sizes, steady)
    print(f"growth with robots {team_sizes[0]} → {team_sizes[-1]}: exponent {exponent:.2f}")
    return {"scaling": dict(zip(team_sizes, steady, strict=True)), "exponent": exponent}


def crossover(robots: int, sides: list[int], steps: int) -> None:
    """Steady-state step times of both storages per arena side, and their ratio."""
    from stigmergy.config import ForagingConfig
    from stigmergy.tiles import choose_storage, expected_cover

    every = max(steps // 10, 1)
    for side in sides:
        us = {}
        for storage in ("dense", "tiled"):
            times = run(robots, side, storage, steps, every)["times"]
            us[storage] = float(np.mean(times[-max(len(times) // 5, 1) :]))
        config = ForagingConfig(n_robots=robots, width=side, height=side, max_cycles=10**9)
        print(
            f"{robots} robots on {side}×{side}: dense {us['dense'] / 1e3:.2f} ms, tiled "
            f"{us['tiled'] / 1e3:.2f} ms per step, tiled {us['dense'] / us['tiled']:.2f}× "
            f"dense; expected cover {expected_cover(config):.2f}, auto picks "
            f"{choose_storage(config)}"
        )


if __name__ == "__main__":
    main()
