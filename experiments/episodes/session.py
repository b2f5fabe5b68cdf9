"""One episode advanced a step at a time, with any robot under manual control.

:class:`Session` is what ``stigmergy play`` watches and what recordings film. It
builds the team exactly as :func:`experiments.episodes.episode.simulate` does (the env reset
with the episode seed, policy ``i`` seeded with ``policy_rng(seed, i)``), so a session
left to its policies replays the very episode that ``stigmergy run`` records. A
robot taken under manual control follows the actions queued for it (one per step,
``STAY`` when the queue is empty) and goes back to its policy when released.

A policy that keeps state between steps (dead reckoning, say) would be lost after
its robot was driven by hand. If it has a method ``overridden(observation, action)``,
it is called instead of ``act`` on every manual step, with the action the robot
actually took, so that it can keep track.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import Any

from experiments.episodes.episode import make_policies, resolve_world, team_actions
from experiments.episodes.team import canonical_team
from stigmergy.constants import Motion, encode_action
from stigmergy.ui.recording import Recording, record

#: Status labels of manual actions, by motion id.
MANUAL_LABELS = ("wait", "forward", "turn left", "turn right", "grab", "drop")


class Session:
    """An episode of ``world`` played by ``team`` from ``seed``, one :meth:`step` at a time.

    Args:
        world: A ``ForagingConfig`` or a mapping of its parameters.
        team: A team spec (see :mod:`experiments.episodes.team`).
        seed: Episode seed.
        render_mode: Passed to the env (``"human"`` for a window, ``"rgb_array"`` to film).
        layout: A fixed :class:`~stigmergy.types.WorldLayout` (e.g. from
            :func:`stigmergy.fixtures.world_from_ascii`) instead of a generated world.

    Attributes:
        env: The parallel env, left in its current state.
        policies: ``robot_id → policy``.
        manual: Robots under manual control.
        behaviours: ``robot_id → label`` of the last step (a policy's ``behaviour``, or
            ``"manual: forward"`` and the like); also shown by the env's status panel.
        steps: Steps taken so far.
        completed, truncated: How the episode ended, once it has.
    """

    def __init__(
        self, world: Any, team: Any, seed: int, *, render_mode: str | None = None,
        layout: Any = None,
    ) -> None:  # fmt: skip
        import stigmergy

        config = resolve_world(world)
        self.specs = canonical_team(team, config.n_robots)
        self.seed = int(seed)
        self.env = stigmergy.parallel_env(config=config, render_mode=render_mode, world=layout)
        self.observations, infos = self.env.reset(seed=self.seed)
        self.infos = dict(infos)
        self.policies = make_policies(self.env, self.specs, self.seed)
        self.manual: set[str] = set()
        self.behaviours: dict[str, str] = {}
        self._queued: dict[str, deque[tuple[int, int]]] = {}
        self.steps = 0
        self.completed = self.truncated = False

    @property
    def done(self) -> bool:
        return self.completed or self.truncated

    @property
    def robots(self) -> list[str]:
        return list(self.env.possible_agents)

    def take_control(self, robot_id: str) -> None:
        """Put ``robot_id`` under manual control from the next step on."""
        self._check(robot_id)
        self.manual.add(robot_id)

    def release(self, robot_id: str) -> None:
        """Hand ``robot_id`` back to its policy; queued manual actions are dropped."""
        self.manual.discard(robot_id)
        self._queued.pop(robot_id, None)

    def queue(self, robot_id: str, motion: int, deposit_level: int = 0) -> None:
        """Queue a manual action for ``robot_id`` (taking control of it if need be)."""
        self.take_control(robot_id)
        level = min(int(deposit_level), self.env.config.n_deposit_levels - 1)
        self._queued.setdefault(robot_id, deque()).append((int(motion), level))

    def queued(self, robot_id: str) -> int:
        """Manual actions still waiting for ``robot_id``."""
        return len(self._queued.get(robot_id, ()))

    def step(self) -> None:
        """Advance one step: each policy acts, manual robots take their next queued action."""
        if self.done:
            return
        env = self.env
        manual = {r: self._manual_action(r) for r in env.agents if r in self.manual}
        actions, labels = team_actions(env, self.policies, self.observations, manual)
        env.annotate(labels)
        self.behaviours = labels
        self.observations, _, terminations, truncations, infos = env.step(actions)
        self.infos = dict(infos)
        self.steps += 1
        self.completed = any(terminations.values())
        self.truncated = not self.completed and any(truncations.values())

    def _manual_action(self, robot_id: str) -> tuple[int, str]:
        """The next queued action of a manual robot (``STAY`` when none), and its label."""
        queue = self._queued.get(robot_id)
        motion, level = queue.popleft() if queue else (Motion.STAY, 0)
        deposit = f", deposit {level}" if level else ""
        return encode_action(motion, level), f"manual: {MANUAL_LABELS[motion]}{deposit}"

    def close(self) -> None:
        self.env.close()

    def _check(self, robot_id: str) -> None:
        if robot_id not in self.env.possible_agents:
            raise KeyError(f"unknown robot {robot_id!r}")


def record_episode(world: Any, team: Any, seed: int, path: Path, **options: Any) -> Recording:
    """Film the episode of ``world``, ``team`` and ``seed`` (the one ``stigmergy run``
    records) from its start; ``options`` as for :func:`stigmergy.ui.recording.record`."""
    session = Session(world, team, seed, render_mode="rgb_array")
    try:
        return record(session, path, **options)
    finally:
        session.close()
