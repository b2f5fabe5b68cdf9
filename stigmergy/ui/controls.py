"""The keys of ``stigmergy play``: watching, stepping, selecting and driving robots.

:data:`KEYS` is the one table of bindings; the window's keys panel and ``--help``
are printed from it. :class:`Controls` applies a key (by its pygame name) to a
:class:`~stigmergy.ui.session.PlaySession` and its viewer; :func:`watch` is the
window's loop. Manual control is the paper's
manual control window: a motion key takes the selected robot over at once (its
policy pauses), ``m`` hands it back. While the run is paused, a motion key also
advances the world by one step, so a robot can be driven step by step while the
others follow their policies.
"""

from __future__ import annotations

import sys
import time
from typing import Any

from stigmergy.constants import Motion
from stigmergy.ui.session import PlaySession
from stigmergy.ui.viewer import import_pygame

#: (keys, what they do): keys are pygame key names, several separated by " / ".
KEYS: tuple[tuple[str, str], ...] = (
    ("space", "pause / resume"),
    ("n / .", "one step (while paused)"),
    ("+ / -", "faster / slower"),
    ("tab / shift+tab", "select next / previous robot"),
    ("0 … 9", "select robot by number; or click it"),
    ("o", "overlay: off / own field / all fields"),
    ("m", "take / hand back manual control"),
    ("up", "manual: forward"),
    ("left / right", "manual: turn left / right 45°"),
    ("down", "manual: wait a step"),
    ("g / d", "manual: grab / drop"),
    ("p", "manual: deposit pheromone here"),
    ("shift+motion", "manual: move and deposit"),
    ("q / escape", "quit"),
)

#: Steps per second the speed keys step through.
SPEEDS = (1, 2, 5, 10, 20, 50, 100, 250, 1000)
DEFAULT_SPEED = 10

_MOTION_KEYS = {
    "up": Motion.FORWARD,
    "left": Motion.TURN_LEFT,
    "right": Motion.TURN_RIGHT,
    "down": Motion.STAY,
    "g": Motion.GRAB,
    "d": Motion.DROP,
}
_OVERLAYS = ("off", "own", "all")
#: Frames per second of the window; the world steps at its own speed (see the keys).
WINDOW_FPS = 60


def keys_help() -> str:
    """The key table as aligned text, for ``--help``."""
    width = max(len(keys) for keys, _ in KEYS)
    return "\n".join(f"  {keys:<{width}}  {action}" for keys, action in KEYS)


class Controls:
    """What the keys do to a session and the viewer showing it.

    Args:
        session: The episode being watched.
        viewer: Its viewer (``session.env.viewer``), or None without a picture.
        speed: Steps per second to start at (rounded to one of :data:`SPEEDS`).
        paused: Start paused.

    Attributes:
        selected: Index of the selected robot.
        overlay: Overlay mode shown by the viewer.
        quit: Set by ``q`` / ``escape`` (or closing the window).
    """

    def __init__(
        self, session: PlaySession, viewer: Any = None, *, speed: float = DEFAULT_SPEED,
        paused: bool = False, overlay: str = "off", selected: int = 0,
    ) -> None:  # fmt: skip
        if overlay not in _OVERLAYS:
            raise ValueError(f"overlay={overlay!r}: must be one of {_OVERLAYS}")
        self.session = session
        self.viewer = viewer
        self.speed_index = min(range(len(SPEEDS)), key=lambda i: abs(SPEEDS[i] - speed))
        self.paused = paused
        self.overlay = overlay
        self.selected = selected % len(session.robots)
        self.quit = False
        self._debt = 0.0
        self.sync_viewer()

    @property
    def speed(self) -> int:
        return SPEEDS[self.speed_index]

    @property
    def selected_robot(self) -> str:
        return self.session.robots[self.selected]

    def key(self, name: str, shift: bool = False) -> None:
        """Apply the key called ``name`` (``pygame.key.name``); unknown keys are ignored."""
        name = name.lower()
        if name in ("q", "escape"):
            self.quit = True
        elif name == "space":
            self.paused = not self.paused
        elif name in ("n", "."):
            if self.paused:
                self.session.step()
        elif name in ("+", "=", "[+]"):
            self.speed_index = min(self.speed_index + 1, len(SPEEDS) - 1)
        elif name in ("-", "[-]"):
            self.speed_index = max(self.speed_index - 1, 0)
        elif name == "tab":
            self.select(self.selected + (-1 if shift else 1))
        elif len(name) == 1 and name.isdigit():
            if int(name) < len(self.session.robots):
                self.select(int(name))
        elif name == "o":
            self.overlay = _OVERLAYS[(_OVERLAYS.index(self.overlay) + 1) % len(_OVERLAYS)]
        elif name == "m":
            robot = self.selected_robot
            if robot in self.session.manual:
                self.session.release(robot)
            else:
                self.session.take_control(robot)
        elif name in _MOTION_KEYS:
            self._drive(_MOTION_KEYS[name], 1 if shift else 0)
        elif name == "p":
            self._drive(Motion.STAY, 1)
        self.sync_viewer()

    def select(self, index: int) -> None:
        self.selected = index % len(self.session.robots)
        self.sync_viewer()

    def select_cell(self, cell: tuple[int, int] | None) -> None:
        """Select the robot on grid cell ``cell`` (a mouse click), if there is one."""
        if cell is None:
            return
        positions = self.session.env.world.state.robot_pos.tolist()
        if list(cell) in positions:
            self.select(positions.index(list(cell)))

    def handle_event(self, event: Any) -> None:
        """Apply one pygame event: a key, a click on the map or closing the window."""
        pygame = import_pygame()
        if event.type == pygame.QUIT:
            self.quit = True
        elif event.type == pygame.KEYDOWN:
            self.key(pygame.key.name(event.key), shift=bool(event.mod & pygame.KMOD_SHIFT))
        elif event.type == pygame.MOUSEBUTTONDOWN and self.viewer is not None:
            self.select_cell(self.viewer.cell_at(*event.pos))

    def advance(self, elapsed: float, budget: float = 1 / 30) -> int:
        """Take the steps that ``elapsed`` seconds at :attr:`speed` are worth (none while
        paused), spending at most ``budget`` seconds; returns the steps taken."""
        if self.paused or self.session.done:
            self._debt = 0.0
            return 0
        self._debt = min(self._debt + elapsed * self.speed, self.speed)
        deadline = time.perf_counter() + budget
        taken = 0
        while self._debt >= 1 and not self.session.done and time.perf_counter() < deadline:
            self.session.step()
            self._debt -= 1
            taken += 1
        return taken

    def status(self) -> str:
        """One line for the viewer: running or paused, the speed, who is under manual control."""
        session = self.session
        if session.done:
            ending = "completed" if session.completed else "truncated"
            state = f"episode {ending} at step {session.steps}"
        else:
            state = f"{'paused' if self.paused else 'running'}, {self.speed} steps/s"
        manual = sorted(session.manual, key=session.robots.index)
        return state + (f"; manual: {', '.join(manual)}" if manual else "")

    def _drive(self, motion: int, deposit_level: int) -> None:
        self.session.queue(self.selected_robot, motion, deposit_level)
        if self.paused:
            self.session.step()

    def sync_viewer(self) -> None:
        """Show the selection, the overlay and :meth:`status` in the viewer."""
        if self.viewer is not None:
            self.viewer.selected = self.selected
            self.viewer.overlay = self.overlay
            self.viewer.note = self.status()


def watch(
    session: PlaySession, *, speed: float = DEFAULT_SPEED, paused: bool = False,
    overlay: str = "off", selected: int = 0,
) -> None:  # fmt: skip
    """The window's loop: read keys and clicks, step the world at its speed, draw.

    Args:
        session: An episode whose env renders ``"human"``.
        speed, paused, overlay, selected: As for :class:`Controls`.
    """
    pygame = import_pygame()
    viewer = session.env.viewer
    viewer.fps = WINDOW_FPS
    viewer.title = f"stigmergy play — seed {session.seed}"
    viewer.set_keys(KEYS)
    controls = Controls(
        session, viewer, speed=speed, paused=paused, overlay=overlay, selected=selected
    )
    last = time.perf_counter()
    while not controls.quit:
        session.env.render()  # draws, then pumps events; read them below
        for event in pygame.event.get():
            controls.handle_event(event)
        now = time.perf_counter()
        controls.advance(now - last)
        last = now
        controls.sync_viewer()
    print(f"left at step {session.steps}: {controls.status()}", file=sys.stderr)
