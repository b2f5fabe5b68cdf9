"""Generated parts of BENCHMARKS.md, each written from a stored benchmark run.

A run is ``docs/data/benchmarks/NAME.json`` (see :mod:`experiments.bench.record`),
written by the benchmark's ``--json`` (``--out`` for ``stigmergy bench``). Each part
states the run it comes from — command, date, commit, versions, the machine's load —
and every ratio and every verdict against a target is computed here from the stored
measurements. A target is a named constant below, with where it comes from.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

from experiments.bench.bench import BenchResult, Row, format_table
from experiments.bench.record import RUNS, read_run
from experiments.docs.blocks import Generator
from experiments.docs.markdown import at_least, at_most, num, part, table, targets, times

# The vector env's targets, as the issue that asked for it set them.
#: µs per agent-step, 64 worlds × 16 robots.
VECTOR_MANY_WORLDS_US = 0.35
#: µs per agent-step, one world × 16 robots.
VECTOR_ONE_WORLD_US = 1.5
#: Agent-steps per CPU-second of TorchRL's ``PettingZooWrapper`` over the parallel env
#: at 16 robots, as that issue measured it ...
TORCHRL_ISSUE_BASELINE = 742
#: ... and the factor ``torchrl_env`` (one world) is to reach over it.
TORCHRL_FACTOR = 20

#: Seconds from a fresh process to its first compiled episode, caches warm (the issue
#: on startup time).
STARTUP_S = 1.0

# The edit–run loop's targets, from the issue on compile times (wall seconds).
FIRST_SCALE_S = 60.0
FIRST_RUN_S = 30.0
RULE_EDIT_S = 10.0
#: The default ``stigmergy scale``, warm caches, on two cores.
DEFAULT_SCALE_S = 120.0

# Users' compiled policies: at most this many times the built-in they are compared with.
UNMARKED_OVER_REACTIVE = 1.5
ONE_HOOK_OVER_STIGMERGIC = 1.2

# Tiled fields, 1024 robots on 400×400 (the issue on large swarms).
TILES_PEAK_SHARE = 0.25  # peak memory above the process floor, share of one dense stack
TILES_SPEEDUP = 5.0  # dense step time over tiled
TILES_EPISODE_STEPS = 2000  # the episode length the targets speak of
GROWTH_EXPONENT = 1.1  # step time against robots: no faster than linear, this margin

# Targets of ``stigmergy bench`` (the issue on the simulator's speed).
WHOLE_EPISODE_SPEEDUP = 10.0  # compiled loop over the per-robot PettingZoo path
RESET_US = 300.0  # a reset of the paper's world
PETTINGZOO_OVER_TRIVIAL = 5.0  # one robot's PettingZoo step against the API floor's
PHEROMONE_OVER_COPY = 3.0  # the pheromone update against a copy of its arrays
MAGENT_SHARE = 0.5  # 64 robots, env and reactive policy, against MAgent2's battle env
DECISION_CHECK_COST = 0.05  # the compiled loop's check of every decision, share of a step


def load(root: Path, name: str) -> dict[str, Any]:
    """The stored run ``name``, checked to carry its metadata."""
    return read_run(root / RUNS / f"{name}.json")


def provenance(run: dict[str, Any]) -> str:
    """One paragraph: which command made a run, when, on what, at which commit."""
    meta = run["meta"]
    modified = ", with sources modified from it" if meta["sources_modified"] else ""
    return (
        f"*Run {meta['date_utc']} UTC: `{meta['command']}` at commit "
        f"`{meta['commit']}`{modified}; stigmergy {meta['package_version']}, "
        f"{meta['python']}, numpy {meta['numpy']}, numba {meta['numba']}; {meta['machine']}, "
        f"{meta['cpu_count']} CPUs, load average {meta['load_average']:.1f} as it began.*"
    )


# --- stigmergy bench -------------------------------------------------------------------


def bench_result(root: Path) -> tuple[dict[str, Any], BenchResult]:
    run = load(root, "bench")
    rows = [Row(**row) for row in run["results"]["rows"]]
    return run, BenchResult(rows=rows, facts=run["results"]["facts"])


def bench_table(root: Path) -> str:
    """Every row of the stored ``stigmergy bench`` run, and its fitted growth."""
    run, result = bench_result(root)
    facts = result.facts
    lines = []
    if "exponent_robots" in facts:
        lines.append(
            f"- step time grows with robots as n^{facts['exponent_robots']:.2f} "
            "(random actions on 50×50, 8 → 256 robots)"
        )
    if "exponent_cells" in facts:
        exponent = facts["exponent_cells"]
        lines.append(f"- step time grows with cells as cells^{exponent:.2f} (8 robots)")
    if "memory" in facts:
        memory = facts["memory"]
        lines.append(
            f"- peak resident size, 256 robots on 200×200: {memory['peak_mb']:.0f} MB "
            f"(pheromone arrays {memory['pheromone_mb']:.0f} MB)"
        )
    return part(provenance(run), format_table(result), "\n".join(lines))


def _row(result: BenchResult, group: str, name: str, agents: int) -> Row | None:
    return result.find(group, name, agents)


def _api_floor_target(result: BenchResult) -> list[tuple[str, str, str]]:
    """One robot's PettingZoo step against the trivial env's, if both were measured."""
    one = _row(result, "env, random actions", "50×50", 1)
    floor = _row(result, "API floor", "trivial parallel env", 1)
    if not (one and floor):
        return []
    ratio = one.us_per_step / floor.us_per_step
    return [(
        f"one robot's PettingZoo step on the paper's world ≤ {PETTINGZOO_OVER_TRIVIAL:g}× "
        "a trivial parallel env's with the same Dict observations",
        f"{times(ratio)} ({num(one.us_per_step)} against {num(floor.us_per_step)} µs)",
        at_most(ratio, PETTINGZOO_OVER_TRIVIAL),
    )]  # fmt: skip


def bench_targets(root: Path) -> str:
    """The bench's targets, judged on rows of its one stored run."""
    run, result = bench_result(root)
    found: list[tuple[str, str, str]] = []
    episode = "whole episode, reactive"
    for n in (1, 16, 128):
        slow = _row(result, f"{episode}, per-robot PettingZoo path", "paper's world", n)
        fast = _row(result, f"{episode}, compiled path", "paper's world", n)
        if slow and fast:
            ratio = slow.us_per_step / fast.us_per_step
            equal = "records equal" if "records equal" in fast.note else "records DIFFER"
            found.append((
                f"{n} reactive robot{'s' if n > 1 else ''}, whole episode of the paper's "
                "world: compiled loop "
                f"≥ {WHOLE_EPISODE_SPEEDUP:g}× faster than the per-robot PettingZoo path",
                f"{times(ratio)} ({num(fast.us_per_step)} against {num(slow.us_per_step)} µs "
                f"per step), {equal}",
                at_least(ratio, WHOLE_EPISODE_SPEEDUP) if "DIFFER" not in equal else "**failed**",
            ))  # fmt: skip
    found.extend(_api_floor_target(result))
    reset = _row(result, "reset of the paper's world, PettingZoo env", "50×50", 1)
    if reset:
        found.append((
            f"reset of the paper's world ≤ {RESET_US:g} µs",
            f"{num(reset.us_per_step)} µs (PettingZoo env)",
            at_most(reset.us_per_step, RESET_US),
        ))  # fmt: skip
    for n, side in ((64, 200), (256, 200)):
        label = f"{n} × {side}×{side}"
        update = _row(result, "pheromone update, compiled kernel", label, n)
        copy = _row(result, "copy of the same arrays", label, n)
        if update and copy:
            ratio = update.us_per_step / copy.us_per_step
            found.append((
                f"pheromone update of {label} ≤ {PHEROMONE_OVER_COPY:g}× a copy of its arrays",
                f"{times(ratio)} ({num(update.us_per_step)} against {num(copy.us_per_step)} µs)",
                at_most(ratio, PHEROMONE_OVER_COPY),
            ))  # fmt: skip
    for team in ("reactive", "stigmergic"):
        cost = result.facts.get(f"decision_check_cost_{team}")
        if cost is not None:
            found.append((
                f"the compiled loop's check of every decision, 64 {team} robots on 50×50: "
                f"≤ {DECISION_CHECK_COST:.0%} of a step",
                f"{cost:+.1%}", at_most(cost, DECISION_CHECK_COST),
            ))  # fmt: skip
    if "exponent_robots" in result.facts:
        exponent = result.facts["exponent_robots"]
        found.append((
            f"step time against robots, 8 → 256 on 50×50: exponent ≤ {GROWTH_EXPONENT:g}",
            f"{exponent:.2f}", at_most(exponent, GROWTH_EXPONENT),
        ))  # fmt: skip
    if "memory" in result.facts:
        memory = result.facts["memory"]
        budget = 2 * memory["pheromone_mb"] + 150
        found.append((
            "peak resident size, 256 robots on 200×200 ≤ twice the pheromone arrays + 150 MB",
            f"{memory['peak_mb']:.0f} MB against {budget:.0f} MB",
            at_most(memory["peak_mb"], budget),
        ))  # fmt: skip
    ours = _row(result, "env + reactive policy, compiled path", "50×50", 64)
    battle = _row(result, "MAgent2 battle", "30×30", 60)
    target = (
        f"64 robots on 50×50, env and reactive policy: ≤ {MAGENT_SHARE:g}× the µs per "
        "agent-step of MAgent2's battle env alone at 60 agents"
    )
    if ours and battle:
        share = (ours.us_per_step / ours.agents) / (battle.us_per_step / battle.agents)
        found.append((target, times(share), at_most(share, MAGENT_SHARE)))
    else:
        found.append((target, "not measured: MAgent2 was not installed for this run", "unknown"))
    return part(provenance(run), "Each ratio is between two rows of that one run.", targets(found))


# --- the vector env against Jumanji and VMAS --------------------------------------------


def vector_env(root: Path) -> str:
    """µs per agent-step of the vector env, batched envs and the rivals, and the targets."""
    run = load(root, "vector_env")
    results = run["results"]
    grid = results["us_per_agent_step"]
    labels = list(grid)
    names = list(dict.fromkeys(name for cells in grid.values() for name in cells))
    rows = [
        [name] + [num(grid[label][name]) if name in grid[label] else "—" for label in labels]
        for name in names
    ]
    world = results["world"]
    versions = ", ".join(f"{k} {v}" for k, v in results["rivals_versions"].items() if v)
    setup = (
        f"Worlds of {world['width']}×{world['height']} cells, obstacles "
        f"{world['n_obstacles']}, random actions, the best of {results['repeats']} timings of "
        f"{results['steps']} steps; µs per agent-step (worlds × agents), lower is faster."
        + (f" Rivals: {versions}." if versions else " The rivals were not run.")
    )
    checks = []
    ours = "vector_env"
    jumanji = "Jumanji LevelBasedForaging, jit+vmap+scan"
    for label, target in (("64 × 16", VECTOR_MANY_WORLDS_US), ("1 × 16", VECTOR_ONE_WORLD_US)):
        if label not in grid:
            continue
        us = grid[label][ours]
        beside = []
        if "batched_env, loop over worlds" in grid[label]:
            loop = grid[label]["batched_env, loop over worlds"]
            beside.append(f"{times(loop / us)} faster than the batched envs' loop")
        if jumanji in grid[label]:
            ratio = grid[label][jumanji] / us
            beside.append(
                f"{times(ratio)} faster than Jumanji" if ratio >= 1
                else f"{times(1 / ratio)} slower than Jumanji"
            )  # fmt: skip
        measured = f"{num(us)} µs" + (f" ({'; '.join(beside)})" if beside else "")
        checks.append((f"{label}: ≤ {target:g} µs per agent-step", measured, at_most(us, target)))
    verdicts = targets(checks) if checks else (
        "This run measured neither configuration the targets are set for (one world and "
        "sixty-four worlds, each of sixteen robots)."
    )  # fmt: skip
    return part(
        provenance(run), setup, table(["env", *labels], rows, "l" + "r" * len(labels)), verdicts
    )


def vector_parts(root: Path) -> str:
    """µs per world-step of each part of a world's step inside the vector env."""
    run = load(root, "vector_parts")
    results = run["results"]
    parts = results["us_per_world_step"]
    whole = parts["step and observation"]
    rows = [[name, num(us), f"{us / whole:.0%}"] for name, us in parts.items()]
    setup = (
        f"{results['worlds']} worlds × {results['robots']} robots of "
        f"{results['world']['width']}×{results['world']['height']} cells, one thread, "
        f"random actions, the best of {results['repeats']} runs of {results['steps']} steps "
        f"after {results['warm']}; CPU µs per world-step, and the share of the whole."
    )
    return part(
        provenance(run), setup,
        table(["part", "µs per world-step", "of the whole"], rows, "lrr"),
    )  # fmt: skip


def torchrl(root: Path) -> str:
    """Agent-steps per CPU-second on the TorchRL paths, and the target against the issue's
    measurement of TorchRL's PettingZoo wrapper."""
    run = load(root, "vector_env")
    rates = run["results"]["torchrl_agent_steps_per_cpu_s"]
    robots = run["results"]["torchrl_robots"]
    rows = [[name, f"{rate:,.0f}"] for name, rate in rates.items()]
    one = rates["torchrl_env, 1 world(s)"]
    wrapper = rates["PettingZooWrapper(parallel_env), 1 world"]
    needed = TORCHRL_FACTOR * TORCHRL_ISSUE_BASELINE
    return part(
        f"Same run ({run['meta']['date_utc']} UTC), {robots} robots, agent-steps per "
        "CPU-second (higher is faster):",
        table(["path", "agent-steps per CPU-s"], rows, "lr"),
        targets([(
            f"`torchrl_env`, one world: ≥ {TORCHRL_FACTOR}× the {TORCHRL_ISSUE_BASELINE} "
            f"agent-steps per CPU-second the issue measured for the wrapper ({needed:,})",
            f"{one:,.0f}: {times(one / TORCHRL_ISSUE_BASELINE)} the issue's figure, "
            f"{times(one / wrapper)} the wrapper in this run",
            at_least(one, needed),
        )]),
    )  # fmt: skip


# --- startup, compile times, the default scale ------------------------------------------


def startup(root: Path) -> str:
    run = load(root, "startup")
    runs = run["results"]["runs"]
    rows = [
        [str(k), f"{r['import_stigmergy_s']:.2f}", f"{r['import_experiments_s']:.2f}",
         f"{r['first_episode_s']:.2f}", f"{r['total_s']:.2f}", r["path"]]
        for k, r in enumerate(runs, 1)
    ]  # fmt: skip
    totals = [r["total_s"] for r in runs]
    median = statistics.median(totals)
    under = sum(t <= STARTUP_S for t in totals)
    return part(
        provenance(run),
        f"Fresh processes after one untimed one, each running {run['results']['episode']} "
        "(wall seconds):",
        table(
            ["process", "import stigmergy", "import experiments", "first episode", "in all",
             "path"], rows, "rrrrrl",
        ),  # fmt: skip
        targets([(
            f"a fresh process to its first compiled episode, caches warm: ≤ {STARTUP_S:g} s",
            f"median {median:.2f} s, best {min(totals):.2f} s; {under} of {len(totals)} "
            "processes within it",
            at_most(median, STARTUP_S),
        )]),
    )  # fmt: skip


def _compile_rows(root: Path) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    run = load(root, "compile_times")
    return run, {row["key"]: row for row in run["results"]["rows"]}


def compile_times(root: Path) -> str:
    run, rows = _compile_rows(root)
    shown = [
        [r["command"], f"{r['wall_s']:.1f}", f"{r['cpu_s']:.1f}", str(r["cache_files_added"])]
        for r in rows.values()
    ]
    checks = []
    if "scale_cold" in rows:
        wall = rows["scale_cold"]["wall_s"]
        checks.append((f"first `stigmergy scale`, cold: ≤ {FIRST_SCALE_S:g} s",
                       f"{wall:.1f} s", at_most(wall, FIRST_SCALE_S)))  # fmt: skip
    if "run_cold" in rows:
        wall = rows["run_cold"]["wall_s"]
        checks.append((f"first `stigmergy run` of one policy, cold: ≤ {FIRST_RUN_S:g} s",
                       f"{wall:.1f} s", at_most(wall, FIRST_RUN_S)))  # fmt: skip
    if "rule_edited" in rows and "stigmergic_warm" in rows:
        wall = rows["rule_edited"]["wall_s"]
        extra = wall - rows["stigmergic_warm"]["wall_s"]
        checks.append((
            f"a run after editing one built-in rule: ≤ {RULE_EDIT_S:g} s",
            f"{wall:.1f} s ({extra:.1f} s above the warm run; "
            f"{rows['rule_edited']['cache_files_added']} files compiled)",
            at_most(wall, RULE_EDIT_S),
        ))  # fmt: skip
    if "plot_edited" in rows:
        added = rows["plot_edited"]["cache_files_added"]
        checks.append(("a run after editing a plot compiles nothing",
                       f"{added} files compiled ({rows['plot_edited']['wall_s']:.1f} s)",
                       "met" if added == 0 else "**missed**"))  # fmt: skip
    wall = sum(r["wall_s"] for r in rows.values())
    cpu = sum(r["cpu_s"] for r in rows.values())
    waited = (
        f"Over the whole run the commands took {times(wall / cpu)} as long in wall time as "
        "they used CPU time: they waited for cores that other work held, so the wall "
        "times, and the verdicts on them, are those of a busy machine."
        if wall > 1.2 * cpu else ""
    )  # fmt: skip
    return part(
        provenance(run),
        "Each command in a process of its own, in a copy of the packages with caches of "
        "its own: wall seconds, CPU seconds of its processes, and the files it added to the "
        "caches (none: nothing was compiled).",
        table(["command", "wall s", "CPU s", "cache files added"], shown, "lrrr"),
        waited,
        targets(checks),
    )


def scale_time(root: Path) -> str:
    run, rows = _compile_rows(root)
    again = rows["scale_again"]
    return part(
        f"From the run of the edit–run loop above ({run['meta']['date_utc']} UTC, "
        f"{run['meta']['cpu_count']} CPUs, load average {run['meta']['load_average']:.1f} as "
        f"it began): the default `stigmergy scale` with its caches warm took "
        f"{again['wall_s']:.1f} s wall and {again['cpu_s']:.1f} CPU-s, compiling "
        f"{again['cache_files_added']} files (the first time, with cold caches: "
        f"{rows['scale_cold']['wall_s']:.1f} s wall, {rows['scale_cold']['cpu_s']:.1f} CPU-s).",
        targets([(
            f"the default `stigmergy scale`, warm, on two cores: ≤ {DEFAULT_SCALE_S:g} s",
            f"{again['wall_s']:.1f} s", at_most(again["wall_s"], DEFAULT_SCALE_S),
        )]),
    )  # fmt: skip


def quickstart_scale(root: Path) -> str:
    """The quick start's main job as a user sees it: the whole command, warm and cold."""
    run, rows = _compile_rows(root)
    meta = run["meta"]
    return (
        f"As a user sees it, the whole command took {rows['scale_again']['wall_s']:.0f} s with "
        f"its caches warm and {rows['scale_cold']['wall_s']:.0f} s with them empty, as on a "
        "fresh clone, whose first run also compiles the robots' team steps and the world's "
        f"episode loop (installing aside; `{meta['command']}`, {meta['date_utc']} UTC, "
        f"{meta['cpu_count']} CPUs, load average {meta['load_average']:.1f} as it began). The "
        "time the command prints at its end is the episodes' own, shorter."
    )


def quickstart_tests(root: Path) -> str:
    """The README's test command: how many tests, how long (once measured)."""
    if not (root / RUNS / "test_suite.json").is_file():
        return "Its size and duration are not measured yet (`python benchmarks/test_suite.py`)."
    run = load(root, "test_suite")
    meta, results = run["meta"], run["results"]
    counts = results["counts"]
    others = ", ".join(f"{n} {outcome}" for outcome, n in counts.items() if outcome != "passed")
    return (
        f"The suite is {sum(counts.values())} tests: {counts.get('passed', 0)} passed"
        + (f", {others}" if others else "")
        + f" in {results['wall_s'] / 60:.1f} minutes on {meta['cpu_count']} CPUs (load average "
        f"{meta['load_average']:.1f} as it began; `{meta['command']}`, {meta['date_utc']} UTC, "
        f"commit `{meta['commit']}`)."
    )


# --- users' policies, tiled fields --------------------------------------------------------


def user_policies(root: Path) -> str:
    run = load(root, "user_policies")
    results = run["results"]
    us = {row["policy"]: row["us_per_robot_step"] for row in results["rows"]}
    shown = []
    for row in results["rows"]:
        base = row["against"]
        ratio = "" if base == row["policy"] else f"{row['us_per_robot_step'] / us[base]:.2f}"
        shown.append([row["policy"], f"{row['us_per_robot_step']:.3f}",
                      "" if not ratio else base, ratio])  # fmt: skip
    checks = []
    for name, base, limit in (
        ("wanderer, no marks (docs/extending.md)", "reactive", UNMARKED_OVER_REACTIVE),
        ("stigmergic, one hook replaced", "stigmergic", ONE_HOOK_OVER_STIGMERGIC),
    ):
        if name in us and base in us:
            ratio = us[name] / us[base]
            checks.append((f"{name}: ≤ {limit:g}× {base}", times(ratio), at_most(ratio, limit)))
    return part(
        provenance(run),
        f"Whole compiled episodes of {results['robots']} robots on the paper's world, "
        f"{results['seeds']} seeds, the best of {results['repeats']} rounds; CPU µs per "
        "robot-step.",
        table(["policy", "µs per robot-step", "against", "ratio"], shown, "lrlr"),
        targets(checks),
    )


def swarm_tiles(root: Path) -> str:
    run = load(root, "swarm_tiles")
    r = run["results"]
    tiled, dense, stack = r["tiled"], r["dense"], r["stack_mb"]
    above = tiled["peak_mb"] - tiled["floor_mb"]
    rows = [
        ["step, steady state (ms)", num(r["tiled_us"] / 1e3), num(r["dense_us"] / 1e3)],
        ["steps run", str(r["steps"]), str(len(dense["times"]))],
        ["peak resident size, whole process (MB)", f"{tiled['peak_mb']:.0f}",
         f"{dense['peak_mb']:.0f}"],
        ["peak above the process floor (MB)", f"{above:.0f}",
         f"{dense['peak_mb'] - dense['floor_mb']:.0f}"],
        ["store at the end (MB)", f"{tiled['store_mb']:.0f}", f"{dense['store_mb']:.0f}"],
        ["open tiles at the end", f"{tiled['open_tiles']:,}", "—"],
    ]  # fmt: skip
    speedup = r["dense_us"] / r["tiled_us"]
    share = above / stack
    checks = [
        (f"peak above the floor ≤ {TILES_PEAK_SHARE:.0%} of one dense stack ({num(stack)} MB)",
         f"{share:.0%}", at_most(share, TILES_PEAK_SHARE)),
        (f"step ≥ {TILES_SPEEDUP:g}× faster than dense", times(speedup),
         at_least(speedup, TILES_SPEEDUP)),
    ]  # fmt: skip
    scaling = ""
    if "scaling" in r:
        steady = {int(k): v for k, v in r["scaling"].items()}
        scaling = table(
            ["robots", *map(str, steady)], [["tiled ms per step"] + [num(v / 1e3) for v in
                                                                     steady.values()]],
            "l" + "r" * len(steady),
        )  # fmt: skip
        sizes = list(steady)
        checks.append((
            f"tiled step time against robots, {sizes[0]} → {sizes[-1]}: exponent ≤ "
            f"{GROWTH_EXPONENT:g}", f"{r['exponent']:.2f}", at_most(r["exponent"], GROWTH_EXPONENT),
        ))  # fmt: skip
    shorter = (
        f" The targets speak of a {TILES_EPISODE_STEPS}-step episode; to keep the run short "
        f"this one's tiled episode has {r['steps']} steps."
        if r["steps"] < TILES_EPISODE_STEPS else ""
    )  # fmt: skip
    samples = tiled["times"]
    settled = len(samples) >= 2 and abs(samples[-1] / samples[-2] - 1) <= 0.05
    growth = (
        f"The tiled step's CPU ms, averaged over each of {len(samples)} equal spans of its "
        "episode: " + ", ".join(num(t / 1e3) for t in samples) + (
            " — within 5 % over the last two spans: the trails had stopped growing."
            if settled else " — still changing at the end: the trails had not settled."
        )
    )  # fmt: skip
    return part(
        provenance(run),
        f"{r['robots']} robots on {r['side']}×{r['side']}; each storage in a fresh process; "
        f"CPU time per step.{shorter}",
        table(["figure", "tiled", "dense"], rows, "lrr"),
        growth,
        "The tiled step time at other team sizes, same arena and steps:" if scaling else "",
        scaling,
        targets(checks),
    )


def compiled_stigmergic(root: Path) -> str:
    """Whole stigmergic episodes on both paths, per robot-step, and the speed-up."""
    run = load(root, "compiled_stigmergic")
    results = run["results"]
    rows = []
    for r in results["rows"]:
        robot_steps = r["steps"] * r["robots"]
        slow, fast = r["per_robot_s"] / robot_steps * 1e6, r["compiled_s"] / robot_steps * 1e6
        rows.append([
            r["layout"], str(r["robots"]), str(r["steps"]), num(slow), num(fast),
            times(slow / fast), "equal" if r["records_equal"] else "**differ**",
        ])  # fmt: skip
    speedups = [r["per_robot_s"] / r["compiled_s"] for r in results["rows"]]
    header = ["layout", "robots", "steps", "per-robot path", "compiled loop", "speed-up", "records"]
    return part(
        provenance(run),
        f"`{results['policy']}` on the {results['world']}, seed {results['seed']}: one "
        "episode on each path per row, wall µs per robot-step.",
        table(header, rows, "lrrrrrl"),
        f"The compiled loop ran {times(min(speedups))} to {times(max(speedups))} faster.",
    )


GENERATORS: dict[str, Generator] = {
    "bench-table": bench_table,
    "bench-targets": bench_targets,
    "vector-env": vector_env,
    "vector-parts": vector_parts,
    "torchrl": torchrl,
    "startup": startup,
    "compile-times": compile_times,
    "scale-time": scale_time,
    "quickstart-scale": quickstart_scale,
    "quickstart-tests": quickstart_tests,
    "user-policies": user_policies,
    "swarm-tiles": swarm_tiles,
    "compiled-stigmergic": compiled_stigmergic,
}

#: The stored runs each part is written from.
RUNS_OF: dict[str, tuple[str, ...]] = {
    "bench-table": ("bench",),
    "bench-targets": ("bench",),
    "vector-env": ("vector_env",),
    "vector-parts": ("vector_parts",),
    "torchrl": ("vector_env",),
    "startup": ("startup",),
    "quickstart-scale": ("compile_times",),
    "quickstart-tests": ("test_suite",),
    "compile-times": ("compile_times",),
    "scale-time": ("compile_times",),
    "user-policies": ("user_policies",),
    "swarm-tiles": ("swarm_tiles",),
    "compiled-stigmergic": ("compiled_stigmergic",),
}
