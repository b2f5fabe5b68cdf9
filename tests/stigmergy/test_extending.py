"""docs/extending.md's worked examples, applied to a copy of the package and run."""

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import stigmergy

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "extending.md"
PATCH = re.compile(
    r"<!-- (?P<file>\S+), (?P<where>after|before): (?P<anchor>.*?) -->\n"
    r"```python\n(?P<code>.*?)```",
    re.DOTALL,
)


def doc_patches(section: str) -> list[dict[str, str]]:
    """The code blocks of one ``##`` section of the page, with where each goes."""
    text = DOC.read_text(encoding="utf-8")
    body = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    return [match.groupdict() for match in PATCH.finditer(body)]


def apply(patches: list[dict[str, str]], root: Path) -> None:
    for patch in patches:
        path = root / patch["file"]
        lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
        hits = [i for i, line in enumerate(lines) if patch["anchor"] in line]
        assert len(hits) == 1, f"{patch['anchor']!r} must be one line of {patch['file']}"
        at = hits[0] + (patch["where"] == "after")
        lines[at:at] = [patch["code"]]
        path.write_text("".join(lines), encoding="utf-8")


CHECK = textwrap.dedent(
    """
    import numpy as np
    import stigmergy
    from stigmergy.constants import Motion
    from stigmergy.fixtures import world_from_ascii
    from stigmergy.sensor_table import OBSERVATION_KEYS, observation_table

    assert stigmergy.__file__.startswith(__import__("sys").argv[1]), stigmergy.__file__
    # Robots 0 and 1 are neighbours, robot 2 stands alone.
    config, layout = world_from_ascii('''
        #########
        #01.....#
        #a....2.#
        #AA...BB#
        #########
    ''')
    envs = [
        stigmergy.parallel_env(config=config, world=layout, engine=engine, max_cycles=60)
        for engine in ("fast", "reference")
    ]
    space = envs[0].observation_space("robot_0")["neighbours"]
    assert space.shape == (1,) and space.dtype == np.int64 and space.high[0] == 8
    assert OBSERVATION_KEYS[-1] == "neighbours" and "``neighbours``" in observation_table()
    flat = stigmergy.parallel_env(config=config, world=layout, observation_form="flat")
    flat_obs, _ = flat.reset(seed=1)
    assert flat_obs["robot_0"][-1] == 1.0  # the new key comes last in the flat form too
    first = [env.reset(seed=1)[0] for env in envs]
    for observations in first:
        assert [observations[f"robot_{i}"]["neighbours"][0] for i in range(3)] == [1, 1, 0]
    rng = np.random.default_rng(1)
    stays = np.zeros(3, dtype=np.int64)
    while envs[0].agents:
        actions = {agent: int(rng.choice([0, 0, 1, 2, 3])) for agent in envs[0].agents}
        stays += [actions[f"robot_{i}"] == Motion.STAY for i in range(3)]
        (obs_f, *rest_f), (obs_r, *rest_r) = (env.step(dict(actions)) for env in envs)
        for robot in obs_f:
            assert obs_f[robot]["neighbours"] == obs_r[robot]["neighbours"]
            assert obs_f[robot]["neighbours"].dtype == np.int64
        assert rest_f == rest_r  # rewards, ends and infos, the new counter included
        assert [rest_f[3][f"robot_{i}"]["stays"] for i in range(3)] == stays.tolist()
    assert stays.sum() > 10
    print("ok")
    """
)


#: The new sensor in the compiled loop: a policy step that reads it, run whole by the
#: world and step by step from Python, and the guide's reactive team on the "auto" path.
CHECK_LOOP = textwrap.dedent(
    """
    import numpy as np
    from numba import njit

    import stigmergy
    from experiments.episodes import paths
    from experiments.episodes.episode import simulate
    from stigmergy.sensor_table import OBSERVATION_KEYS

    NEIGHBOURS = OBSERVATION_KEYS.index("neighbours")

    @njit
    def shy(state, readings, actions, codes):
        for i in range(actions.shape[0]):
            crowded = readings[NEIGHBOURS][i, 0] > 0
            actions[i] = 2 if crowded else 1  # turn away from company, else forward
            codes[i] = 1 if crowded else 0
            state[0][i] += readings[NEIGHBOURS][i, 0]
        return state

    world = dict(width=10, height=10, n_type_a=2, n_type_b=1, n_obstacles=0, goal_length=3,
                 n_robots=8, max_cycles=150)
    by_loop, by_step = stigmergy.BatchedForagingEnv(**world), stigmergy.BatchedForagingEnv(**world)
    first, _ = by_loop.reset(seed=4)
    observations, _ = by_step.reset(seed=4)
    met, counts, codes = np.zeros(8, np.int64), np.zeros((8, 2), np.int64), np.zeros(8, np.int64)
    run = by_loop.run(shy, (met,), first, counts, codes)
    by_hand = np.zeros(8, np.int64)
    while True:
        near = observations["neighbours"][:, 0]
        by_hand += near
        observations, _, done, cut, _ = by_step.step(np.where(near > 0, 2, 1))
        if done[0] or cut[0]:
            break
    assert run.truncated and met.sum() > 0 and met.tolist() == by_hand.tolist()
    assert np.array_equal(run.readings["neighbours"], observations["neighbours"])
    assert np.array_equal(by_loop.state(), by_step.state())

    calls = []
    compiled_run = paths._run_compiled
    paths._run_compiled = lambda *args: calls.append(1) or compiled_run(*args)
    world = dict(world, n_robots=3, max_cycles=300)
    record, _ = simulate(world, "reactive", 3, path="auto")
    assert calls and record == simulate(world, "reactive", 3, path="per_robot")[0]
    print("ok")
    """
)


@pytest.fixture(scope="module")
def extended_package(tmp_path_factory):
    root = tmp_path_factory.mktemp("extended")
    shutil.copytree(
        Path(stigmergy.__file__).parent,
        root / "stigmergy",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    return root


def test_a_new_sensor_touches_at_most_three_source_files():
    files = {patch["file"] for patch in doc_patches("A new sensor")}
    assert len(files) <= 3 and files <= {
        "stigmergy/sensors.py",
        "stigmergy/kernels.py",
        "stigmergy/sensor_table.py",
    }


def test_a_new_counter_is_one_definition_plus_its_rule_in_both_engines():
    files = [patch["file"] for patch in doc_patches("A new per-robot counter")]
    assert files.count("stigmergy/counters.py") == 1
    assert set(files) == {"stigmergy/counters.py", "stigmergy/dynamics.py", "stigmergy/kernels.py"}


def run_check(script: str, root: Path) -> None:
    environment = dict(
        os.environ,
        PYTHONPATH=str(root),
        NUMBA_CACHE_DIR=str(root / "numba-cache"),
        STIGMERGY_CACHE=str(root / "stigmergy-cache"),
    )
    result = subprocess.run(
        [sys.executable, "-c", script, str(root)],
        capture_output=True,
        text=True,
        env=environment,
        cwd=root,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == "ok"


@pytest.fixture(scope="module")
def extended(extended_package):
    apply(doc_patches("A new sensor") + doc_patches("A new per-robot counter"), extended_package)
    return extended_package


def test_the_worked_examples_run_on_both_engines(extended):
    run_check(CHECK, extended)


def test_the_new_sensor_reads_in_the_compiled_loop(extended):
    run_check(CHECK_LOOP, extended)
