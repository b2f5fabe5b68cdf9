"""Faults in a user's code, tried as an attacker would: a policy that raises what is not
an Exception, ends or crashes its process, or returns an error without a message. Each
fails its episodes in one line per episode naming what happened, the sweep goes on to
its end, and no traceback reaches the terminal — on local workers and in this process.

The other faults (signals, hung and non-reproducible policies, damaged caches, stores
and Dask clusters) have tests of their own: tests/experiments/studies/ and
tests/stigmergy/test_jit_cache.py.
"""

from __future__ import annotations

import textwrap

import pytest

from experiments.cli import main

FAULTY = textwrap.dedent(
    """
    import ctypes
    import os
    import signal

    from agents import Policy


    class Faulty(Policy):
        fault = None

        def act(self, observation):
            self.fault()
            return 0


    def raising(kind):
        def fault():
            raise kind
        return fault


    class KeyboardInterrupting(Faulty):
        name = "keyboard_interrupting"
        fault = staticmethod(raising(KeyboardInterrupt))


    class GeneratorExiting(Faulty):
        name = "generator_exiting"
        fault = staticmethod(raising(GeneratorExit))


    class OutOfMemory(Faulty):
        name = "out_of_memory"
        fault = staticmethod(raising(MemoryError))


    class Exiting(Faulty):
        name = "exiting"
        fault = staticmethod(raising(SystemExit(3)))


    class Segfaulting(Faulty):
        name = "segfaulting"
        fault = staticmethod(lambda: ctypes.string_at(0))


    class Quitting(Faulty):
        name = "quitting"
        fault = staticmethod(lambda: os._exit(0))


    class SelfKilling(Faulty):
        name = "self_killing"
        fault = staticmethod(lambda: os.kill(os.getpid(), signal.SIGKILL))


    class Aborting(Faulty):
        name = "aborting"
        fault = staticmethod(os.abort)
    """
)
SPEC = """
name = "faults"
replicates = 2
team = "random"
[world]
width = 10
height = 10
n_type_a = 1
n_type_b = 0
n_obstacles = 0
goal_length = 3
max_cycles = 40
"""
#: Policy → what each of its failure lines says after "failed: ", in this process or on
#: local workers (``workers``: the faults that end a process are tried on workers only).
RAISES = {
    "KeyboardInterrupting": "PolicyError: policy 'keyboard_interrupting' of robot_0 at step 1: "
    "KeyboardInterrupt (faulty.py:",
    "GeneratorExiting": "PolicyError: policy 'generator_exiting' of robot_0 at step 1: "
    "GeneratorExit (faulty.py:",
    "OutOfMemory": "PolicyError: policy 'out_of_memory' of robot_0 at step 1: MemoryError "
    "(faulty.py:",
    "Exiting": "PolicyError: policy 'exiting' of robot_0 at step 1: SystemExit: 3 (faulty.py:",
}
CRASHES = {
    "Segfaulting": "its worker process died (killed by SIGSEGV) each of the 2 times it ran",
    "Quitting": "its worker process died (exit code 0) each of the 2 times it ran",
    "SelfKilling": "its worker process died (killed by SIGKILL, perhaps out of memory) each "
    "of the 2 times it ran",
    "Aborting": "its worker process died (killed by SIGABRT) each of the 2 times it ran",
}


@pytest.mark.parametrize(
    ("workers", "faults"), [(1, RAISES), (2, RAISES | CRASHES)], ids=["in-process", "workers"]
)
def test_a_faulty_policy_fails_its_episodes_in_one_line_each(
    tmp_path, monkeypatch, capfd, workers, faults
):
    variants = "".join(
        f'[[variants]]\nname = "{policy}"\nteam = "faulty:{policy}"\n' for policy in faults
    )
    (tmp_path / "faulty.py").write_text(FAULTY, encoding="utf-8")
    (tmp_path / "spec.toml").write_text(SPEC + variants, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # for the worker processes
    monkeypatch.chdir(tmp_path)
    code = main(["sweep", "spec.toml", "--results", "r", "--no-snapshot", "--no-progress",
                 "--workers", str(workers), "--verify", "0"])  # fmt: skip
    out, err = capfd.readouterr()  # at the descriptors: what worker processes print too
    assert code == 1, err
    assert "Traceback" not in out + err, err
    failed = [line for line in err.splitlines() if " failed: " in line]
    assert len(failed) == 2 * len(faults), err  # each episode, once
    for policy, says in faults.items():
        mine = [line for line in failed if line.startswith(f"episode '{policy}' seed ")]
        assert len(mine) == 2, err
        assert all(line.split(" failed: ", 1)[1].startswith(says) for line in mine), err
    assert "tracebacks of the failed episodes: r/failures.log" in err


def test_there_are_a_dozen_faults_here():
    assert len(RAISES) * 2 + len(CRASHES) >= 12
