"""The error an episode raises when a policy fails mid-episode, on every path."""

from __future__ import annotations

import signal
import threading
import traceback
from pathlib import Path
from typing import Any

from stigmergy.stepping import RefusedDecision

#: What a policy's code raises when it fails: any error, a call of ``sys.exit()`` too
#: (Ctrl-C, a KeyboardInterrupt, is left to stop the run: see :func:`failures`).
FAILURES = (Exception, SystemExit, GeneratorExit)


def failures() -> tuple[type[BaseException], ...]:
    """What counts as a policy's failure here and now (an ``except`` clause calls it as
    the exception passes): :data:`FAILURES`, and KeyboardInterrupt too unless a Ctrl-C
    can have raised it — so in a thread other than the main one, in a process that
    ignores SIGINT (a pool worker), and under :func:`ctrl_c` before any SIGINT arrived,
    a KeyboardInterrupt comes from the policy's own code."""
    handler = signal.getsignal(signal.SIGINT)
    if (
        threading.current_thread() is not threading.main_thread()
        or handler is signal.SIG_IGN
        or (handler is ctrl_c and not _ctrl_c_arrived)
    ):
        return (*FAILURES, KeyboardInterrupt)
    return FAILURES


_ctrl_c_arrived = False


def ctrl_c(number: int, frame: Any) -> None:
    """Python's SIGINT handler, which also notes that a Ctrl-C arrived (:func:`failures`)."""
    global _ctrl_c_arrived
    _ctrl_c_arrived = True
    raise KeyboardInterrupt


#: What a policy's reset raises to refuse its world or parameters: already one line, so
#: passed on as it is rather than named as a crash.
REFUSALS = (ValueError, TypeError)


class PolicyError(RuntimeError):
    """A policy raised, or returned an action the env refused, mid-episode (one line:
    the policy, its robot, the step and what went wrong; a refused decision reads the
    same on every path, :class:`stigmergy.stepping.RefusedDecision`).

    Attributes:
        policy: The policy's name.
        robot_id: The robot it drives.
        step: The step (1-based) whose action failed.
    """

    def __init__(self, policy: Any, robot_id: str, step: int | None, error: BaseException) -> None:
        name = getattr(policy, "name", "") or type(policy).__name__
        frames = traceback.extract_tb(error.__traceback__)
        where = f" ({Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
        detail = describe(error)
        if isinstance(error, RefusedDecision):  # the policy's output, not a crash in it
            where, detail = "", str(error)
        when = f" at step {step}" if step is not None else ""
        super().__init__(f"policy {name!r} of {robot_id}{when}: {detail}{where}")
        self.policy, self.robot_id, self.step = name, robot_id, step


def describe(error: BaseException) -> str:
    """``"Type: first line of the message"``, or ``"Type"`` for an error without one."""
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__
