"""A sweep runs the first episode of each point twice and fails a policy whose two
records differ, naming it and why, without storing anything under its key."""

from __future__ import annotations

import tomllib

from experiment_helpers import TINY_WORLD, WANDER

from experiments.cli import main
from experiments.studies.execute import run_study
from experiments.studies.spec import build_study
from experiments.studies.store import ResultStore

SPEC = (
    f'name = "reproducible"\nreplicates = 3\nteam = "{WANDER}"\nbaseline = "good"\n'
    "[world]\n" + "\n".join(f"{k} = {v}" for k, v in (TINY_WORLD | {"max_cycles": 60}).items())
    + '\n[[variants]]\nname = "good"\n[[variants]]\nname = "bad"\n'
    'team = "experiment_helpers:GlobalRandom"\n'
)  # fmt: skip


def study():
    return build_study(tomllib.loads(SPEC), source="reproducible.toml")


def test_a_policy_drawing_from_the_global_state_is_named_and_not_stored(tmp_path):
    with ResultStore(tmp_path) as store:
        summary = run_study(study(), store, workers=1, progress=False)
        stored = store.records()
    assert summary.ran == 3 + 2 and len(summary.failures) == 1  # the bad point's first seed
    [failure] = summary.failures
    assert failure.label == "bad"
    assert "policy experiment_helpers:GlobalRandom is not reproducible: two runs of this " in (
        failure.message
    )
    assert "it draws from the global random state (np.random or random)" in failure.message
    assert "nothing was stored for it" in failure.message and "\n" not in failure.message
    bad = [trial for trial in study().trials() if trial.label == "bad"]
    assert bad[0].key not in stored and all(t.key in stored for t in bad[1:])


def test_a_reproducible_policy_passes_and_the_check_can_be_turned_off(tmp_path):
    with ResultStore(tmp_path / "checked") as store:
        checked = run_study(study(), store, workers=2, progress=False, verify=3)
    assert checked.ran == 3 and len(checked.failures) == 3  # every bad episode caught
    assert all(f.label == "bad" for f in checked.failures)
    with ResultStore(tmp_path / "unchecked") as store:
        unchecked = run_study(study(), store, workers=1, progress=False, verify=0)
    assert unchecked.ran == 6 and not unchecked.failures


def test_the_command_line_names_the_policy_in_one_line(tmp_path, capsys):
    spec = tmp_path / "reproducible.toml"
    spec.write_text(SPEC, encoding="utf-8")
    code = main(["sweep", str(spec), "--results", str(tmp_path / "out"), "--workers", "1",
                 "--no-snapshot"])  # fmt: skip
    assert code == 1
    err = capsys.readouterr().err
    [line] = [line for line in err.splitlines() if line.startswith("episode ")]
    assert "NotReproducible: policy experiment_helpers:GlobalRandom is not reproducible" in line
