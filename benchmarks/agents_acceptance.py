"""Acceptance figures of the policies (issue 3), printed; exits non-zero if a line fails.

    python benchmarks/agents_acceptance.py [--quick] [--workers N]

1. Paper world (``ForagingConfig()`` defaults): one ``reactive`` robot, 100 seeds,
   every episode must collect all 20 type-A resources within ``max_cycles``; mean
   and median moves and turns next to the paper's 3041 and 1232.
2. Loop freedom: ``reactive`` and ``stigmergic``, teams of 1, 2, 4 and 8, 200 seeds
   each on the paper world; no robot may end up in a loop (an outside monitor on
   the true trajectory, the same as the test suite's) and every episode must
   complete.
3. Clustered layout: ``stigmergic`` against ``reactive`` on total moves, 1 and 4
   robots, 50 seeds (common seeds: the same worlds for both); the stigmergic mean
   must be lower. Both policies run on the same seeds, so they are compared on
   seed-matched pairs (``experiments.analysis.stats.compare``: Wilcoxon signed-rank of the
   per-seed log-ratios, two-sided, the Hodges–Lehmann ratio with the interval the test
   inverts), and so is the control that lacks
   the pheromone (the reactive robot resuming its sweep). The uniform layout is
   reported the same way, without a pass/fail line.
4. Decision time: µs per ``act`` call, per policy, measured inside the episode loop.

``--quick`` runs a tenth of the seeds (a smoke run, not the acceptance).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from experiments.analysis import stats

PAPER_MOVES, PAPER_TURNS = 3041, 1232


@dataclass(frozen=True)
class Result:
    policy: str
    n_robots: int
    layout: str
    seed: int
    completed: bool
    steps: int
    moves: int
    turns: int
    stuck: int
    watchdog: int
    act_calls: int
    act_seconds: float


def episode(
    policy: str | dict,
    n_robots: int,
    layout: str,
    seed: int,
    monitor: bool,
    world: tuple[tuple[str, float], ...] = (),
) -> Result:
    """One episode of a uniform team, with the loop monitor and act() timing."""
    import agents
    import stigmergy

    env = stigmergy.parallel_env(n_robots=n_robots, layout=layout, **dict(world))
    observations, infos = env.reset(seed=seed)
    policies = {}
    for index, robot_id in enumerate(env.possible_agents):
        p = agents.make(policy)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1, index)))
        p.reset(
            robot_id,
            env.observation_space(robot_id),
            env.action_space(robot_id),
            rng,
            env.knowledge,
        )
        policies[robot_id] = p
    privileged = any(p.privileged for p in policies.values())
    loops = LoopMonitor(n_robots) if monitor else None
    completed, steps, calls, spent = False, 0, 0, 0.0
    clock = time.perf_counter
    while env.agents:
        state = env.state() if privileged else None
        actions = {}
        started = clock()
        for robot_id in env.agents:
            p = policies[robot_id]
            if privileged:
                actions[robot_id] = p.act(observations[robot_id], state)
            else:
                actions[robot_id] = p.act(observations[robot_id])
        spent += clock() - started
        calls += len(actions)
        observations, _, terminations, _, infos = env.step(actions)
        steps += 1
        if loops is not None:
            loops.observe(env, infos, steps)
        completed = completed or any(terminations.values())
    total = lambda key: sum(int(info[key]) for info in infos.values())  # noqa: E731
    return Result(
        str(policy),
        n_robots,
        layout,
        seed,
        completed,
        steps,
        total("moves"),
        total("turns"),
        len(loops.stuck) if loops else 0,
        sum(getattr(getattr(p, "watchdog", None), "detections", 0) for p in policies.values()),
        calls,
        spent,
    )


class LoopMonitor:
    """Same rule as tests/agents/conftest.py: chunks of 400 steps; a robot is stuck
    when it grabbed and dropped nothing for two chunks and at most 10 % of the
    (row, col, heading) states of the last one were new."""

    def __init__(self, n_robots: int, chunk: int = 400, new_share: float = 0.1) -> None:
        self.chunk, self.new_share = chunk, new_share
        self.states = [set() for _ in range(n_robots)]
        self.before: list[set | None] = [None] * n_robots
        self.progress: list[list[int]] = [[] for _ in range(n_robots)]
        self.stuck: list[tuple[int, int]] = []

    def observe(self, env, infos, step: int) -> None:
        state = env.world.state
        pos, heading = state.robot_pos.tolist(), state.robot_heading.tolist()
        for i, states in enumerate(self.states):
            states.add((pos[i][0], pos[i][1], heading[i]))
        if step % self.chunk:
            return
        for i, robot_id in enumerate(env.possible_agents):
            info = infos[robot_id]
            history = self.progress[i]
            history.append(int(info["grabs"]) + int(info["drops"]))
            states, before = self.states[i], self.before[i]
            idle = len(history) >= 3 and history[-1] == history[-3]
            if idle and before is not None and len(states - before) <= self.new_share * len(states):
                self.stuck.append((i, step))
            self.before[i], self.states[i] = states, set()


def run_all(jobs: list[tuple], workers: int) -> list[Result]:
    if workers <= 1:
        return [episode(*job) for job in jobs]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(episode, *zip(*jobs, strict=True), chunksize=4))


def paired_text(comparison: stats.Comparison) -> str:
    """The test, the Hodges–Lehmann per-seed ratio with its CI and the two-sided p of a
    comparison."""
    return (
        f"{comparison.test}, ratio {comparison.ratio:.3g} "
        f"({comparison.ratio_low:.3g}–{comparison.ratio_high:.3g}), p {comparison.p:.2g}"
    )


def describe(values: list[int]) -> str:
    return f"mean {statistics.fmean(values):7.1f}  median {statistics.median(values):7.1f}"


def pheromone_sweep(n_seeds: int, workers: int) -> None:
    """Stigmergic total moves on the clustered layout under other pheromone physics,
    against the reactive robot (which lays nothing, so its figures do not change)."""
    print(f"\n5. Pheromone physics (clustered, {n_seeds} seeds): stigmergic mean moves")
    settings = [
        (("evaporation_rate", 0.01), ("diffusion_rate", 0.05)),
        (("evaporation_rate", 0.003), ("diffusion_rate", 0.05)),
        (("evaporation_rate", 0.003), ("diffusion_rate", 0.01)),
        (("evaporation_rate", 0.001), ("diffusion_rate", 0.01)),
    ]
    for n in (1, 4):
        reactive = [
            r.moves
            for r in run_all(
                [("reactive", n, "clustered", s, False) for s in range(n_seeds)], workers
            )
        ]
        print(f"   n={n}: reactive {describe(reactive)}")
        for world in settings:
            rows = run_all(
                [("stigmergic", n, "clustered", s, False, world) for s in range(n_seeds)],
                workers,
            )
            moves = [r.moves for r in rows]
            seeds = list(range(n_seeds))
            label = ", ".join(f"{k}={v}" for k, v in world)
            print(
                f"   n={n}: {label}: {describe(moves)}, complete "
                f"{sum(r.completed for r in rows)}/{len(rows)}; against reactive: "
                f"{paired_text(stats.compare(moves, reactive, seeds, seeds))}"
            )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a tenth of the seeds")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--pheromone", action="store_true", help="also sweep the world's pheromone physics"
    )
    parser.add_argument(
        "--only-pheromone", action="store_true", help="run the pheromone sweep alone"
    )
    args = parser.parse_args(argv)
    scale = 10 if args.quick else 1
    if args.only_pheromone:
        pheromone_sweep(50 // scale, args.workers)
        return 0
    failures: list[str] = []
    started = time.perf_counter()

    def check(ok: bool, line: str) -> None:
        print(("PASS " if ok else "FAIL ") + line)
        if not ok:
            failures.append(line)

    # 1. The paper's world, one reactive robot.
    n_paper = 100 // scale
    paper = run_all([("reactive", 1, "uniform", s, True) for s in range(n_paper)], args.workers)
    done = sum(r.completed for r in paper)
    print(f"\n1. Paper world, one reactive robot, {n_paper} seeds (max_cycles 20000)")
    print(f"   moves  {describe([r.moves for r in paper])}   paper {PAPER_MOVES}")
    print(f"   turns  {describe([r.turns for r in paper])}   paper {PAPER_TURNS}")
    print(f"   steps  {describe([r.steps for r in paper])}   max {max(r.steps for r in paper)}")
    check(done == n_paper, f"all 20 type A collected in {done}/{n_paper} episodes")

    # 2. Loop freedom.
    n_loop = 200 // scale
    jobs = [
        (policy, n, "uniform", s, True)
        for policy in ("reactive", "stigmergic")
        for n in (1, 2, 4, 8)
        for s in range(n_loop)
    ]
    loops = run_all(jobs, args.workers)
    print(f"\n2. Loop freedom, paper world, {n_loop} seeds per policy and team size")
    for policy in ("reactive", "stigmergic"):
        for n in (1, 2, 4, 8):
            rows = [r for r in loops if r.policy == policy and r.n_robots == n]
            stuck = sum(r.stuck > 0 for r in rows)
            complete = sum(r.completed for r in rows)
            detections = sum(r.watchdog for r in rows)
            print(
                f"   {policy:10s} n={n}: complete {complete}/{len(rows)}, episodes with a "
                f"stuck robot {stuck}, watchdog detections {detections} "
                f"(steps {describe([r.steps for r in rows])})"
            )
            check(
                stuck == 0 and complete == len(rows),
                f"{policy} n={n}: no loops, all complete",
            )

    # 3. Stigmergic against reactive.
    n_cmp = 50 // scale
    print(f"\n3. Total moves, stigmergic vs reactive, {n_cmp} common seeds")
    resume = {"policy": "reactive", "restart_sweep": False}
    specs = {"reactive": "reactive", "stigmergic": "stigmergic", "reactive, resuming": resume}
    comparison = run_all(
        [
            (spec, n, layout, s, False)
            for layout in ("clustered", "uniform")
            for n in (1, 4)
            for spec in specs.values()
            for s in range(n_cmp)
        ],
        args.workers,
    )
    for layout in ("clustered", "uniform"):
        for n in (1, 4):
            moves = {
                name: [
                    r.moves
                    for r in comparison
                    if r.layout == layout and r.n_robots == n and r.policy == str(spec)
                ]
                for name, spec in specs.items()
            }
            reactive, stigmergic = moves["reactive"], moves["stigmergic"]
            diff = statistics.fmean(stigmergic) - statistics.fmean(reactive)
            share = diff / statistics.fmean(reactive)
            seeds = list(range(n_cmp))  # every policy ran on the same seeds, in order
            against = stats.compare(stigmergic, reactive, seeds, seeds)
            print(
                f"   {layout:9s} n={n}: reactive {describe(reactive)} | stigmergic "
                f"{describe(stigmergic)} | diff {diff:+7.1f} ({share:+.1%}), "
                f"{paired_text(against)}"
            )
            # The control that lacks the pheromone: a plain memory of the sweep.
            resuming = moves["reactive, resuming"]
            control = stats.compare(stigmergic, resuming, seeds, seeds)
            print(
                f"   {'':9s}      reactive resuming its sweep (restart_sweep=False) "
                f"{describe(resuming)}; stigmergic against it: {paired_text(control)}"
            )
            if layout == "clustered":
                check(diff < 0, f"clustered n={n}: stigmergic needs fewer moves")

    # 4. Decision time.
    print("\n4. Decision time per act() call (inside the episode loop, this machine)")
    timing = [r for r in paper + loops if r.n_robots in (1, 8)]
    planner = run_all(
        [("privileged_planner", n, "uniform", s, False) for n in (1, 8) for s in range(5)],
        args.workers,
    )
    for policy in ("reactive", "stigmergic", "privileged_planner"):
        for n in (1, 8):
            rows = [r for r in timing + planner if r.policy == policy and r.n_robots == n]
            if rows:
                us = 1e6 * sum(r.act_seconds for r in rows) / sum(r.act_calls for r in rows)
                print(f"   {policy:18s} n={n}: {us:5.2f} µs per act")
    rows = [r for r in planner if r.n_robots == 1]
    print(
        f"   (reference: privileged_planner, one robot, 5 seeds: moves "
        f"{describe([r.moves for r in rows])}, turns {describe([r.turns for r in rows])})"
    )

    if args.pheromone:
        pheromone_sweep(n_cmp, args.workers)

    print(f"\n{len(failures)} failing line(s); {time.perf_counter() - started:.0f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
