"""The custom policy of the policies page (docs/policies.md), taken from the page itself, runs
in a mixed team; the environment example of the README runs."""

import re
import sys
from pathlib import Path

import pytest

from experiments import run_episode

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
POLICIES = ROOT / "docs" / "policies.md"


def blocks(page):
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def readme_blocks():
    """The python blocks of the policies page, which the README's section became."""
    return blocks(POLICIES)


@pytest.fixture
def readme_policy_module(tmp_path, monkeypatch):
    source = next(block for block in readme_blocks() if "class Straight" in block)
    (tmp_path / "my_policies.py").write_text(source)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    sys.modules.pop("my_policies", None)


def test_readme_custom_policy_runs_beside_built_ins(readme_policy_module):
    run = next(block for block in readme_blocks() if "run_episode(" in block)
    assert '"my_policies:Straight"' in run
    record = run_episode(
        {"n_robots": 3, "max_cycles": 300},
        ["my_policies:Straight", "reactive", "stigmergic"],
        seed=1,
    )
    straight = record.robots[0]
    assert straight.moves > 0 and straight.turns > 0  # it went straight and turned at walls
    assert "forward" in straight.behaviours
    assert [r.policy["policy"] for r in record.robots][1:] == ["reactive", "stigmergic"]


def test_readme_environment_example_runs(capsys):
    block = next(block for block in blocks(README) if "stigmergy.parallel_env(" in block)
    exec(compile(block, "README.md", "exec"), {})
    printed = capsys.readouterr().out
    assert "moves" in printed and "#" in printed


def test_readme_custom_policy_runs_from_the_command_line(tmp_path, monkeypatch, capsys):
    from experiments.cli import main

    source = next(block for block in readme_blocks() if "class Straight" in block)
    (tmp_path / "my_policies.py").write_text(source)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    argv = ["run", "--team", "my_policies:Straight", "--team", "reactive", "--seed", "1",
            "--set", "max_cycles=200", "--json"]  # fmt: skip
    try:
        assert main(argv) == 0
    finally:
        sys.modules.pop("my_policies", None)
    out = capsys.readouterr().out
    assert '"my_policies:Straight"' in out and '"reactive"' in out
