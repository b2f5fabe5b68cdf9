"""The sensor table is what the spaces, the engines and the docs say."""

import ast
from pathlib import Path

import numpy as np
import pytest

import stigmergy
from stigmergy import kernels, spaces
from stigmergy.counters import COUNTERS
from stigmergy.sensor_table import OBSERVATION_KEYS, SENSORS, observation_table


def test_the_spaces_docstring_holds_the_tables_observation_table():
    assert observation_table() in spaces.__doc__


def test_fused_sensors_are_exactly_the_outputs_of_the_sensor_kernel():
    fused = tuple(s.name for s in SENSORS if s.fused)
    assert fused == kernels.SensorReadings._fields
    assert all(s.kernel is None for s in SENSORS if s.fused)


def test_observations_follow_the_table_in_keys_order_shapes_and_dtypes():
    for engine in ("fast", "reference"):
        env = stigmergy.parallel_env(n_robots=3, pheromone_radius=2, engine=engine)
        observations, _ = env.reset(seed=0)
        assert tuple(observations["robot_0"]) == OBSERVATION_KEYS
        for sensor in SENSORS:
            space = sensor.space(env.config)
            value = observations["robot_1"][sensor.name]
            assert value.shape == space.shape and value.dtype == space.dtype, sensor.name
            assert env.observation_space("robot_1")[sensor.name] == space


def test_counter_names_are_written_only_in_the_counters_module():
    package = Path(stigmergy.__file__).parent
    for path in package.rglob("*.py"):
        if path.name == "counters.py":
            continue
        literals = {
            node.value
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
        }
        assert not literals & set(COUNTERS), path.name


@pytest.mark.parametrize(("form", "masks"), [("dict", False), ("dict", True), ("flat", True)])
def test_infos_carry_every_counter_under_the_same_keys_at_reset_and_every_step(form, masks):
    """Libraries that take the first infos' keys for per-step quantities (TorchRL,
    BenchMARL) would read a key missing later as 0."""
    env = stigmergy.parallel_env(n_robots=2, max_cycles=25, observation_form=form,
                                 action_masks=masks)  # fmt: skip
    _, infos = env.reset(seed=0)
    keys = [*COUNTERS, "step", *(["action_mask"] if masks and form != "dict" else [])]
    assert {robot: list(info) for robot, info in infos.items()} == dict.fromkeys(infos, keys)
    rng = np.random.default_rng(0)
    while env.agents:
        actions = {robot: int(rng.integers(6)) for robot in env.agents}
        _, _, _, _, infos = env.step(actions)
        assert {robot: list(info) for robot, info in infos.items()} == dict.fromkeys(infos, keys)
    assert np.array_equal(
        [infos["robot_1"][name] for name in COUNTERS], env.world.state.counters[1]
    )
