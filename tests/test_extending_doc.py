"""docs/extending.md's walks, applied to a copy of the three packages and run.

Every code block of the page that names where it goes is applied (``after``, ``before``
or ``replace`` a line of a package file, or a ``new file`` of the user's); the copy then
runs, in a process of its own, episodes of each walk's policy on the compiled, batched
and per-robot paths, which must leave equal records, and the checks of what each walk
says it does. The files a walk's blocks touch must be the files its **Files** line
names. The last walk (one rule) is applied after a first run with the same compile
caches, so that it shows the compiled code follows an edit instead of running stale.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "extending.md"
BLOCK = re.compile(
    r"<!-- (?:(?P<file>\S+), (?P<where>after|before|replace): (?P<anchor>.*?)"
    r"|new file: (?P<new>\S+)) -->\n```python\n(?P<code>.*?)```",
    re.DOTALL,
)
WALKS = (
    "Your own robot, compiled", "Changing a built-in robot's rules", "One rule of a built-in robot",
    "A new switch and its control", "A new sensor", "A new per-robot counter",
)  # fmt: skip
RULE = "One rule of a built-in robot"


def section(title: str) -> str:
    text = DOC.read_text(encoding="utf-8")
    return text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]


def blocks(title: str) -> list[dict[str, str]]:
    """The placed code blocks of one walk, with where each goes."""
    return [match.groupdict() for match in BLOCK.finditer(section(title))]


def stated_files(title: str) -> set[str]:
    line = next(line for line in section(title).splitlines() if line.startswith("Files: "))
    return set(re.findall(r"`([^`]+)`", line))


def apply(title: str, root: Path) -> None:
    """Apply the walk's blocks to the packages under ``root``."""
    for block in blocks(title):
        if block["new"]:
            (root / block["new"]).write_text(block["code"], encoding="utf-8")
            continue
        path = root / block["file"]
        lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
        hits = [i for i, line in enumerate(lines) if block["anchor"] in line]
        assert len(hits) == 1, f"{block['anchor']!r} must be one line of {block['file']}"
        at = hits[0]
        if block["where"] == "replace":
            indent = lines[at][: len(lines[at]) - len(lines[at].lstrip())]
            code = textwrap.indent(textwrap.dedent(block["code"]), indent)
            lines[at : at + 1] = [code]
        else:
            lines[at + (block["where"] == "after") : at + (block["where"] == "after")] = [
                block["code"]
            ]
        path.write_text("".join(lines), encoding="utf-8")


def run_check(script: str, root: Path, *arguments: str) -> str:
    """Run ``script`` (argv: ``root``, then ``arguments``) with the copy under ``root``
    first on the path; its output."""
    environment = dict(
        os.environ,
        PYTHONPATH=str(root),
        NUMBA_CACHE_DIR=str(root / "numba-cache"),
        STIGMERGY_CACHE=str(root / "stigmergy-cache"),
    )
    result = subprocess.run(
        [sys.executable, "-c", script, str(root), *arguments], capture_output=True, text=True,
        env=environment, cwd=root, timeout=900,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-4000:]
    return result.stdout


@pytest.mark.parametrize("title", WALKS)
def test_a_walk_touches_the_files_it_names(title):
    touched = {block["file"] or block["new"] for block in blocks(title)}
    assert touched == stated_files(title)


def test_the_walks_touch_at_most_the_files_the_targets_allow():
    """A rule change is one file; a new switch with its control, a sensor, at most four."""
    assert len(stated_files(RULE)) == 1
    for title in ("A new switch and its control", "A new sensor"):
        assert len(stated_files(title)) <= 4
    for title in ("Your own robot, compiled", "Changing a built-in robot's rules"):
        assert all(not name.startswith(("agents/", "stigmergy/", "experiments/"))
                   for name in stated_files(title))  # fmt: skip


#: Shared by both runs: episodes of a team on every path, which must agree.
PATHS = """
import json, sys
import numpy as np
import stigmergy
import agents
from experiments.episodes.episode import simulate

assert stigmergy.__file__.startswith(sys.argv[1]), stigmergy.__file__
assert agents.__file__.startswith(sys.argv[1]), agents.__file__


def every_path(world, team, seed, expected="compiled"):
    auto, env = simulate(world, team, seed)
    assert auto.path == expected, (team, auto.path, auto.path_note)
    for path in ("compiled", "batched", "per_robot"):
        if path == "compiled" and expected != "compiled":
            continue
        other, _ = simulate(world, team, seed, path=path)
        assert other == auto, (team, path)
        assert other.path == path
    return auto, env
"""

FIRST = PATHS + textwrap.dedent(
    """
    from numba import njit
    from stigmergy.constants import Motion
    from stigmergy.fixtures import world_from_ascii
    from stigmergy.sensor_table import OBSERVATION_KEYS, observation_table

    SMALL = dict(width=16, height=16, n_type_a=3, n_type_b=1, n_obstacles=0, goal_length=4,
                 max_cycles=1500)

    # Your own robot: compiled on every path, marking its way, its parameters checked.
    record, env = every_path(dict(SMALL, n_robots=6, max_cycles=400), "wanderer:Wanderer", 2)
    labels = set().union(*(robot.behaviours for robot in record.robots))
    assert labels == {"go", "turn", "mark"}, labels
    assert env.pheromone_fields().sum() > 0  # the marks
    try:
        agents.make("wanderer:Wanderer", mark_every=0)
    except ValueError as error:
        assert str(error).startswith("mark_every=0: must be >= 1"), error
    else:
        raise AssertionError("mark_every=0 was accepted")

    # The hooks replaced: it marks its way home and looks round after each delivery.
    record, env = every_path(dict(SMALL, n_robots=1), "marking:Marking", 2)
    assert record.completed and record.delivered == 3
    looks = record.robots[0].behaviours.get("look around", 0)
    # up to 8 turns after every delivery but the one that ends the episode (a grab on the
    # way cuts a look round short)
    assert 0 < looks <= 8 * (record.delivered - 1), (looks, record.delivered)
    assert env.pheromone_fields().sum() > 0
    plain, plain_env = simulate(dict(SMALL, n_robots=1), "reactive", 2)
    assert plain_env.pheromone_fields().sum() == 0 and not plain.robots[0].behaviours.get(
        "look around")

    # The new control: no look round at a trail's end, and nothing else changed.
    assert "no_look_round" in agents.CONTROLS
    crowd = dict(SMALL, n_robots=8, layout="clustered", n_type_a=12, n_clusters=2)
    control, _ = every_path(crowd, "no_look_round", 3)
    full, _ = every_path(crowd, "stigmergic", 3)
    assert not any(r.behaviours.get("look around") for r in control.robots)
    assert any(r.behaviours.get("look around") for r in full.robots)

    # The sensor and the counter: both engines agree, every path reads them.
    config, layout = world_from_ascii('''
        #########
        #01.....#
        #a....2.#
        #AA...BB#
        #########
    ''')
    envs = [stigmergy.parallel_env(config=config, world=layout, engine=engine, max_cycles=80)
            for engine in ("fast", "reference")]
    space = envs[0].observation_space("robot_0")["neighbours"]
    assert space.shape == (1,) and space.dtype == np.int64 and space.high[0] == 8
    assert OBSERVATION_KEYS[-1] == "neighbours" and "``neighbours``" in observation_table()
    first = [env.reset(seed=1)[0] for env in envs]
    for observations in first:
        assert [observations[f"robot_{i}"]["neighbours"][0] for i in range(3)] == [1, 1, 0]
    rng = np.random.default_rng(1)
    empty = np.zeros(3, dtype=np.int64)
    while envs[0].agents:
        actions = {agent: int(rng.choice([0, 1, 2, 4, 4])) for agent in envs[0].agents}
        loads = [envs[0].world.state.robot_load[i] for i in range(3)]
        lying = [envs[0].world.state.resource_at[tuple(envs[0].world.state.robot_pos[i])]
                 for i in range(3)]
        empty += [actions[f"robot_{i}"] == Motion.GRAB and not (loads[i] < 0 <= lying[i])
                  for i in range(3)]
        (obs_f, *rest_f), (obs_r, *rest_r) = (env.step(dict(actions)) for env in envs)
        for robot in obs_f:
            assert obs_f[robot]["neighbours"] == obs_r[robot]["neighbours"]
        assert rest_f == rest_r  # rewards, ends and infos, the new counter included
        assert [rest_f[3][f"robot_{i}"]["empty_grabs"] for i in range(3)] == empty.tolist()
    assert empty.sum() > 10
    record, _ = every_path(dict(SMALL, n_robots=3), "reactive", 3)
    assert "empty_grabs" in record.robots[0].counters

    # For the second run: a stigmergic team whose look rounds the one-rule walk changes.
    record, _ = simulate(crowd, "stigmergic", 3)
    looks = [r.behaviours.get("look around", 0) for r in record.robots]
    print(json.dumps({"looks": looks, "steps": record.steps}))
    """
)

SECOND = PATHS + textwrap.dedent(
    """
    before = json.loads(sys.argv[2])
    SMALL = dict(width=16, height=16, n_type_a=3, n_type_b=1, n_obstacles=0, goal_length=4,
                 max_cycles=1500)
    crowd = dict(SMALL, n_robots=8, layout="clustered", n_type_a=12, n_clusters=2)
    record, _ = every_path(crowd, "stigmergic", 3)
    looks = [r.behaviours.get("look around", 0) for r in record.robots]
    assert (looks, record.steps) != (before["looks"], before["steps"]), "stale compiled code"
    # the first look rounds are now full turns: 8 turns, not 6, where one ran whole
    assert any(count % 8 == 0 and count for count in looks), looks
    print("ok")
    """
)


@pytest.fixture(scope="module")
def copy(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("extended")
    for package in ("stigmergy", "agents", "experiments"):
        shutil.copytree(ROOT / package, root / package,
                        ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    return root


def test_every_walk_runs_on_every_path_and_a_rule_edit_recompiles(copy):
    for title in WALKS:
        if title != RULE:
            apply(title, copy)
    before = run_check(FIRST, copy).strip().splitlines()[-1]
    apply(RULE, copy)
    assert run_check(SECOND, copy, before).strip().endswith("ok")
