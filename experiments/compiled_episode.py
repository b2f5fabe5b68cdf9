"""Whole episodes in one compiled call: world, sensors and policy inside one numba loop.

When a team is one batch policy that offers a compiled step (``kernel()`` returning
``(act, state)``, called as ``act(*state, laser, colour, thermal, heading, carrying,
blocked, stage, actions_out, codes_out)``, writing each robot's action and behaviour
code, as :mod:`agents.compiled_reactive` documents it; then ``sync_generators()``, if
the policy has it, once the episode is over), the episode loop itself runs compiled:
the policy's step,
the motions (:func:`stigmergy.kernels.step_robots`), the deposits and the physics
(:func:`~stigmergy.kernels.deposit_and_diffuse`) and the sensors
(:func:`~stigmergy.kernels.read_sensors`), with the sensor noise and the tie-breaks
drawn from the world's own generators at the same points as the fast engine draws
them (numba's ``Generator`` methods give numpy's values from the same state).

The loop returns to Python only when a resource leaves or reaches the floor, for the
exact heat update of :class:`~stigmergy.heat.HeatModel` (a few dozen times an episode),
and at the end. Records equal those of the other paths (a test holds them equal).
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from experiments.canonical import stable_hash
from experiments.fingerprint import file_fingerprint, project_source_fingerprint
from stigmergy import kernels
from stigmergy.constants import N_MOTIONS, Item, ResourceStatus
from stigmergy.counters import Counter
from stigmergy.sensor_table import SENSORS, reading_layouts
from stigmergy.sensors import COLOUR_FULL_SCALE

_RUNNING, _HEAT, _REFILL, _COMPLETED, _TRUNCATED = range(5)
#: The loop's state between calls, one int64 each.
_STATUS = ("step", "targets left", "delivery events", "phase", "outcome", "noise at", "priority at")
_STEP, _LEFT, _EVENTS, _PHASE, _OUTCOME, _NOISE_AT, _PRIORITY_AT = range(len(_STATUS))
_NO_PRIORITY = np.empty(0, dtype=np.int64)
_DELIVERIES_A, _DELIVERIES_B = int(Counter.DELIVERIES_A), int(Counter.DELIVERIES_B)
_TYPE_A, _DELIVERED = int(Item.TYPE_A), int(ResourceStatus.DELIVERED)


def kernel_of(groups: Any, env: Any) -> tuple[Any, tuple] | None:
    """The ``(act, state)`` of a team that can run compiled, or None.

    It can when one batch policy drives every robot and offers ``kernel()``, and the
    world runs the fast engine with the built-in sensors.
    """
    if len(groups) != 1 or getattr(groups[0].policy, "privileged", False):
        return None
    engine = env.world.engine
    if engine.name != "fast" or engine.table is not SENSORS:
        return None
    offer = getattr(groups[0].policy, "kernel", None)
    return offer() if callable(offer) else None


def run_compiled(env: Any, group: Any, act: Any, policy_state: tuple, observations: Any) -> dict:
    """Run the episode of ``env`` (just reset) to its end in compiled chunks.

    Returns:
        ``steps``, ``completed``, ``truncated`` and ``deliveries`` (a list of
        ``(step, robot_index, item_type)``); ``group.counts`` holds the behaviours.
    """
    world, config = env.world, env.config
    engine, state = world.engine, world.state
    n = state.n_robots
    readings = _first_readings(config, env.possible_agents, observations)
    status = np.zeros(len(_STATUS), dtype=np.int64)
    status[_STEP], status[_LEFT] = state.step, world.targets_left
    # Every resource is delivered at most once: room for every delivery there can be.
    events = np.zeros((max(len(state.resource_type), 1), 3), dtype=np.int64)
    delivered = state.counters[:, [_DELIVERIES_A, _DELIVERIES_B]].copy()
    counts = np.zeros((n, len(group.policy.behaviours)), dtype=np.int64)
    scratch = tuple(np.empty(n, np.int64) for _ in range(3))
    tally = (status, counts, delivered, events, np.empty(n, np.float32), *scratch)
    physics = world.physics
    statics = (
        (*engine.arrays, *engine.buffers), (*engine.arrays, *engine.tables, *readings),
        readings, world.near_goal, engine.tables.laser, physics.keep, physics.share,
        physics.flush_below, engine.deposit_unit, engine.total,
        config.max_cycles, config.collect_type_b, config.n_type_a,
    )  # fmt: skip
    draws = Draws(world.streams, config, n)
    loop = entry_point(act)
    while True:
        draws.refill(status)
        state.pheromone, engine.spare_pheromone = loop(
            policy_state, group.policy.behaviour_codes, statics, draws.arrays(),
            state.pheromone, engine.spare_pheromone, tally,
        )  # fmt: skip
        state.step, world.targets_left = int(status[_STEP]), int(status[_LEFT])
        if status[_OUTCOME] == _HEAT:
            floor_events = engine.buffers.floor_events
            for robot in np.flatnonzero(floor_events).tolist():
                heat_sign = float(floor_events[robot])
                world.heat_model.add(state.heat, state.robot_pos[robot], heat_sign)
        elif status[_OUTCOME] != _REFILL:
            break
    group.counts = counts
    sync = getattr(group.policy, "sync_generators", None)
    if callable(sync):
        sync()
    return {
        "steps": int(status[_STEP]),
        "completed": bool(status[_OUTCOME] == _COMPLETED),
        "truncated": bool(status[_OUTCOME] == _TRUNCATED),
        "deliveries": [tuple(e) for e in events[: status[_EVENTS]].tolist()],
    }


class Draws:
    """The world's random numbers of the coming steps, drawn ahead in Python.

    The sensor stream serves only the sensors' noise and the tie-break stream only
    the motions' permutations, so drawing a few steps of each ahead, in the order the
    engine draws them, gives the loop the very values the engine would draw. (The
    streams end the episode further on than the engine leaves them; nothing draws
    from them after the episode.)
    """

    def __init__(self, streams: Any, config: Any, n: int) -> None:
        self.sensors, self.tie_break = streams.sensors, streams.tie_break
        self.max_cycles, self.n = config.max_cycles, n
        self.colour = (0.0, config.colour_noise * COLOUR_FULL_SCALE)
        noise = config.thermal_noise
        # numpy's uniform(low, high) is low + (high - low) · random(): the same sum here.
        self.thermal = (1.0 - noise, (1.0 + noise) - (1.0 - noise)) if noise else None
        self.normal = np.zeros((0, n, 2))
        self.uniform = np.zeros((0, n, 9))
        self.priorities = np.zeros((0, n), dtype=np.int64)

    def refill(self, status: np.ndarray) -> None:
        """Draw the next steps' noise, or the next permutations, once they are used up."""
        if status[_NOISE_AT] == self.normal.shape[0]:
            steps = max(1, min(max(8, 4096 // self.n), self.max_cycles - int(status[_STEP])))
            self.normal = np.empty((steps, self.n, 2))
            self.uniform = np.empty((steps if self.thermal else 0, self.n, 9))
            if self.thermal is None:
                self.sensors.standard_normal(out=self.normal)
            for k in range(steps if self.thermal else 0):
                self.sensors.standard_normal(out=self.normal[k])
                self.sensors.random(out=self.uniform[k])
            status[_NOISE_AT] = 0
        if status[_PRIORITY_AT] == self.priorities.shape[0]:
            self.priorities = np.stack([self.tie_break.permutation(self.n) for _ in range(16)])
            status[_PRIORITY_AT] = 0

    def arrays(self) -> tuple:
        thermal = self.thermal or (1.0, 0.0)
        return (self.normal, self.uniform, self.priorities, *self.colour, *thermal)


#: A compiled entry point per policy step: a tiny module, generated once per version of
#: the code, whose cached function calls :func:`episode_loop` with that step as a global.
#: (numba caches nothing that takes a function as an argument, nor closures, and
#: compiling the loop costs seconds; the file name carries a hash of every source it
#: compiles, since numba's cache does not notice changes in the functions it calls.)
_ENTRY_POINT = '''"""The compiled episode loop of {module}:{name}; generated, do not edit."""

from numba import njit

from experiments.compiled_episode import episode_loop
from {module} import {name} as act


@njit(cache=True, nogil=True)
def run(policy_state, codes, statics, draws, fields, spare, tally):
    return episode_loop(act, policy_state, codes, statics, draws, fields, spare, tally)
'''


def entry_point(act: Any) -> Any:
    """The compiled ``run(policy_state, codes, statics, draws, fields, spare, tally)`` of
    the loop with the policy step ``act``: cached on disk when ``act`` lives in an
    importable module and the cache folder is writable, else compiled in this process."""
    found = _ENTRY_POINTS.get(act)
    if found is None:
        module_name, name = act.py_func.__module__, act.py_func.__name__
        source = getattr(sys.modules.get(module_name), "__file__", None)
        importable = source and getattr(sys.modules[module_name], name, None) is act
        try:
            found = _generated_entry_point(module_name, name, Path(source)) if importable else None
        except OSError:
            found = None
        if found is None:

            def run(policy_state, codes, statics, draws, fields, spare, tally):
                return episode_loop(act, policy_state, codes, statics, draws, fields, spare, tally)

            found = njit(nogil=True)(run)
        _ENTRY_POINTS[act] = found
    return found


_ENTRY_POINTS: dict[Any, Any] = {}


def _generated_entry_point(module_name: str, name: str, source: Path) -> Any:
    """``run`` of the generated module for ``module_name:name`` (written on first use)."""
    code = [
        project_source_fingerprint(),
        file_fingerprint(source),
        file_fingerprint(Path(__file__)),
    ]
    folder = Path(os.environ.get("STIGMERGY_CACHE") or Path.home() / ".cache" / "stigmergy")
    path = (
        folder
        / "compiled_loops"
        / f"loop_{module_name.replace('.', '_')}_{name}_{stable_hash(code)[:16]}.py"
    )
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_text(_ENTRY_POINT.format(module=module_name, name=name))
        temporary.replace(path)  # atomic: parallel workers may write it at once
    spec = importlib.util.spec_from_file_location(f"_stigmergy_{path.stem}", path)
    generated = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = generated  # numba's cache finds the module by name
    spec.loader.exec_module(generated)
    return generated.run


def _first_readings(config: Any, robots: list[str], observations: Any) -> tuple[np.ndarray, ...]:
    """The reset's observations as the readings buffers the loop writes each step."""
    return tuple(
        np.ascontiguousarray(np.stack([observations[r][name] for r in robots]), dtype=dtype)
        for name, _, dtype in reading_layouts(SENSORS, config)
    )


@njit(cache=True, nogil=True)
def _type_b_is_target(resource_type, resource_status, collect_b, n_type_a):
    if not collect_b:
        return False
    delivered = 0
    for k in range(resource_type.shape[0]):
        if resource_type[k] == _TYPE_A and resource_status[k] == _DELIVERED:
            delivered += 1
    return delivered == n_type_a


@njit(nogil=True, inline="always")
def episode_loop(act, policy_state, codes, statics, draws, fields, spare, tally):
    """Steps until the episode ends, a resource moves or the drawn numbers run out
    (``status[_OUTCOME]`` says which); returns the pheromone stack and its spare,
    swapped as the engine swaps them."""
    step_arrays, sensor_arrays, readings, near_goal, laser_offsets = statics[:5]
    keep, share, flush_below, deposit_unit, total, max_cycles, collect_b, n_type_a = statics[5:]
    normal, uniform, priorities, colour_low, colour_scale, thermal_low, thermal_span = draws
    status, counts, delivered, events, rewards, actions, motion, level = tally
    resource_type, resource_status = step_arrays[4], step_arrays[5]
    robot_pos, counters = step_arrays[6], step_arrays[9]
    n = actions.shape[0]
    colour = np.empty((n, 2))
    thermal = np.empty((n if uniform.shape[0] else 0, 9))
    while True:
        if status[_PHASE] == 0:
            if status[_NOISE_AT] == normal.shape[0] or status[_PRIORITY_AT] == priorities.shape[0]:
                status[_OUTCOME] = _REFILL
                return fields, spare
            laser, colour_in, thermal_in, heading, carrying, blocked, stage_in = readings[:7]
            act(*policy_state, laser, colour_in, thermal_in, heading, carrying, blocked, stage_in,
                actions, codes)  # fmt: skip
            for i in range(n):
                counts[i, codes[i]] += 1
                level[i], motion[i] = divmod(actions[i], N_MOTIONS)
            type_b = _type_b_is_target(resource_type, resource_status, collect_b, n_type_a)
            needs_priority, floor_changed, deliveries = kernels.step_robots(
                motion, _NO_PRIORITY, type_b, rewards, near_goal, laser_offsets, *step_arrays
            )
            if needs_priority:
                priority = priorities[status[_PRIORITY_AT]]
                status[_PRIORITY_AT] += 1
                _, floor_changed, deliveries = kernels.step_robots(
                    motion, priority, type_b, rewards, near_goal, laser_offsets, *step_arrays
                )
            status[_STEP] += 1
            status[_LEFT] -= deliveries
            _tally_deliveries(status, counters, delivered, events)
            if floor_changed:
                status[_PHASE], status[_OUTCOME] = 1, _HEAT
                return fields, spare
        status[_PHASE] = 0
        kernels.deposit_and_diffuse(
            fields, spare, robot_pos, level, deposit_unit, keep, share, flush_below, total
        )
        if spare.shape[0] > 0:
            fields, spare = spare, fields
        k = status[_NOISE_AT]
        status[_NOISE_AT] += 1
        for i in range(n):
            for c in range(2):
                colour[i, c] = colour_low + colour_scale * normal[k, i, c]
            for c in range(thermal.shape[0] and 9):
                thermal[i, c] = thermal_low + thermal_span * uniform[k, i, c]
        stage = 1 if _type_b_is_target(resource_type, resource_status, collect_b, n_type_a) else 0
        kernels.read_sensors(fields, total, colour, thermal, stage, *sensor_arrays)
        if status[_LEFT] == 0:
            status[_OUTCOME] = _COMPLETED
            return fields, spare
        if status[_STEP] >= max_cycles:
            status[_OUTCOME] = _TRUNCATED
            return fields, spare


@njit(cache=True, nogil=True)
def _tally_deliveries(status, counters, delivered, events):
    """Append this step's deliveries, robot by robot (A before B), to ``events``."""
    for i in range(counters.shape[0]):
        for item, column in ((1, _DELIVERIES_A), (2, _DELIVERIES_B)):
            for _ in range(counters[i, column] - delivered[i, item - 1]):
                events[status[_EVENTS]] = (status[_STEP], i, item)
                status[_EVENTS] += 1
            delivered[i, item - 1] = counters[i, column]
