"""Small worlds, studies and policies shared by the experiments' tests.

Importable as ``experiment_helpers`` (conftest puts this folder on ``sys.path`` and on
``PYTHONPATH`` for worker processes), so ``"experiment_helpers:FirstDrawPolicy"`` is a
policy spec that workers can import too.
"""

from __future__ import annotations

import os
import signal
import sys
import time
import uuid
from pathlib import Path

import numpy as np

from agents.base import Policy, PrivilegedPolicy

#: A 4×4 arena with one resource: random robots finish some episodes and not others.
TINY_WORLD = {
    "width": 4,
    "height": 4,
    "n_type_a": 1,
    "n_type_b": 0,
    "n_obstacles": 0,
    "goal_length": 2,
    "max_cycles": 400,
}

#: A 20×20 arena, few resources: episodes of a few hundred steps.
SMALL_WORLD = {
    "width": 20,
    "height": 20,
    "n_type_a": 3,
    "n_type_b": 2,
    "n_obstacles": 1,
    "goal_length": 4,
    "max_cycles": 300,
}


def tiny_study_table(**changes) -> dict:
    """A study of random teams of 1 and 2 robots on the tiny world, 3 seeds each."""
    table = {
        "name": "tiny",
        "root_seed": 11,
        "replicates": 3,
        "baseline": {"n_robots": 1},
        "world": dict(TINY_WORLD),
        "team": WANDER,
        "grid": {"n_robots": [1, 2]},
    }
    return table | changes


class StateReadingPolicy(PrivilegedPolicy):
    """Stays still and counts the robots it sees in the world state it is handed."""

    name = "state_reading"
    seen: list[int] = []

    def act(self, observation, state):
        self.behaviour = "look"
        StateReadingPolicy.seen.append(int(np.count_nonzero(state[3])))
        return 0  # STAY, no deposit


class FirstDrawPolicy(Policy):
    """Stays still and records the first number its generator draws."""

    name = "first_draw"
    draws: list[float] = []

    def reset(self, robot_id, observation_space, action_space, rng, knowledge):
        super().reset(robot_id, observation_space, action_space, rng, knowledge)
        FirstDrawPolicy.draws.append(float(rng.random()))

    def act(self, observation):
        self.behaviour = "still"
        return 0  # STAY, no deposit


class Wanderer(Policy):
    """Uniform random actions from the policy's generator, whatever the action space's form
    (tests do not depend on the built-in ``random`` policy's details)."""

    name = "wanderer"

    def act(self, observation):
        self.behaviour = "wander"
        n = getattr(self.action_space, "n", None)
        if n is not None:
            return int(self.rng.integers(int(n)))
        return self.rng.integers(self.action_space.nvec).astype(np.int64)


#: Policy spec of :class:`Wanderer`, importable in worker processes too.
WANDER = "experiment_helpers:Wanderer"


class Crasher(Policy):
    """Raises on its first step: an episode that cannot finish."""

    name = "crasher"

    def act(self, observation):
        raise RuntimeError("this policy always fails")


class Exiter(Policy):
    """Calls ``sys.exit(3)`` on its first step, as a script's policy might."""

    name = "exiter"

    def act(self, observation):
        sys.exit(3)


class Sleeper(Policy):
    """Takes 0.2 s a step from its fifth on: an episode that outlasts a short limit."""

    name = "sleeper"

    def act(self, observation):
        self.steps = getattr(self, "steps", 0) + 1
        if self.steps == 5 and os.environ.get("SLEEPER_STARTED"):
            Path(os.environ["SLEEPER_STARTED"]).touch()  # for a test that stops it
        if self.steps >= 5:
            time.sleep(0.2)
        return 0


class Stubborn(Policy):
    """Hangs in its first step and swallows whatever interrupts it."""

    name = "stubborn"

    def act(self, observation):
        while True:
            try:
                time.sleep(60)
            except BaseException:  # noqa: BLE001, S110 - the point of this policy
                pass


class GlobalRandom(Policy):
    """Draws its moves from numpy's global random state, not from its own generator."""

    name = "global_random"

    def act(self, observation):
        return int(np.random.randint(3))  # noqa: NPY002 - the mistake this policy makes


class InterruptingRunner:
    """A trial runner that runs ``before`` trials, then raises KeyboardInterrupt as Ctrl-C
    would in the coordinating process."""

    def __init__(self, before: int) -> None:
        self.before = before
        self.calls = 0

    def __call__(self, payload):
        from experiments.studies.execute import run_trial

        self.calls += 1
        if self.calls > self.before:
            raise KeyboardInterrupt
        return run_trial(payload)


#: A study whose episodes take about a tenth of a second: long enough to stop it part-way.
SLOW_SPEC = """
name = "resumable"
root_seed = 5
replicates = 8
team = "experiment_helpers:Wanderer"
baseline = { n_robots = 1 }

[world]
width = 20
height = 20
n_type_a = 3
n_type_b = 2
n_obstacles = 1
goal_length = 4
max_cycles = 300

[grid]
n_robots = [1, 2, 3, 4]
"""


def stored_count(database) -> int:
    """Episodes committed in a results database, read through a connection of its own."""
    import sqlite3

    if not database.exists():
        return 0
    db = sqlite3.connect(f"file:{database}?mode=ro", uri=True, timeout=10)
    try:
        return db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
    except sqlite3.OperationalError:  # the schema is not written yet
        return 0
    finally:
        db.close()


def finished_at(database) -> dict[str, str]:
    import sqlite3

    db = sqlite3.connect(f"file:{database}?mode=ro", uri=True, timeout=10)
    try:
        return dict(db.execute("SELECT key, finished_at FROM episodes").fetchall())
    finally:
        db.close()


class Sitter(Policy):
    """Never moves: every episode is truncated."""

    name = "sitter"

    def act(self, observation):
        self.behaviour = "sit"
        return 0


#: Environment variable naming the folder of :class:`Gated`'s gate (unset: never blocks).
GATE = "STIGMERGY_TEST_GATE"


class Gated(Wanderer):
    """A Wanderer whose episodes stop, one of them, at a gate: a barrier that holds a
    sweep at a known point, so that a kill lands there and nowhere else.

    With ``$STIGMERGY_TEST_GATE`` set to a folder holding a file ``after`` (a number K),
    the episode that starts after K others waits at reset until a file ``open`` appears
    there (two minutes at most); it announces itself with a file ``held`` that holds its
    process id. Every other
    episode — and every episode without the variable — runs as a Wanderer, so records
    do not depend on the gate.
    """

    name = "gated"

    def reset(self, robot_id, observation_space, action_space, rng, knowledge):
        super().reset(robot_id, observation_space, action_space, rng, knowledge)
        folder = os.environ.get(GATE)
        if not folder or robot_id != "robot_0":
            return
        gate = Path(folder)
        started = gate / f"started-{uuid.uuid4().hex}"
        started.touch()
        if len(list(gate.glob("started-*"))) <= int((gate / "after").read_text()):
            return
        try:
            held = os.open(gate / "held", os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return  # another episode holds the gate
        os.write(held, str(os.getpid()).encode())  # the process that holds it
        os.close(held)
        deadline = time.monotonic() + 120
        while not (gate / "open").exists() and time.monotonic() < deadline:
            time.sleep(0.02)


class KillingRunner:
    """A trial runner that SIGKILLs its own worker process on the episode ``key``:
    the first ``times`` times it is run (counted in files under ``folder``)."""

    def __init__(self, key: str, folder, times: int) -> None:
        self.key, self.folder, self.times = key, str(folder), times

    def __call__(self, payload):
        from experiments.studies.execute import run_trial

        if payload["key"] == self.key:
            runs = len(list(Path(self.folder).glob("run-*")))
            if runs < self.times:
                (Path(self.folder) / f"run-{runs}").touch()
                os.kill(os.getpid(), signal.SIGKILL)
        return run_trial(payload)


#: Environment variable naming the file where :class:`Counted` logs its episodes.
EPISODE_LOG = "STIGMERGY_TEST_EPISODES"


class Counted(Wanderer):
    """A Wanderer that appends one line to ``$STIGMERGY_TEST_EPISODES`` per episode it
    starts (at robot_0's reset): how often each episode was computed, across processes."""

    name = "counted"

    def reset(self, robot_id, observation_space, action_space, rng, knowledge):
        super().reset(robot_id, observation_space, action_space, rng, knowledge)
        log = os.environ.get(EPISODE_LOG)
        if log and robot_id == "robot_0":
            with open(log, "a", encoding="utf-8") as handle:
                handle.write(f"{os.getpid()}\n")


def within(seconds, call):
    """``call()``'s result, failing the test if it has not returned in ``seconds`` (the
    call goes on in a daemon thread: a hang fails the test instead of stalling the suite)."""
    import threading

    outcome = {}
    thread = threading.Thread(target=lambda: outcome.update(value=call()), daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"still running after {seconds} s"
    return outcome["value"]


class OutOfRange(Policy):
    """Returns an action outside the action space on its first step."""

    name = "out_of_range"

    def act(self, observation):
        return 999
