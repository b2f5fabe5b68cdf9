"""Speed of the simulator, measured side by side in one process run.

Every figure of a table comes from the same run, so ratios between them hold even
on a shared, noisy machine. :func:`run_bench` returns the rows; the ``bench``
command prints them and, with ``--out``, stores the run that ``BENCHMARKS.md`` is
generated from.
"""

from __future__ import annotations

import json
import math
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

import stigmergy
from stigmergy import kernels
from stigmergy.config import ForagingConfig
from stigmergy.constants import Motion
from stigmergy.pheromone import PheromonePhysics, step_reference
from stigmergy.tiles import TILE, choose_storage
from stigmergy.world import DOUBLE_BUFFER_BYTES, Streams, World


@dataclass(frozen=True)
class Row:
    """One measurement: what was timed and its cost."""

    group: str
    name: str
    agents: int
    us_per_step: float
    note: str = ""

    @property
    def agent_steps_per_s(self) -> float:
        return self.agents / self.us_per_step * 1e6 if self.us_per_step else math.inf


@dataclass
class BenchResult:
    rows: list[Row] = field(default_factory=list)
    facts: dict[str, Any] = field(default_factory=dict)

    def find(self, group: str, name: str, agents: int | None = None) -> Row | None:
        for row in self.rows:
            if row.group == group and row.name == name and (agents is None or row.agents == agents):
                return row
        return None


def _time_steps(step: Callable[[], Any], steps: int, repeats: int = 5) -> float:
    """Best-of-``repeats`` microseconds per call of ``step``."""
    step()
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            step()
        best = min(best, (time.perf_counter() - start) / steps)
    return best * 1e6


class TrivialParallelEnv(ParallelEnv):
    """The PettingZoo parallel API with no world behind it: the floor of the API.

    It keeps the same contract as the foraging env — a Dict observation with the
    same keys and shapes per agent, in fresh arrays, a step counter, truncation and
    per-agent infos — and does nothing else.
    """

    metadata = {"name": "trivial_v0", "render_modes": []}

    def __init__(self, n_agents: int, max_cycles: int = 10**9) -> None:
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        template = stigmergy.parallel_env(n_robots=max(n_agents, 1))
        self._obs_space = template.observation_space("robot_0")
        self._act_space = template.action_space("robot_0")
        self._zeros = {
            key: np.zeros((n_agents, *space.shape), dtype=space.dtype)
            for key, space in self._obs_space.items()
        }
        self.max_cycles = max_cycles

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    def _observe(self) -> dict:
        batch = {key: value.copy() for key, value in self._zeros.items()}
        return {
            a: {key: value[i] for key, value in batch.items()}
            for i, a in enumerate(self.possible_agents)
        }

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.agents = list(self.possible_agents)
        self.steps = 0
        return self._observe(), {a: {"step": 0} for a in self.agents}

    def step(self, actions: dict):
        agents = self.agents
        self.steps += 1
        truncated = self.steps >= self.max_cycles
        if truncated:
            self.agents = []
        return (
            self._observe(),
            dict.fromkeys(agents, 0.0),
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, truncated),
            {a: {"step": self.steps} for a in agents},
        )


def _env_stepper(env: ParallelEnv, seed: int = 0) -> Callable[[], None]:
    """A closure stepping ``env`` with pre-drawn random actions, resetting when done."""
    env.reset(seed=seed)
    n_actions = env.action_space(env.possible_agents[0]).n
    table = np.random.default_rng(seed).integers(n_actions, size=(512, len(env.possible_agents)))
    counter = [0]

    def step() -> None:
        if not env.agents:
            env.reset()
        row = table[counter[0] % len(table)].tolist()
        counter[0] += 1
        env.step(dict(zip(env.agents, row[: len(env.agents)], strict=False)))

    return step


def world_params(robots: int, side: int) -> dict[str, Any]:
    """The paper's world scaled to a ``side × side`` arena (obstacles and resources kept)."""
    return {"n_robots": robots, "width": side, "height": side, "max_cycles": 10**9}


def bench_random(result: BenchResult, robots: list[int], sides: list[int], steps: int) -> None:
    for side in sides:
        for n in robots:
            env = stigmergy.parallel_env(**world_params(n, side))
            us = _time_steps(_env_stepper(env), max(steps // max(n // 8, 1), 20))
            result.rows.append(Row("env, random actions", f"{side}×{side}", n, us))


def bench_flat(result: BenchResult, robots: list[int], steps: int) -> None:
    """The same worlds with the flat observation form RL libraries use."""
    for n in robots:
        env = stigmergy.parallel_env(observation_form="flat", **world_params(n, 50))
        us = _time_steps(_env_stepper(env), max(steps // max(n // 8, 1), 20))
        result.rows.append(Row("env, random actions, flat observations", "50×50", n, us))


def bench_floor(result: BenchResult, robots: list[int], steps: int) -> None:
    for n in robots:
        env = TrivialParallelEnv(n)
        result.rows.append(
            Row(
                "API floor",
                "trivial parallel env",
                n,
                _time_steps(_env_stepper_trivial(env), steps),
            )
        )


def _env_stepper_trivial(env: TrivialParallelEnv) -> Callable[[], None]:
    env.reset()
    actions = dict.fromkeys(env.possible_agents, 0)
    return lambda: env.step(actions)


def bench_policies(result: BenchResult, robots: list[int], sides: list[int], steps: int) -> None:
    """Env step plus every robot's decision, and the decision alone."""
    import agents

    for name in ("reactive", "stigmergic"):
        if name not in agents.BUILTINS:
            continue
        for side in sides:
            for n in robots:
                total, decide = _time_policy_steps(agents, name, n, side, steps)
                label = f"{side}×{side}"
                result.rows.append(Row(f"env + {name} policy", label, n, total))
                result.rows.append(
                    Row(
                        f"{name} decision alone",
                        label,
                        n,
                        decide,
                        note=f"{decide / n:.2f} µs per robot-step",
                    )
                )


def _time_policy_steps(agents, name: str, n: int, side: int, steps: int) -> tuple[float, float]:
    """µs per step of env + policies, and of the policies' decisions alone."""
    env = stigmergy.parallel_env(**world_params(n, side))
    team = agents.make_team(name, env.possible_agents)
    observations, infos = env.reset(seed=0)
    for i, (robot, policy) in enumerate(team.items()):
        policy.reset(
            robot,
            env.observation_space(robot),
            env.action_space(robot),
            np.random.default_rng(i),
            env.knowledge,
        )
    act_time = [0.0]
    state = {"obs": observations}

    def step() -> None:
        if not env.agents:
            state["obs"], _ = env.reset()
        start = time.perf_counter()
        actions = {r: team[r].act(state["obs"][r]) for r in env.agents}
        act_time[0] += time.perf_counter() - start
        state["obs"] = env.step(actions)[0]

    for _ in range(100):  # leave the start-up phase (goal finding) behind
        step()
    act_time[0] = 0.0
    count = max(steps // max(n // 8, 1), 20)
    start = time.perf_counter()
    for _ in range(count):
        step()
    return (time.perf_counter() - start) / count * 1e6, act_time[0] / count * 1e6


def _batched_stepper(env: stigmergy.BatchedForagingEnv, seed: int = 0) -> Callable[[], None]:
    """A closure stepping the batched ``env`` with pre-drawn random actions."""
    env.reset(seed=seed)
    table = np.random.default_rng(seed).integers(env.n_actions, size=(512, env.n_robots))
    counter = [0]

    def step() -> None:
        if env.episode_over:
            env.reset()
        env.step(table[counter[0] % len(table)])
        counter[0] += 1

    return step


def _time_side_by_side(
    steppers: list[Callable[[], Any]], steps: int, rounds: int = 5
) -> list[float]:
    """Best-of-``rounds`` µs per call of each stepper, timed in turns within each round, so
    that a burst of load on a shared machine falls on all of them alike."""
    best = [math.inf] * len(steppers)
    for stepper in steppers:
        stepper()
    for _ in range(rounds):
        for i, stepper in enumerate(steppers):
            best[i] = min(best[i], _time_steps(stepper, steps, repeats=1))
    return best


def bench_batched(result: BenchResult, robots: list[int], steps: int) -> None:
    """The batched env's step beside the PettingZoo env's, same worlds, same actions."""
    for n in robots:
        batched, per_robot = _time_side_by_side(
            [
                _batched_stepper(stigmergy.batched_env(**world_params(n, 50))),
                _env_stepper(stigmergy.parallel_env(**world_params(n, 50))),
            ],
            max(steps // max(n // 8, 1), 20),
        )
        result.rows.append(
            Row(
                "batched env, random actions",
                "50×50",
                n,
                batched,
                note=f"{batched / n:.2f} µs per robot-step; the PettingZoo env takes "
                f"{per_robot / batched:.2f}× as long",
            )
        )
        result.rows.append(
            Row(
                "PettingZoo env, same actions",
                "50×50",
                n,
                per_robot,
                note=f"{per_robot / n:.2f} µs per robot-step",
            )
        )


def _resetter(env: Any) -> Callable[[], Any]:
    """A closure resetting ``env`` with a new seed at every call."""
    seeds = iter(range(2**62))
    return lambda: env.reset(seed=next(seeds))


def bench_reset(result: BenchResult, resets: int) -> None:
    """Reset of the paper's world (default config, one robot), each with a new seed,
    beside one step of the same env in the same run."""
    batched, per_robot = stigmergy.batched_env(), stigmergy.parallel_env()
    reset_batched, reset_per_robot, one_step = _time_side_by_side(
        [_resetter(batched), _resetter(per_robot), _env_stepper(stigmergy.parallel_env())],
        resets,
    )
    for name, us in (("batched env", reset_batched), ("PettingZoo env", reset_per_robot)):
        result.rows.append(
            Row(
                f"reset of the paper's world, {name}",
                "50×50",
                1,
                us,
                note=f"µs per reset: {us / one_step:.1f} one-robot PettingZoo steps "
                f"of {one_step:.1f} µs",
            )
        )


def bench_pheromone(result: BenchResult, cases: list[tuple[int, int]], steps: int) -> None:
    """The pheromone update against copying the same arrays, and its agreement with scipy.

    ``compiled kernel`` is what the env runs; ``numpy slices`` is the vectorised numpy
    version; ``scipy reference`` the convolution that defines the physics.
    """
    rng = np.random.default_rng(0)
    for n, side in cases:
        # As many steps as 8 fields of 50×50 would take, at least five.
        scaled = max(5, steps * 8 * 52**2 // (n * (side + 2) ** 2))
        result.rows.extend(_pheromone_case(rng, n, side, scaled))


def _pheromone_case(rng: np.random.Generator, n: int, side: int, steps: int) -> list[Row]:
    solid = np.zeros((side + 2, side + 2), dtype=bool)
    solid[[0, -1], :] = solid[:, [0, -1]] = True
    solid[side // 3 : side // 3 + 4, side // 3 : side // 3 + 4] = True  # an obstacle
    fields = (rng.random((n, side + 2, side + 2)) * ~solid).astype(np.float32)
    physics = PheromonePhysics(solid, 0.05, 0.01, 1e-4)
    expected = step_reference(fields, solid, 0.05, 0.01, 1e-4)
    pos = np.argwhere(~solid)[:n]
    levels = np.zeros(n, dtype=np.int64)
    no_total = np.zeros((1, 1))
    live = np.ones(n, dtype=bool)

    # As the env runs it: double-buffered (one stack into the other, then swap them)
    # up to DOUBLE_BUFFER_BYTES, in place beyond.
    double = fields.nbytes <= DOUBLE_BUFFER_BYTES
    buffers = [fields.copy(), np.zeros_like(fields) if double else np.zeros((0, 0, 0), np.float32)]

    def compiled() -> None:
        kernels.deposit_and_diffuse(
            buffers[0], buffers[1], live, pos, levels, np.float32(1.0), physics.keep,
            physics.share, physics.flush_below, no_total,
        )  # fmt: skip
        if double:
            buffers.reverse()

    in_place = fields.copy()
    label = f"{n} × {side}×{side}"
    target = np.empty_like(fields)
    copy = _time_steps(lambda: np.copyto(target, fields), steps)
    rows = []
    compiled()  # buffers[0] now holds one step from ``fields``
    # Every robot deposits in the timed steps: over that many steps its field would
    # evaporate to zero, and the kernel skips fields that are zero.
    levels.fill(1)
    numpy_once = fields.copy()
    physics.step(numpy_once)
    for name, result, update in (
        ("compiled kernel", buffers[0], compiled),
        ("numpy slices", numpy_once, lambda: physics.step(in_place)),
    ):
        error = float(np.abs(result - expected).max() / np.abs(expected).max())
        us = _time_steps(update, steps)
        note = f"{us / copy:.1f}× copy; max rel. error vs scipy {error:.1e}"
        if name == "compiled kernel":
            note += "; double-buffered" if double else "; in place"
        rows.append(Row(f"pheromone update, {name}", label, n, us, note=note))
    rows.append(Row("copy of the same arrays", label, n, copy))
    scipy_us = _time_steps(
        lambda: step_reference(fields, solid, 0.05, 0.01, 1e-4), max(steps // 10, 3), 1
    )
    rows.append(Row("pheromone update, scipy reference", label, n, scipy_us))
    return rows


class StraightMover:
    """A vectorised stand-in for a team of stigmergic robots: straight runs, a turn
    when the laser sees something adjacent or by chance (5 % a step), and the stigmergic
    deposit levels — level 1 per cell entered, the top level for a quarter of the
    team (robots carrying to the goal), nothing while turning. Its trails are as long
    as evaporation lets them be, the most a trail covers.

    Args:
        n_robots: Robots it moves.
        top_level: The highest deposit level (``n_deposit_levels − 1``).
        seed: Seed of its random turns.
    """

    def __init__(self, n_robots: int, top_level: int, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        self.trail = np.where(np.arange(n_robots) % 4 == 0, top_level, min(1, top_level))

    def act(self, laser: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n,) motions and (n,) deposit levels from the (n, 1) laser readings."""
        n = len(laser)
        turn = (laser[:, 0] == 0) | (self.rng.random(n) < 0.05)
        sideways = np.where(self.rng.random(n) < 0.5, Motion.TURN_LEFT, Motion.TURN_RIGHT)
        motion = np.where(turn, sideways, Motion.FORWARD).astype(np.int64)
        return motion, np.where(turn, 0, self.trail).astype(np.int64)


def swarm_world(robots: int, side: int, storage: str, seed: int = 0) -> World:
    """The paper's world scaled to ``side × side`` with ``robots``, fields in ``storage``."""
    config = ForagingConfig(**world_params(robots, side), pheromone_storage=storage)
    return World(config, Streams.from_seed_sequence(np.random.SeedSequence(seed)))


def swarm_step_times(world: World, steps: int, report_every: int = 0) -> list[float]:
    """CPU µs of each step (world step and every robot's sensors) of ``world`` moved by a
    :class:`StraightMover`; with ``report_every``, the times averaged per that many steps.
    CPU time, not wall time: the figures of a shared machine then hold."""
    mover = StraightMover(world.state.n_robots, world.config.n_deposit_levels - 1)
    laser = world.observe()["laser"]
    times = []
    for _ in range(steps):
        started = time.process_time()
        world.step(*mover.act(laser))
        laser = world.observe()["laser"]
        times.append((time.process_time() - started) * 1e6)
    if report_every:
        times = [float(np.mean(times[i : i + report_every])) for i in range(0, steps, report_every)]
    return times


def bench_tiles(result: BenchResult, cases: list[tuple[int, int]], steps: int) -> None:
    """Step time of worlds whose fields are dense and tiled, side by side, after
    ``steps`` steps of a :class:`StraightMover` (trails grown), and the storage
    ``"auto"`` picks. Tiled cost follows the trails; dense, robots × cells."""
    for robots, side in cases:
        label = f"{side}×{side}"
        worlds = {storage: swarm_world(robots, side, storage) for storage in ("dense", "tiled")}
        figures = {}
        for storage, world in worlds.items():
            swarm_step_times(world, steps)
            figures[storage] = float(np.median(swarm_step_times(world, max(steps // 10, 5))))
        tiles = worlds["tiled"].state.pheromone
        cover = tiles.open_tiles * TILE * TILE / (robots * tiles.shape[1] * tiles.shape[2])
        auto = choose_storage(worlds["dense"].config.replace(pheromone_storage="auto"))
        for storage, us in figures.items():
            note = (
                f"{figures['dense'] / us:.1f}× dense; trails cover {cover:.1%}; auto: {auto}"
                if storage == "tiled"
                else f"{4 * robots * tiles.shape[1] * tiles.shape[2] / 2**20:.1f} MB stack"
            )
            group = f"stand-in swarm step, {storage} fields"
            result.rows.append(Row(group, label, robots, us, note))


def bench_others(result: BenchResult, steps: int) -> None:
    """PettingZoo's pursuit and MAgent2 at matching agent counts, when installed."""
    try:
        from pettingzoo.sisl import pursuit_v6 as pursuit
    except ImportError:  # an older PettingZoo, or one without the SISL environments
        pursuit = None
    if pursuit is not None:
        for n, side in ((8, 16), (64, 50)):
            env = pursuit.parallel_env(
                n_pursuers=n, n_evaders=max(n // 2, 2), x_size=side, y_size=side, max_cycles=10**9
            )
            us = _time_steps(_env_stepper(env), max(steps // 10, 20), 2)
            result.rows.append(Row("PettingZoo pursuit", f"{side}×{side}", n, us))
    try:
        from magent2.environments import battle_v4
    except Exception:
        return
    for map_size in (20, 30, 45):  # 24, 60 and 162 agents
        env = battle_v4.parallel_env(map_size=map_size, max_cycles=10**9)
        env.reset(seed=0)
        n = len(env.possible_agents)
        us = _time_steps(_env_stepper(env), max(steps // 4, 20), 2)
        result.rows.append(Row("MAgent2 battle", f"{map_size}×{map_size}", n, us))


def _fastest_path_episode(world: dict[str, Any], team: Any, seed: int, repeats: int) -> tuple:
    """The best of ``repeats`` runs of an episode on the compiled loop (the batched path
    when the team has no compiled step), the record, and the path's name."""
    from experiments.episodes.episode import simulate

    for path in ("compiled", "batched"):
        try:
            simulate(dict(world, max_cycles=5), team, seed, path=path)  # compile, warm caches
        except ValueError:
            continue
        runs = [simulate(world, team, seed, path=path)[0] for _ in range(repeats)]
        return min(r.wall_time_s for r in runs), runs[0], path
    raise ValueError(f"team {team!r} has no batched form")


def bench_whole_episodes(
    result: BenchResult, robots: list[int], repeats: int = 3, **world_params: Any
) -> None:
    """Whole episodes of ``reactive`` on the paper's world (or with ``world_params``): the
    per-robot PettingZoo path with the Python policy against the compiled loop, same seed,
    records compared."""
    from experiments.episodes.episode import simulate

    for n in robots:
        world = {**world_params, "n_robots": n}
        reference, env = simulate(world, "reactive", 0, path="per_robot")
        env.close()
        seconds, record, path = _fastest_path_episode(world, "reactive", 0, repeats)
        steps, speedup = record.steps, reference.wall_time_s / seconds
        same = "records equal" if record == reference else "RECORDS DIFFER"
        group = "whole episode, reactive"
        result.rows.append(
            Row(
                f"{group}, per-robot PettingZoo path",
                "paper's world",
                n,
                reference.wall_time_s / steps * 1e6,
                note=f"{steps} steps",
            )
        )
        result.rows.append(Row(f"{group}, {path} path", "paper's world", n, seconds / steps * 1e6,
                               note=f"{speedup:.1f}× faster than per-robot; {same}"))  # fmt: skip
        result.facts[f"whole_episode_speedup_{n}"] = speedup


def bench_swarm_step(result: BenchResult, n: int = 64, side: int = 50, steps: int = 600) -> None:
    """Env and ``reactive`` (and ``stigmergic``) together per agent-step at ``n`` robots, on
    the compiled loop, beside their floors: the compiled loop with ``random`` actions, and
    the world's own step and observation (``World.step`` + ``World.observe``, no policy,
    no API)."""
    world = dict(world_params(n, side), max_cycles=steps)
    label = f"{side}×{side}"
    floor = _world_floor_us(n, side, steps)
    result.rows.append(Row("batched floor: World.step + observe, random actions", label, n, floor,
                           note=f"{floor / n:.2f} µs per agent-step"))  # fmt: skip
    for team in ("random", "reactive", "stigmergic"):
        seconds, record, path = _fastest_path_episode(world, team, 0, 2)
        us = seconds / record.steps * 1e6
        note = f"{us / n:.2f} µs per agent-step; {us / floor:.2f}× the world floor"
        magent = result.find("MAgent2 battle", "30×30")
        if team == "reactive" and magent is not None:
            ratio = (us / n) / (magent.us_per_step / magent.agents)
            note += f"; {ratio:.2f}× MAgent2 battle's env-only µs per agent-step"
            result.facts["swarm_vs_magent2"] = ratio
        result.rows.append(Row(f"env + {team} policy, {path} path", label, n, us, note=note))
    for team in ("reactive", "stigmergic"):
        checked, unchecked = _decision_check_us(world, team, 3)
        cost = checked / unchecked - 1
        result.rows.append(Row(f"env + {team} policy, compiled loop, decisions unchecked", label,
                               n, unchecked, note=f"the check of every decision costs "
                               f"{100 * cost:+.1f} % ({checked:.1f} µs checked)"))  # fmt: skip
        result.facts[f"decision_check_cost_{team}"] = cost


def _decision_check_us(world: dict[str, Any], team: str, repeats: int) -> tuple[float, float]:
    """µs per step of the compiled loop with every decision checked, and unchecked
    (:meth:`stigmergy.world.World.run`), episodes of the same seed in alternation, the
    best of ``repeats`` each."""
    from experiments.episodes import paths
    from experiments.episodes.episode import resolve_world
    from experiments.episodes.team import canonical_team

    config = resolve_world(world)
    best = {True: math.inf, False: math.inf}
    for _ in range(repeats):
        for checked in (True, False):
            env = stigmergy.BatchedForagingEnv(config)
            observations, info = env.reset(seed=0)
            groups, _ = paths.team_groups(canonical_team(team, config.n_robots))
            paths.reset_groups(groups, env, 0, info)
            step, reason = paths.compiled_step(groups, env)
            if step is None:
                raise RuntimeError(f"{team} does not run compiled here: {reason}")
            policy, start = groups[0].policy, time.perf_counter()
            env.world.run(*step, observations, groups[0].counts, policy.behaviour_codes,
                          check_decisions=checked)  # fmt: skip
            seconds = time.perf_counter() - start
            best[checked] = min(best[checked], seconds / env.world.state.step * 1e6)
    return best[True], best[False]


def bench_batched_policies(result: BenchResult, robots: list[int], steps: int) -> None:
    """The reactive robot's decisions alone, one robot at a time against a team at once,
    on the same recorded observations (:func:`experiments.bench.policy_timing.time_decisions`)."""
    from experiments.bench.policy_timing import time_decisions

    for n in robots:
        times = time_decisions(n, 50, steps)
        label = "50×50"
        for name, us in (("one robot at a time", times.per_robot), ("act_batch", times.batch),
                         ("compiled loop", times.compiled_loop)):  # fmt: skip
            slower = times.per_robot / us
            note = f"{slower:.1f}× one robot at a time" if us != times.per_robot else ""
            result.rows.append(Row(f"reactive decisions, {name}", label, n, us * n, note=note))


def _world_floor_us(n: int, side: int, steps: int) -> float:
    """µs per ``World.step`` + ``World.observe`` with pre-drawn random actions."""
    env = stigmergy.parallel_env(**world_params(n, side))
    env.reset(seed=0)
    world = env.world
    table = np.random.default_rng(0).integers(6 * env.config.n_deposit_levels, size=(512, n))
    motions, levels = table % 6, table // 6
    counter = [0]

    def step() -> None:
        k = counter[0] % 512
        counter[0] += 1
        world.step(motions[k], levels[k])
        world.observe()

    return _time_steps(step, steps, 3)


def measure_peak_memory(robots: int, side: int, steps: int = 50) -> dict[str, float]:
    """Peak resident size of a fresh process stepping a large world, in MB."""
    code = (
        "import resource, numpy as np, stigmergy\n"
        f"env = stigmergy.parallel_env(n_robots={robots}, width={side}, height={side})\n"
        "env.reset(seed=0)\n"
        "rng = np.random.default_rng(0)\n"
        f"for _ in range({steps}):\n"
        "    env.step({a: int(rng.integers(24)) for a in env.agents})\n"
        # VmHWM, not ru_maxrss: Linux carries ru_maxrss over from the parent across exec.
        "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')]\n"
        "print(int(hwm[0].split()[1]) / 1024 if hwm else "
        "resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)\n"
    )
    output = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    fields_mb = robots * (side + 2) ** 2 * 4 / 2**20
    return {"peak_mb": float(output.strip().splitlines()[-1]), "pheromone_mb": fields_mb}


def fitted_exponent(sizes: list[float], times: list[float]) -> float:
    """Slope of log(time) against log(size): 1 is linear growth."""
    slope, _ = np.polyfit(np.log(sizes), np.log(times), 1)
    return float(slope)


def run_bench(quick: bool = False, others: bool = True) -> BenchResult:
    """All measurements; ``quick`` shrinks them to a smoke run of a few seconds."""
    result = BenchResult()
    steps = 30 if quick else 600
    robots = [1, 8] if quick else [1, 8, 64, 256]
    sides = [50] if quick else [50, 200]
    bench_floor(result, [1, 8, 64] if not quick else [1], steps * 5)
    bench_random(result, robots, sides, steps)
    bench_flat(result, robots, steps)
    bench_batched(result, [1, 8] if quick else [1, 8, 64], steps)
    bench_reset(result, 20 if quick else 300)
    bench_policies(result, [1, 8] if quick else [1, 8, 64, 256], sides, steps)
    bench_pheromone(result, [(8, 50)] if quick else [(8, 50), (64, 200), (256, 200)], steps)
    bench_tiles(result, [(8, 100)] if quick else [(16, 50), (64, 100), (64, 200), (64, 400)], steps)
    if others and not quick:
        bench_others(result, steps)
    bench_swarm_step(result, 8 if quick else 64, 50, steps)
    bench_whole_episodes(result, [1] if quick else [1, 16, 128], 1 if quick else 3)
    bench_batched_policies(result, [1, 8] if quick else [1, 16, 64, 128], 30 if quick else 500)
    # The floor once more at the end, keeping the faster of the two: a burst of load on
    # a shared machine then cannot make the floor look slow and the ratios look good.
    again = BenchResult()
    bench_floor(again, [1, 8, 64] if not quick else [1], steps * 5)
    for row in again.rows:
        first = result.find(row.group, row.name, row.agents)
        if first is not None and row.us_per_step < first.us_per_step:
            result.rows[result.rows.index(first)] = row
    # Growth of step time with robots, and with cells (8 robots).
    by_robots = [result.find("env, random actions", "50×50", n) for n in robots if n >= 8]
    if len(by_robots) >= 2:
        result.facts["exponent_robots"] = fitted_exponent(
            [r.agents for r in by_robots], [r.us_per_step for r in by_robots]
        )
    cell_sides = [50, 100] if quick else [50, 100, 200, 400]
    cell_times = []
    for side in cell_sides:
        env = stigmergy.parallel_env(**world_params(8, side))
        cell_times.append(_time_steps(_env_stepper(env), max(steps // 3, 10)))
        result.rows.append(
            Row("env, 8 robots, growth with cells", f"{side}×{side}", 8, cell_times[-1])
        )
    result.facts["exponent_cells"] = fitted_exponent([s * s for s in cell_sides], cell_times)
    if not quick:
        result.facts["memory"] = measure_peak_memory(256, 200)
    result.facts["machine"] = (
        f"{platform.machine()}, {platform.python_implementation()} "
        f"{platform.python_version()}, numpy {np.__version__}"
    )
    return result


def format_table(result: BenchResult) -> str:
    lines = [
        "| measurement | world | agents | µs per step | agent-steps/s | note |",
        "|---|---|---:|---:|---:|---|",
    ]
    for row in result.rows:
        lines.append(
            f"| {row.group} | {row.name} | {row.agents} | {row.us_per_step:,.1f} | "
            f"{row.agent_steps_per_s:,.0f} | {row.note} |"
        )
    return "\n".join(lines)


def to_json(result: BenchResult) -> str:
    return json.dumps(
        {"rows": [row.__dict__ for row in result.rows], "facts": result.facts}, indent=2
    )
