"""Whole episodes in one compiled call: world, sensors and policy inside one numba loop.

When a team is one batch policy that offers a compiled step (``kernel()`` returning
``(act, state)``, called as ``act(*state, *readings, actions_out, codes_out)`` with every
array of the observation batch in the order of :class:`stigmergy.kernels.SensorReadings`
(the pheromone windows included), writing each robot's action and behaviour code, as
:mod:`agents.compiled_reactive` documents it; then ``sync_generators()``, if the policy
has it, once the episode is over), the episode loop itself runs compiled:
the policy's step, the motions (:func:`stigmergy.kernels.step_robots`), the deposits
and the physics (:func:`~stigmergy.kernels.deposit_and_diffuse`) and the sensors
(:func:`~stigmergy.kernels.read_sensors`). The sensor noise and the tie-breaks are
drawn from copies of the world's own generators (:mod:`experiments.stream_draws`) at
the points where the fast engine draws them, and written back at the end, so the
streams end where the engine would leave them.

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

from agents.compiled import pcg64
from experiments import stream_draws
from experiments.canonical import stable_hash
from experiments.fingerprint import file_fingerprint, project_source_fingerprint
from stigmergy import kernels
from stigmergy.constants import N_MOTIONS, Item, ResourceStatus
from stigmergy.counters import Counter
from stigmergy.sensor_table import SENSORS, reading_layouts
from stigmergy.sensors import COLOUR_FULL_SCALE

_RUNNING, _HEAT, _COMPLETED, _TRUNCATED = range(4)
#: The loop's state between calls, one int64 each.
_STATUS = ("step", "targets left", "delivery events", "phase", "outcome")
_STEP, _LEFT, _EVENTS, _PHASE, _OUTCOME = range(len(_STATUS))
#: Rows of the packed world streams the loop draws from.
_SENSOR_STREAM, _TIE_STREAM = 0, 1
#: The loop's arguments, flat (numba types a flat argument in C, but a nested tuple in
#: Python, at a millisecond a call): ``_HEAD`` of :func:`run_compiled`'s own, then the
#: world's arrays, the step buffers, the sensor tables, the readings, the policy state.
_HEAD = 27
_WORLD_END = _HEAD + len(kernels.WorldArrays._fields)
_BUFFERS_END = _WORLD_END + len(kernels.StepBuffers._fields)
_TABLES_END = _BUFFERS_END + len(kernels.SensorTables._fields)
_READINGS_END = _TABLES_END + len(kernels.SensorReadings._fields)
_NO_PRIORITY = np.empty(0, dtype=np.int64)
_DELIVERIES_A, _DELIVERIES_B = int(Counter.DELIVERIES_A), int(Counter.DELIVERIES_B)
_TYPE_A, _DELIVERED = int(Item.TYPE_A), int(ResourceStatus.DELIVERED)


def kernel_of(groups: Any, env: Any) -> tuple[Any, tuple] | None:
    """The ``(act, state)`` of a team that can run compiled, or None.

    It can when one batch policy drives every robot and offers ``kernel()``, and the
    world runs the fast engine with the built-in sensors and dense pheromone fields
    (the loop steps the dense stack; tiled fields take the batched path).
    """
    if len(groups) != 1 or getattr(groups[0].policy, "privileged", False):
        return None
    engine = env.world.engine
    if engine.name != "fast" or engine.table is not SENSORS or env.world.storage != "dense":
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
    status = np.zeros(len(_STATUS), dtype=np.int64)
    status[_STEP], status[_LEFT] = state.step, world.targets_left
    # Every resource is delivered at most once: room for every delivery there can be.
    events = np.zeros((max(len(state.resource_type), 1), 3), dtype=np.int64)
    counts = np.zeros((n, len(group.policy.behaviours)), dtype=np.int64)
    streams = pcg64.pack([world.streams.sensors, world.streams.tie_break])
    noise, physics = config.thermal_noise, world.physics
    head = (
        # numpy's uniform(low, high) is low + (high - low) · random(): the same sum here
        1.0 - noise, (1.0 + noise) - (1.0 - noise), noise > 0,
        status, counts, state.counters[:, [_DELIVERIES_A, _DELIVERIES_B]].copy(), events,
        np.empty(n, np.float32), *(np.empty(n, np.int64) for _ in range(4)), streams,
        group.policy.behaviour_codes, world.near_goal, physics.keep, physics.share,
        physics.flush_below, engine.deposit_unit, engine.total, config.max_cycles,
        config.collect_type_b, config.n_type_a, config.colour_noise * COLOUR_FULL_SCALE,
        engine.live_fields,
    )  # fmt: skip
    readings = _first_readings(config, env.possible_agents, observations)
    tail = (*engine.arrays, *engine.buffers, *engine.tables, *readings, *policy_state)
    loop = entry_point(act, 2 + len(head) + len(tail))
    while True:
        state.pheromone, engine.spare_pheromone = loop(
            state.pheromone, engine.spare_pheromone, *head, *tail
        )
        state.step, world.targets_left = int(status[_STEP]), int(status[_LEFT])
        if status[_OUTCOME] != _HEAT:
            break
        floor_events = engine.buffers.floor_events
        for robot in np.flatnonzero(floor_events).tolist():
            world.heat_model.add(state.heat, state.robot_pos[robot], float(floor_events[robot]))
    pcg64.unpack(streams, [world.streams.sensors, world.streams.tie_break])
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
def run({arguments}):
    return episode_loop(act, ({arguments},))
'''


def entry_point(act: Any, arity: int) -> Any:
    """The compiled ``run(*arguments)`` of the loop with the policy step ``act``, for
    ``arity`` arguments: cached on disk when ``act`` lives in an importable module and
    the cache folder is writable, else compiled in this process.

    Its parameters are named one by one (``*args`` would make numba type the whole tuple
    in Python, a millisecond a call)."""
    found = _ENTRY_POINTS.get((act, arity))
    if found is None:
        module_name, name = act.py_func.__module__, act.py_func.__name__
        source = getattr(sys.modules.get(module_name), "__file__", None)
        importable = source and getattr(sys.modules[module_name], name, None) is act
        text = _ENTRY_POINT.format(
            module=module_name if importable else "__main__", name=name,
            arguments=", ".join(f"a{i}" for i in range(arity)),
        )  # fmt: skip
        try:
            found = _generated_entry_point(module_name, name, Path(source), text)
        except (OSError, TypeError):  # no cache folder, or no importable module
            found = None
        if found is None:
            namespace = {"njit": njit, "episode_loop": episode_loop, "act": act}
            exec(text.split("\n\n\n", 1)[1].replace("cache=True, ", ""), namespace)
            found = namespace["run"]
        _ENTRY_POINTS[(act, arity)] = found
    return found


_ENTRY_POINTS: dict[tuple[Any, int], Any] = {}


def _generated_entry_point(module_name: str, name: str, source: Path, text: str) -> Any:
    """``run`` of the generated module ``text`` for ``module_name:name``, written on first
    use into a file named by a hash of every source it compiles."""
    if module_name == "__main__" or not source.is_file():
        raise TypeError(f"{module_name}:{name} is not importable")
    code = [project_source_fingerprint(), file_fingerprint(source),
            file_fingerprint(Path(__file__)), text]  # fmt: skip
    folder = Path(os.environ.get("STIGMERGY_CACHE") or Path.home() / ".cache" / "stigmergy")
    stem = f"loop_{module_name.replace('.', '_')}_{name}_{stable_hash(code)[:16]}"
    path = folder / "compiled_loops" / f"{stem}.py"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_text(text)
        temporary.replace(path)  # atomic: parallel workers may write it at once
    spec = importlib.util.spec_from_file_location(f"_stigmergy_{stem}", path)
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
def episode_loop(act, args):
    """Steps until the episode ends or a resource moves (``status[_OUTCOME]`` says
    which); returns the pheromone stack and its spare, swapped as the engine swaps them.
    ``args``: those :func:`run_compiled` passes, in its order (see ``_HEAD``)."""
    fields, spare, thermal_low, thermal_span, thermal_on = args[:5]
    status, counts, delivered, events, rewards, actions, motion, level, priority = args[5:14]
    streams, codes, near_goal, keep, share, flush_below, deposit_unit, total = args[14:22]
    max_cycles, collect_b, n_type_a, colour_scale, live = args[22:_HEAD]
    world, buffers = args[_HEAD:_WORLD_END], args[_WORLD_END:_BUFFERS_END]
    tables, readings = args[_BUFFERS_END:_TABLES_END], args[_TABLES_END:_READINGS_END]
    policy_state = args[_READINGS_END:]
    step_arrays, sensor_arrays = world + buffers, world + tables + readings
    resource_type, resource_status, robot_pos, counters = world[4], world[5], world[6], world[9]
    n = actions.shape[0]
    colour, thermal = np.empty((n, 2)), np.empty((n if thermal_on else 0, 9))
    while True:
        if status[_PHASE] == 0:
            act(*policy_state, *readings, actions, codes)
            for i in range(n):
                counts[i, codes[i]] += 1
                level[i], motion[i] = divmod(actions[i], N_MOTIONS)
            type_b = _type_b_is_target(resource_type, resource_status, collect_b, n_type_a)
            needs_priority, floor_changed, deliveries = kernels.step_robots(
                motion, _NO_PRIORITY, type_b, rewards, near_goal, tables[0], *step_arrays
            )
            if needs_priority:
                stream_draws.permutation(streams, _TIE_STREAM, priority)
                _, floor_changed, deliveries = kernels.step_robots(
                    motion, priority, type_b, rewards, near_goal, tables[0], *step_arrays
                )
            status[_STEP] += 1
            status[_LEFT] -= deliveries
            _tally_deliveries(status, counters, delivered, events)
            if floor_changed:
                status[_PHASE], status[_OUTCOME] = 1, _HEAT
                return fields, spare
        status[_PHASE] = 0
        kernels.deposit_and_diffuse(
            fields, spare, live, robot_pos, level, deposit_unit, keep, share, flush_below, total
        )
        if spare.shape[0] > 0:
            fields, spare = spare, fields
        _draw_noise(streams, colour_scale, thermal_low, thermal_span, colour, thermal)
        stage = 1 if _type_b_is_target(resource_type, resource_status, collect_b, n_type_a) else 0
        kernels.read_sensors(fields, total, colour, thermal, stage, *sensor_arrays)
        if status[_LEFT] == 0:
            status[_OUTCOME] = _COMPLETED
            return fields, spare
        if status[_STEP] >= max_cycles:
            status[_OUTCOME] = _TRUNCATED
            return fields, spare


@njit(cache=True, nogil=True)
def _draw_noise(streams, colour_scale, thermal_low, thermal_span, colour, thermal):
    """This step's sensor noise, in the order of ``sensor_table.draw_noise``: every
    colour value (``normal(0, scale)``), then every thermal factor (``uniform``)."""
    for i in range(colour.shape[0]):
        for c in range(2):
            z = stream_draws.standard_normal(streams, _SENSOR_STREAM)
            colour[i, c] = 0.0 + colour_scale * z
    for i in range(thermal.shape[0]):
        for c in range(9):
            thermal[i, c] = thermal_low + thermal_span * pcg64.uniform(streams, _SENSOR_STREAM)


@njit(cache=True, nogil=True)
def _tally_deliveries(status, counters, delivered, events):
    """Append this step's deliveries, robot by robot (A before B), to ``events``."""
    for i in range(counters.shape[0]):
        for item, column in ((1, _DELIVERIES_A), (2, _DELIVERIES_B)):
            for _ in range(counters[i, column] - delivered[i, item - 1]):
                events[status[_EVENTS]] = (status[_STEP], i, item)
                status[_EVENTS] += 1
            delivered[i, item - 1] = counters[i, column]
