"""Episodes on the batched path: each group of robots decides in one call per step.

The robots of a team are grouped by identical policy spec; a group whose policy has
a batched form (:func:`agents.batched`) is driven by one
:class:`~agents.batch.BatchPolicy`, and every other robot by one
:class:`~agents.batch.PerRobot` around its own per-robot policy. Each step the
groups read their rows of the world's observation batch and write their rows of
one ``(n,)`` action array, which the batched env (:mod:`stigmergy.batched`) steps
whole: no per-robot Python remains between the policies and the world.

When one batch policy drives every robot and offers a compiled step (``kernel()``
returning ``(act, state)``, the contract of :meth:`stigmergy.world.World.run`), the
whole episode runs in one compiled call of the world instead (:func:`compiled_step`
says whether it can, and why not).

Policies get the same generators (``policy_rng(seed, index)``), the same knowledge
and the same observations as on the per-robot path, and the world the same actions,
so the two paths leave equal records (a test holds them equal over whole episodes).
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba.core.errors import NumbaError

from agents.batch import PerRobot
from experiments.episodes.canonical import stable_hash
from experiments.episodes.policy_errors import REFUSALS, PolicyError, failures
from experiments.episodes.seeds import policy_rng
from stigmergy.constants import N_MOTIONS
from stigmergy.counters import COUNTERS
from stigmergy.jit_cache import is_dispatcher
from stigmergy.stepping import RefusedDecision, refusal

#: How :func:`experiments.episodes.episode.simulate` runs an episode: ``"auto"`` takes the
#: compiled loop (:meth:`stigmergy.world.World.run`) when the team offers one and the
#: world can run it, else the batched path when every robot's policy has a batched
#: form, else the per-robot one.
PATHS = ("auto", "compiled", "batched", "per_robot")
_log = logging.getLogger(__name__)


@dataclass
class Group:
    """Robots driven by one batch policy, and the steps they spent under each label.

    Attributes:
        indices: (k,) int64 robot indices, ascending.
        policy: Their batch policy.
        counts: (k, len(policy.behaviours)) int64 steps under each behaviour code.
    """

    indices: np.ndarray
    policy: Any
    counts: np.ndarray

    def count_behaviours(self) -> None:
        """One more step under each robot's current behaviour code."""
        width = len(self.policy.behaviours)
        if width > self.counts.shape[1]:  # the label table grew (PerRobot)
            grown = np.zeros((len(self.indices), width), dtype=np.int64)
            grown[:, : self.counts.shape[1]] = self.counts
            self.counts = grown
        self.counts[np.arange(len(self.indices)), self.policy.behaviour_codes] += 1

    def histograms(self) -> list[dict[str, int]]:
        """Each robot's steps per behaviour label, labels sorted."""
        table = self.policy.behaviours
        out = []
        for row in self.counts.tolist():
            histogram: dict[str, int] = {}
            for label, count in zip(table, row, strict=False):
                if count:
                    histogram[label] = histogram.get(label, 0) + count
            out.append(dict(sorted(histogram.items())))
        return out


def team_groups(specs: Sequence[Mapping[str, Any]]) -> tuple[list[Group], bool]:
    """The team's groups, and whether every robot has a batched form.

    Robots with the same spec share one batch policy when it has a batched form;
    all the others share one :class:`~agents.batch.PerRobot` of their own policies.
    """
    groups, _ = _groups(specs)
    return groups, not any(isinstance(g.policy, PerRobot) for g in groups)


def per_robot_reason(specs: Sequence[Mapping[str, Any]]) -> str:
    """Why a team runs one robot at a time ("" when every robot has a batched form): the
    policies that have none."""
    _, alone = _groups(specs)
    if not alone:
        return ""
    return (
        f"one robot at a time: {', '.join(sorted(alone))} has no batched or compiled form "
        "(a per-robot Policy; a CompiledPolicy runs compiled)"
    )


def _groups(specs: Sequence[Mapping[str, Any]]) -> tuple[list[Group], set[str]]:
    """The groups, and the names of the policies that have no batched form."""
    import agents

    by_spec: dict[str, list[int]] = {}
    for index, spec in enumerate(specs):
        by_spec.setdefault(stable_hash(spec), []).append(index)
    groups, rest, alone = [], [], set()
    for indices in by_spec.values():
        batch = agents.batched(specs[indices[0]])
        if batch is None:
            rest.extend(indices)
            alone.add(repr(specs[indices[0]]["policy"]))
        else:
            groups.append(_group(indices, batch))
    if rest:
        rest.sort()
        groups.append(_group(rest, agents.PerRobot([agents.make(specs[i]) for i in rest])))
    return groups, alone


def _group(indices: list[int], policy: Any) -> Group:
    return Group(np.asarray(indices, dtype=np.int64), policy, np.zeros((len(indices), 0), np.int64))


def reset_groups(groups: Sequence[Group], env: Any, seed: int, info: Mapping) -> None:
    """Reset every group's policy for its robots, as the per-robot path resets each.

    Args:
        env: The batched env, just reset; ``info`` its reset info.
    """
    robots = env.possible_agents
    for group in groups:
        indices = group.indices.tolist()
        try:
            group.policy.reset(
                [robots[i] for i in indices],
                env.observation_space,
                env.action_space,
                [policy_rng(seed, i) for i in indices],
                [env.knowledge] * len(indices),
            )
        except REFUSALS:
            raise
        except failures() as error:  # a crash in the user's reset
            robot = _failing_robot(group, error, robots)
            raise PolicyError(_named(group.policy, robot), robot, None, error) from error
        group.counts = np.zeros((len(indices), len(group.policy.behaviours)), dtype=np.int64)


def compiled_step(groups: Sequence[Group], env: Any) -> tuple[tuple[Any, tuple] | None, str]:
    """The team's compiled step ``(act, state)`` if the episode can run compiled, else
    None, and why not (empty when it can).

    It can when one batch policy, not privileged, drives every robot and offers
    ``kernel()``, and the world can run compiled
    (:meth:`stigmergy.world.World.run_unavailable`).
    """
    if len(groups) != 1:
        return None, "the team has no compiled step (one batch policy must drive every robot)"
    policy = groups[0].policy
    if getattr(policy, "privileged", False):
        return None, f"the team has no compiled step ({policy.name!r} reads the world's state)"
    offer = getattr(policy, "kernel", None)
    step = offer() if callable(offer) else None
    if step is None:
        return None, f"the team has no compiled step ({policy.name!r} offers no kernel())"
    check_kernel(policy, step)
    reason = env.world.run_unavailable()
    if reason is not None:
        return None, f"the world cannot run compiled: {reason}"
    return step, ""


def check_kernel(policy: Any, offered: Any) -> None:
    """Raise a one-line TypeError, naming the policy, unless ``offered`` meets the
    contract of a compiled step (:meth:`stigmergy.world.World.run`): ``(act, state)``
    with ``act`` a numba ``@njit`` function and ``state`` a tuple whose members are
    numpy arrays, numbers or tuples of them."""
    name = getattr(policy, "name", "") or type(policy).__name__
    if not (isinstance(offered, tuple) and len(offered) == 2):
        raise TypeError(f"policy {name!r}: kernel() must return (act, state), not "
                        f"{type(offered).__name__} {offered!r:.60}")  # fmt: skip
    act, state = offered
    if not is_dispatcher(act):
        what = getattr(act, "__qualname__", type(act).__name__)
        raise TypeError(f"policy {name!r}: kernel()'s act {what!r} is not a numba function: "
                        "decorate it with @numba.njit at module level")  # fmt: skip
    if not isinstance(state, tuple):
        raise TypeError(f"policy {name!r}: kernel()'s state must be a tuple of arrays, not "
                        f"{type(state).__name__}")  # fmt: skip
    bad = _unsupported_member(state)
    if bad is not None:
        raise TypeError(f"policy {name!r}: kernel()'s state holds {bad}; its members must be "
                        "numpy arrays, numbers or tuples of them")  # fmt: skip


def _unsupported_member(value: Any, where: str = "state") -> str | None:
    """Where ``value`` holds something a compiled step cannot take, and what; or None."""
    if isinstance(value, tuple):
        for k, member in enumerate(value):
            found = _unsupported_member(member, f"{where}[{k}]")
            if found is not None:
                return found
        return None
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            return f"an object array at {where}"
        return None
    if isinstance(value, bool | int | float | np.generic):
        return None
    return f"a {type(value).__name__} at {where}"


@dataclass
class BatchedRun:
    """What :func:`run_batched` leaves: the tally's fields and the last labels."""

    steps: int
    completed: bool
    truncated: bool
    deliveries: list[tuple[int, int, int]]
    counters: dict[str, dict[str, int]]
    behaviours: dict[str, dict[str, int]]
    labels: dict[str, str]
    policy_counters: dict[str, dict[str, int]]
    path: str = "batched"  # "compiled" or "batched"
    note: str = ""  # why not compiled


def run_batched(
    env: Any, groups: Sequence[Group], observations: Mapping, path: str = "batched"
) -> BatchedRun:
    """Run the episode of the batched ``env`` (just reset, with its first
    ``observations``) to its end.

    Args:
        path: ``"compiled"`` runs the whole loop compiled (the team and the world must
            offer it: :func:`compiled_step`), ``"auto"`` does when they can, and
            ``"batched"`` steps the env from Python with each group's ``act_batch``.

    Raises:
        PolicyError: a policy raised, or returned actions outside the action space.
        ValueError: ``"compiled"`` for a team or world that cannot run compiled.
    """
    if path in ("compiled", "auto"):
        step, reason = compiled_step(groups, env)
        if step is not None:
            return _run_compiled(env, groups[0], *step, observations)
        if path == "compiled":
            raise ValueError(f"path='compiled': {reason}")
        _log.info("the batched path, not the compiled loop: %s", reason)
    else:
        reason = "the batched path was asked for"
    robots = env.possible_agents
    n_actions = N_MOTIONS * env.config.n_deposit_levels
    actions = np.empty(len(robots), dtype=np.int64)
    privileged = any(group.policy.privileged for group in groups)
    batch, steps, completed, truncated = observations, 0, False, False
    while not (completed or truncated):
        steps += 1
        state = env.state() if privileged else None
        for group in groups:
            _decide(group, batch, state, actions, n_actions, robots, steps)
        level, motion = np.divmod(actions, N_MOTIONS)
        batch, _, terminated, cut_short, _ = env.advance(motion, level)
        completed, truncated = bool(terminated[0]), bool(cut_short[0])
    run = _summary(env, groups, steps, completed, truncated)
    run.note = reason
    return run


def _run_compiled(
    env: Any, group: Group, act: Any, state: tuple, observations: Mapping
) -> BatchedRun:
    """The episode in one compiled call of the world, the group's kernel deciding."""
    start = env.world.state.step
    policy = group.policy
    try:
        run = env.run(act, state, observations, group.counts, policy.behaviour_codes)
    except RefusedDecision as error:
        robot = env.possible_agents[int(group.indices[error.robot])]
        raise PolicyError(policy, robot, error.step, error) from None
    except NumbaError as error:
        name = getattr(policy, "name", "") or type(policy).__name__
        raise TypeError(f"policy {name!r}: its kernel does not compile in the episode loop "
                        f"(state = act(state, readings, actions, codes)): "
                        f"{_numba_reason(error)}") from error  # fmt: skip
    except ValueError:
        raise  # the world's own refusal, or one the kernel raised: already one line
    except failures() as error:  # raised in the compiled step: no robot or step to name
        raise PolicyError(policy, "its team (in the compiled step)", None, error) from error
    take = getattr(policy, "take_state", None)
    if callable(take):
        take(run.policy_state)  # the state the kernel's last step returned
    sync = getattr(policy, "sync_generators", None)
    if callable(sync):
        sync()  # the robots' generators, advanced as the kernel's copies were
    summary = _summary(env, [group], env.world.state.step - start, run.completed, run.truncated)
    summary.path = "compiled"
    return summary


def _numba_reason(error: BaseException) -> str:
    """The line of a numba error that says what is wrong (its first lines name the
    compiler's stage; colours stripped)."""
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", line).strip() for line in str(error).splitlines()]
    for line in lines:
        if line and not line.startswith(("Failed in", "During:", "File ", "^")):
            return line
    return lines[0] if lines else type(error).__name__


def _decide(
    group: Group, batch: Mapping, state: Any, actions: np.ndarray, n_actions: int,
    robots: Sequence[str], step: int,
) -> None:  # fmt: skip
    """Write ``group``'s actions into ``actions``, naming the robot of any failure."""
    policy, indices = group.policy, group.indices
    rows = batch if len(indices) == len(robots) else {k: v[indices] for k, v in batch.items()}
    try:
        chosen = policy.act_batch(rows, state) if policy.privileged else policy.act_batch(rows)
        chosen = np.asarray(chosen)
        # the policy's output, not a crash in it: named without a place in the code
        if chosen.shape != indices.shape or chosen.dtype.kind not in "iu":
            raise RefusedDecision(0, step, (
                f"act_batch returned {chosen.dtype} {chosen.shape}; needs ({len(indices)},) ints"
            ))  # fmt: skip
        codes, n_codes = np.asarray(policy.behaviour_codes), len(policy.behaviours)
        if codes.shape != indices.shape or codes.dtype.kind not in "iu":
            raise RefusedDecision(0, step, (
                f"behaviour_codes is {codes.dtype} {codes.shape}; needs ({len(indices)},) ints, "
                f"one code 0…{n_codes - 1} of behaviours per robot"
            ))  # fmt: skip
        policy.behaviour_codes = codes  # an array, whatever sequence it was given as
        bad = (chosen < 0) | (chosen >= n_actions) | (codes < 0) | (codes >= n_codes)
        if bad.any():
            row = int(np.argmax(bad))
            why = refusal(int(chosen[row]), int(codes[row]), n_actions, n_codes)
            raise RefusedDecision(row, step, str(why))
    except failures() as error:
        robot = _failing_robot(group, error, robots)
        raise PolicyError(_named(policy, robot), robot, step, error) from error
    actions[indices] = chosen
    group.count_behaviours()


def _failing_robot(group: Group, error: BaseException, robots: Sequence[str]) -> str:
    if isinstance(error, RefusedDecision):
        return robots[int(group.indices[error.robot])]
    current = getattr(group.policy, "current", "")
    return current or robots[int(group.indices[0])]


def _named(policy: Any, robot: str) -> Any:
    """The policy to name in an error: a PerRobot's own policy of ``robot``."""
    inner = getattr(policy, "policies", None)
    if inner is None:
        return policy
    return inner[policy.robot_ids.index(robot)]


def _summary(
    env: Any, groups: Sequence[Group], steps: int, completed: bool, truncated: bool
) -> BatchedRun:
    robots = env.possible_agents
    counters = {
        robot: dict(zip(COUNTERS, row, strict=True))
        for robot, row in zip(robots, env.world.state.counters.tolist(), strict=True)
    }
    behaviours: dict[str, dict[str, int]] = {}
    labels: dict[str, str] = {}
    policy_counters: dict[str, dict[str, int]] = {}
    for group in groups:
        ids = [robots[i] for i in group.indices.tolist()]
        behaviours.update(zip(ids, group.histograms(), strict=True))
        labels.update(zip(ids, group.policy.labels(), strict=True))
        policy_counters.update(zip(ids, counter_values(group.policy, len(ids)), strict=True))
    return BatchedRun(
        steps, bool(completed), bool(truncated), list(env.world.delivery_log), counters,
        {robot: behaviours[robot] for robot in robots}, {robot: labels[robot] for robot in robots},
        {robot: policy_counters[robot] for robot in robots},
    )  # fmt: skip


def counter_values(policy: Any, n: int) -> list[dict[str, int]]:
    """The policy's own counters (:attr:`agents.CompiledPolicy.counters`) of each of its
    ``n`` robots, by name; empty for a policy that declares none. A :class:`~agents.batch.
    PerRobot` group asks each robot's policy, a :class:`~agents.batch.OneRobot` its batch."""
    inner = getattr(policy, "policies", None)
    if inner is not None:
        return [counter_values(one, 1)[0] for one in inner]
    values = getattr(getattr(policy, "batch", policy), "counter_values", None)
    return values() if callable(values) else [{} for _ in range(n)]
