"""What the recorder and the keys need of an episode: :class:`PlaySession`.

The UI never runs policies itself: it is handed an object that advances the episode
one step at a time and lets robots be driven by hand (``experiments.episodes.session.Session``
is one). Any object with these members will do.
"""

from __future__ import annotations

from typing import Any, Protocol


class PlaySession(Protocol):
    """An episode advanced one :meth:`step` at a time, any robot drivable by hand.

    Attributes:
        env: The parallel env; its ``viewer`` draws the frames.
        seed: The episode seed, shown in films.
        steps: Steps taken so far.
        completed, truncated: How the episode ended, once it has.
        manual: Robots under manual control.
    """

    env: Any
    seed: int
    steps: int
    completed: bool
    truncated: bool
    manual: set[str]

    @property
    def done(self) -> bool:
        """The episode has ended (completed or truncated)."""
        ...

    @property
    def robots(self) -> list[str]:
        """Every robot id, in order."""
        ...

    def step(self) -> None:
        """Advance one step: policies act, manual robots take their next queued action."""
        ...

    def queue(self, robot_id: str, motion: int, deposit_level: int = 0) -> None:
        """Queue a manual action for ``robot_id``, taking control of it."""
        ...

    def take_control(self, robot_id: str) -> None:
        """Put ``robot_id`` under manual control from the next step on."""
        ...

    def release(self, robot_id: str) -> None:
        """Hand ``robot_id`` back to its policy."""
        ...
