"""Results are keyed by the code that made them: an edited policy re-runs, an unchanged one
is reused, and a policy's own fingerprint() covers the data it loads."""

import re
import textwrap

import pytest
from experiment_helpers import TINY_WORLD

from experiments.cli import main
from experiments.episodes import fingerprint

POLICY = """
from agents.base import Policy


class Still(Policy):
    name = "still"

    def act(self, observation):
        self.behaviour = "{label}"
        return 0
"""

LOADED = """
from pathlib import Path

from agents.base import Policy


class Loaded(Policy):
    name = "loaded"

    def __init__(self, model=""):
        super().__init__()
        self.model = model

    def fingerprint(self):
        return Path(self.model).read_text()

    def act(self, observation):
        self.behaviour = "still"
        return 0
"""


def sweep_spec(team: str) -> str:
    world = TINY_WORLD | {"max_cycles": 30}
    lines = "\n".join(f"{k} = {v}" for k, v in world.items())
    return textwrap.dedent(
        f"""
        name = "user-policy"
        root_seed = 3
        replicates = 2
        team = {team}
        [world]
        {lines}
        [grid]
        n_robots = [1, 2]
        """
    )


def sweep(spec, results, capsys) -> tuple[int, int]:
    """Run `stigmergy sweep` and return (episodes run, episodes already stored)."""
    assert main(["sweep", str(spec), "--results", str(results), "--workers", "1",
                 "--no-snapshot"]) == 0  # fmt: skip
    line = capsys.readouterr().out.splitlines()[0]
    ran, stored = re.search(r"(\d+) run, (\d+) already stored", line).groups()
    return int(ran), int(stored)


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    """A folder on sys.path where a test writes its policy module."""
    folder = tmp_path / "policies"
    folder.mkdir()
    monkeypatch.syspath_prepend(str(folder))
    return folder


def test_editing_a_user_policy_reruns_its_episodes(tmp_path, user_module, capsys):
    module = user_module / "user_still.py"
    module.write_text(POLICY.format(label="still"))
    spec = tmp_path / "spec.toml"
    spec.write_text(sweep_spec('"user_still:Still"'))
    results = tmp_path / "results"
    assert sweep(spec, results, capsys) == (4, 0)
    assert sweep(spec, results, capsys) == (0, 4)  # not edited: every episode reused
    module.write_text(POLICY.format(label="still, edited"))
    assert sweep(spec, results, capsys) == (4, 0)  # edited: every episode re-run
    assert sweep(spec, results, capsys) == (0, 4)


def test_a_policys_own_fingerprint_covers_the_data_it_loads(tmp_path, user_module, capsys):
    (user_module / "user_loaded.py").write_text(LOADED)
    model = tmp_path / "model.txt"
    model.write_text("weights 1")
    spec = tmp_path / "spec.toml"
    spec.write_text(sweep_spec(f'{{ policy = "user_loaded:Loaded", model = "{model}" }}'))
    results = tmp_path / "results"
    assert sweep(spec, results, capsys) == (4, 0)
    assert sweep(spec, results, capsys) == (0, 4)
    model.write_text("weights 2")
    assert sweep(spec, results, capsys) == (4, 0)


def test_builtin_policies_are_keyed_by_the_source_tree_they_run_from():
    # The tests run from a source tree (an editable install or a checkout on sys.path).
    assert fingerprint.runs_from_source()
    source = fingerprint.policy_fingerprint({"policy": "reactive"})["source"]
    assert source == fingerprint.project_source_fingerprint()
    assert fingerprint.policy_fingerprint({"policy": "reactive"})["data"] is None


def test_fingerprint_must_be_a_string(user_module):
    (user_module / "user_bad.py").write_text(
        LOADED.replace("return Path(self.model).read_text()", "return 42")
    )
    with pytest.raises(ValueError, match="fingerprint\\(\\) returned 42"):
        fingerprint.policy_fingerprint({"policy": "user_bad:Loaded"})


def test_the_report_lists_the_fingerprints(tmp_path, user_module, capsys):
    module = user_module / "user_listed.py"
    module.write_text(POLICY.format(label="still"))
    spec = tmp_path / "spec.toml"
    spec.write_text(sweep_spec('"user_listed:Still"'))
    sweep(spec, tmp_path / "results", capsys)
    report = (tmp_path / "results" / "report.md").read_text()
    expected = fingerprint.file_fingerprint(module)
    assert re.search(rf"\| user_listed:Still \| {expected} \| – \|", report)
