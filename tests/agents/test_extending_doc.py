"""docs/extending.md's subclass of reactive, taken from the document itself, runs in real
episodes and does what the document says it does."""

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from experiments.episodes.episode import simulate
from experiments.episodes.session import Session

DOC = Path(__file__).resolve().parents[2] / "docs" / "extending.md"
WORLD = dict(width=16, height=16, n_type_a=3, n_type_b=0, n_obstacles=0, goal_length=4,
             max_cycles=1500)  # fmt: skip


def section_blocks(title: str) -> list[str]:
    text = DOC.read_text()
    section = text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


@pytest.fixture
def marking_module(tmp_path, monkeypatch):
    source = next(b for b in section_blocks("A subclass of reactive") if "class Marking" in b)
    (tmp_path / "marking.py").write_text(source)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    sys.modules.pop("marking", None)


def test_the_documented_subclass_marks_its_way_home_and_looks_round(marking_module):
    session = Session(WORLD, "marking:Marking", seed=2)
    looks = 0
    try:
        while not session.done:
            session.step()
            looks += session.behaviours["robot_0"] == "look around"
        laid = np.asarray(session.env.pheromone_fields())[0]
    finally:
        session.close()
    policy = session.policies["robot_0"]
    assert session.completed and policy.deliveries >= 1
    # A full look round (8 turns) after every delivery, but the one that ends the episode.
    assert looks == 8 * policy.deliveries - policy._turns_left > 0
    assert laid.sum() > 0  # the trail home
    _, plain = simulate(WORLD, "reactive", seed=2)
    try:
        assert np.asarray(plain.pheromone_fields()).sum() == 0  # reactive lays nothing
    finally:
        plain.close()


def test_the_documented_run_works_beside_a_built_in(marking_module, capsys):
    run = next(b for b in section_blocks("A subclass of reactive") if "run_episode(" in b)
    assert '"marking:Marking"' in run
    exec(compile(run, "docs/extending.md", "exec"), {})
    completed, looked = capsys.readouterr().out.split()
    assert completed in ("True", "False") and looked != "None"


def test_a_bad_parameter_of_the_subclass_is_named(marking_module):
    import agents

    with pytest.raises(ValueError, match="look_turns=-1"):
        agents.make("marking:Marking", look_turns=-1)
