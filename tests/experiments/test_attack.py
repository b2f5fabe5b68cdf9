"""Bad input from a user, tried as an attacker would: every case ends with exit status 2
(a refusal) or 1 (an episode failed), one line on stderr naming the bad thing, and no
traceback — through the command line, in this process.

The cases are kept as data so that new ones are one line each; the faults (killed
workers, signals, damaged caches and stores, hung policies) have tests of their own
(tests/experiments/studies/, tests/stigmergy/test_jit_cache.py).
"""

from __future__ import annotations

import textwrap

import pytest

from experiments.cli import main

#: Modules a user might write, placed on the path of the run.
MODULES = {
    "broken_syntax.py": "def act(self, observation)\n    return 0\n",
    "raises_on_import.py": "raise RuntimeError('this module cannot be imported')\n",
    "odd_policies.py": textwrap.dedent(
        """
        import numpy as np
        from agents import Policy


        class Stringy(Policy):
            name = "stringy"
            def act(self, observation):
                return "forward"


        class Nothing(Policy):
            name = "nothing"
            def act(self, observation):
                return None


        class Fractional(Policy):
            name = "fractional"
            def act(self, observation):
                return 1.5


        class Vector(Policy):
            name = "vector"
            def act(self, observation):
                return np.array([1, 2, 3])


        class Huge(Policy):
            name = "huge"
            def act(self, observation):
                return 2**70


        class Boolean(Policy):
            name = "boolean"
            def act(self, observation):
                return True


        class BadReset(Policy):
            name = "bad_reset"
            def on_reset(self):
                raise KeyError("no such sensor")
            def act(self, observation):
                return 0


        class Recursive(Policy):
            name = "recursive"
            def act(self, observation):
                return self.act(observation)


        class Exits(Policy):
            name = "exits"
            def act(self, observation):
                raise SystemExit("bye")


        class NotAPolicy:
            pass


        class Unbuildable(Policy):
            name = "unbuildable"
            def __init__(self, **params):
                raise RuntimeError("constructor fails")


        class BadLabel(Policy):
            name = "bad_label"
            class Label:
                def __str__(self):
                    raise RuntimeError("no text")
            def act(self, observation):
                self.behaviour = self.Label()
                return 0


        from agents import BatchPolicy


        class FloatCodes(BatchPolicy):
            name = "float_codes"
            behaviours = ("go",)
            def act_batch(self, observations):
                self.behaviour_codes = np.zeros(self.n_robots)
                return np.zeros(self.n_robots, dtype=np.int64)


        class ShortCodes(FloatCodes):
            name = "short_codes"
            def act_batch(self, observations):
                actions = super().act_batch(observations)
                self.behaviour_codes = np.zeros(0, dtype=np.int64)
                return actions
        """
    ),
    "exits_on_import.py": "import sys\nsys.exit(0)\n",
}

RUN = ["run", "--set", "max_cycles=30"]
BAD_COMMANDS = [
    ["run", "--set", "width=-1"], ["run", "--set", "width=abc"], ["run", "--set", "nosuch=1"],
    ["run", "--set", "width"], ["run", "--set", "=3"], ["run", "--team", "nosuch"],
    ["run", "--team", "nosuch.module:X"], ["run", "--team", "os:path"],
    ["run", "--team", "agents:make"], ["run", "--robots", "0"], ["run", "--robots", "-3"],
    ["run", "--robots", "abc"], ["run", "--robots", "100000"], ["run", "--seed", "-1"],
    ["run", "--seed", "abc"], ["run", "--param", "nosuch=1"],
    ["run", "--team", "reactive", "--param", "follow_ratio=abc"],
    ["run", "--team", "stigmergic", "--param", "pheromone_radius=0"], ["run", "--param", "x"],
    ["run", "--world", "/nonexistent.toml"], ["run", "--world", "/etc/passwd"],
    ["run", "--world", "/"], ["run", "--set", "n_type_a=100000"], ["run", "--set", "max_cycles=0"],
    ["run", "--set", "evaporation_rate=2"], ["run", "--set", "diffusion_rate=-0.5"],
    ["run", "--set", "layout=spiral"], ["run", "--set", "n_deposit_levels=0"],
    ["run", "--set", "pheromone_radius=-1"], ["run", "--set", "colour_noise=nan"],
    ["run", "--set", "thermal_noise=inf"], ["run", "--set", "width=2"],
    ["run", "--set", "goal_length=100"], ["run", "--set", "n_obstacles=1000"],
    ["run", "--set", "laser_range=0"], ["run", "--set", "pheromone_storage=cloud"],
    ["run", "--set", "collect_type_b=maybe"], ["run", "--team", ""], ["run", "--team", ":"],
    ["run", "--team", "agents.reactive:"], ["run", "--team", ":Class"],
    ["run", "--team", "broken_syntax:X"], ["run", "--team", "raises_on_import:X"],
    ["run", "--team", "odd_policies:NotAPolicy"], ["run", "--team", "odd_policies:Missing"],
    ["sweep", "/nonexistent.toml"], ["sweep", "/"], ["sweep", "/etc/hostname"],
    ["sweep", "spec.toml", "--workers", "0"], ["sweep", "spec.toml", "--max-episodes", "0"],
    ["sweep", "spec.toml", "--episode-time-limit", "-5"],
    ["sweep", "spec.toml", "--episode-time-limit", "abc"], ["sweep", "spec.toml", "--verify", "-1"],
    ["scale", "--teams", "0"], ["scale", "--teams", "abc"], ["scale", "--policies", "nosuch"],
    ["scale", "--replicates", "0"], ["scale", "--precision", "2"],
    ["scale", "--precision", "-0.1"], ["scale", "--max-cycles", "0"],
    ["scale", "--root-seed", "-1"], ["scale", "--set", "width=-5"], ["report", "/nonexistent"],
    ["report", "/etc/hostname"], ["report", "."], ["report", "empty"],
    ["bench", "--robots", "0"], ["nosuchcommand"], [],
    ["run", "--team", "exits_on_import:X"], ["run", "--team", "odd_policies:Unbuildable"],
    ["play", "--robots", "2", "--record", "film.gif", "--select", "9"],
    ["play", "--record", "film.gif", "--select", "-1"],
    ["play", "--record", "film.gif", "--start", "-1"],
    ["play", "--record", "film.gif", "--fps", "nan"],
    ["scale", "--teams", "1", "--scheduler", "not an address"],
]  # fmt: skip
#: Policies that return what is not an action, or fail: the episode fails in one line.
BAD_POLICIES = ["Stringy", "Nothing", "Fractional", "Vector", "Huge", "Boolean", "BadReset",
                "Recursive", "Exits", "BadLabel", "FloatCodes", "ShortCodes"]  # fmt: skip
#: Spec files that are wrong: (a change of GOOD_SPEC, what the message must name).
GOOD_SPEC = 'name = "attack"\nreplicates = 2\nteam = "random"\n[world]\nwidth = 12\nheight = 12\n'
BAD_SPECS = [
    'name = 5\nteam = "random"\n', 'name = "a"\nteam = 5\n', 'name = "a"\nworld = "big"\n',
    'name = "a"\nteam = "random"\nreplicates = "ten"\n', 'name = "a"\nteam = "random"\n'
    "replicates = -1\n", 'name = "a"\nteam = "random"\nroot_seed = -1\n',
    'name = "a"\nteam = "random"\nmetric = "speed"\n',
    'name = "a"\nteam = "random"\nbaseline = { n_robots = 3 }\n',
    'name = "a"\nteam = "random"\n[grid]\nn_robots = 4\n',
    'name = "a"\nteam = "random"\n[grid]\nn_robots = [{ a = 1 }]\n',
    'name = "a"\nteam = "random"\n[grid]\nn_robots = [2, 2.0]\n',
    'name = "a"\nteam = "random"\nvariants = []\n',
    'name = "a"\nteam = "random"\n[[variants]]\nname = "x"\nsize = 3\n',
    'name = "a"\nteam = "random"\n[[variants]]\nteam = "random"\n',
    'name = "a"\nteam = "random"\n[per_robot]\nn_type_a = "many"\n',
    'name = "a"\nteam = "random"\nepisode_time_limit = -1\n',
    'name = "a"\nteam = "random"\nreference = "x"\n', 'name = "a"\nteam = ["random", 5]\n',
    '\xff\xfe not text', 'name = "a"\nteam = { policy = "random", nosuch = 1 }\n',
    'name = "a"\nteam = "random"\n[grid]\npolicy = [1, 2]\n',
    'name = "a"\nteam = "random"\n[[variants]]\nname = "v"\nworld = [["width", 20]]\n',
    'name = "a"\nteam = 5\n[grid]\n"team.x" = [1, 2]\n',
    'name = "a"\nteam = "random"\n[per_robot]\nn_type_a = 1e308\n',
]  # fmt: skip


@pytest.fixture
def place(tmp_path, monkeypatch):
    for name, text in MODULES.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    (tmp_path / "spec.toml").write_text(GOOD_SPEC, encoding="utf-8")
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "results.sqlite").touch()  # a store with no tables
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    return tmp_path


def refused(argv, capsys, codes=(2,)) -> str:
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own refusals
        code = exit_.code
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code in codes, (code, err)
    assert "Traceback" not in err, err
    assert len(lines) == 1 or (len(lines) == 2 and lines[0].startswith("usage:")), err
    return lines[-1]


@pytest.mark.parametrize("argv", BAD_COMMANDS, ids=lambda argv: " ".join(argv) or "(none)")
def test_a_bad_command_is_refused_in_one_line(place, capsys, argv):
    line = refused(argv, capsys)
    command = argv[0] if argv and argv[0] in ("run", "sweep", "scale", "report", "play") else ""
    # argparse's top-level parser refuses unknown commands and options of its own
    assert line.startswith((f"stigmergy {command}: error: ", "stigmergy: error: ")), line


@pytest.mark.parametrize("policy", BAD_POLICIES)
def test_a_policy_returning_no_action_or_failing_is_one_line_naming_it(place, capsys, policy):
    line = refused([*RUN, "--team", f"odd_policies:{policy}"], capsys)
    assert line.startswith("stigmergy run: error: policy '"), line
    assert " of robot_0" in line, line


@pytest.mark.parametrize("text", BAD_SPECS, ids=range(len(BAD_SPECS)))
def test_a_bad_spec_is_refused_in_one_line_naming_the_file(place, capsys, text):
    (place / "bad.toml").write_bytes(text.encode("latin-1") if "\xff" in text else text.encode())
    line = refused(["sweep", "bad.toml", "--dry-run"], capsys)
    assert line.startswith("stigmergy sweep: error: bad.toml"), line


def test_there_are_more_than_sixty_bad_inputs():
    assert len(BAD_COMMANDS) + len(BAD_POLICIES) + len(BAD_SPECS) >= 60
