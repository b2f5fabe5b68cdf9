"""The paper's user interface (its §5 and Appendix B) as one pygame picture of panels.

The map of the arena sits on the left; on the right, top to bottom:

* **header** — the step, the deliveries so far, frames per second, the overlay;
* **compass** — the selected robot's heading on a dial, its moves and turns so far;
* **status** — one row per robot: its colour, the behaviour its policy reported
  (see ``env.annotate``) and what it carries;
* **legend** — the colours of the map, the robot symbols and the heat-map scale;
* **keys** — the key bindings, when the caller (``stigmergy play``) gives them.

The map follows the paper's figure 2: walls and obstacles black, type A green, type
B blue, goals teal. A robot is a disc of its own colour with a dark line towards its
heading, a square of its load's colour in its centre when it carries, and a dark
frame around its cell when it is the selected one. The pheromone overlay shows the
selected robot's own field or the sum of all fields as a logarithmic heat map
(:mod:`stigmergy.ui.heatmap`) over floor and goals, under resources and robots.

Everything is drawn onto an off-screen ``pygame.Surface``; :meth:`Viewer.frame`
returns it as an RGB array and :meth:`Viewer.show` copies it into a window, so a
recording sees exactly what a person sees. The viewer reads only the world state
and the labels it is given. pygame is imported on first use; without it a
``DependencyNotInstalled`` error says to ``pip install 'stigmergy[ui]'``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

from stigmergy.config import ForagingConfig
from stigmergy.constants import HEADING_NAMES, HEADINGS, Item
from stigmergy.counters import Counter
from stigmergy.pheromone import dense_field, summed_field
from stigmergy.render import (
    FLOOR_RGB,
    GOAL_A_RGB,
    GOAL_B_RGB,
    ITEM_RGB,
    SOLID_RGB,
    TYPE_A_RGB,
    TYPE_B_RGB,
    background_colours,
    resource_cells,
    robot_rgb,
)
from stigmergy.types import WorldState
from stigmergy.ui import heatmap

#: Overlay modes: none, the selected robot's own field, the sum of every robot's field.
OVERLAYS = ("off", "own", "all")
#: The colours of the map, as the legend names them.
LEGEND = (
    ("wall / obstacle", SOLID_RGB),
    ("floor", FLOOR_RGB),
    ("type A", TYPE_A_RGB),
    ("type B", TYPE_B_RGB),
    ("goal A", GOAL_A_RGB),
    ("goal B", GOAL_B_RGB),
)

PAD = 8  # px between panels
INSET = 6  # px between a panel's border and its text
LINE = 17  # px per line of text
SIDE_WIDTH = 320  # px, the column of panels right of the map
COMPASS_HEIGHT = 118
MAX_STATUS_ROWS = 12
BACKGROUND_RGB = (228, 228, 228)
PANEL_RGB = (250, 250, 250)
BORDER_RGB = (170, 170, 170)
TEXT_RGB = (25, 25, 25)
MUTED_RGB = (110, 110, 110)
HIGHLIGHT_RGB = (255, 236, 170)

Rect = tuple[int, int, int, int]  # x, y, width, height in pixels


def import_pygame() -> Any:
    """pygame, imported on demand, or an error that says how to install it."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as error:
        raise DependencyNotInstalled(
            "drawing the world needs pygame, which is not installed; "
            "run `pip install 'stigmergy[ui]'`"
        ) from error
    return pygame


def default_cell_px(config: ForagingConfig) -> int:
    """Pixels per cell so that the map is about 720 px on its longer side (6 to 32)."""
    return max(6, min(32, 720 // (max(config.width, config.height) + 2)))


class Viewer:
    """Draws a world state as the paper's panels; optionally shows it in a window.

    Args:
        config: The world's parameters (grid size, targets, pheromone scale).
        window: Open a window on the first :meth:`show` (``render_mode="human"``).
        fps: Frame rate :meth:`show` holds to (None: as fast as possible); shown in
            the header of off-screen frames, where it is the playback rate.
        cell_px: Pixels per cell; :func:`default_cell_px` if None.
        title: Caption of the window.

    Attributes:
        selected: Index of the robot whose compass, field and status are highlighted.
        overlay: One of :data:`OVERLAYS`.
        note: A line of text under the header (e.g. ``"paused"``).
        surface: The ``pygame.Surface`` everything is drawn on.
        map_rect: ``(x, y, width, height)`` of the map in the picture, in pixels.
        panels: ``name → (x, y, width, height)`` of each panel right of the map.
        legend_swatches: ``label → (x, y, width, height)`` of each colour in the legend.
    """

    def __init__(
        self,
        config: ForagingConfig,
        *,
        window: bool = False,
        fps: float | None = None,
        cell_px: int | None = None,
        title: str = "stigmergy",
    ) -> None:
        self._pygame = import_pygame()
        pygame = self._pygame
        pygame.font.init()
        self.config = config
        self.window = window
        self.fps = fps
        self.cell_px = int(cell_px or default_cell_px(config))
        self.title = title
        self.selected = 0
        self.overlay = "off"
        self.note = ""
        self.keys: tuple[tuple[str, str], ...] = ()
        self._font = pygame.font.Font(None, 19)
        self._small = pygame.font.Font(None, 17)
        self._clock = pygame.time.Clock()
        self._display: Any = None
        self._low, self._high = heatmap.scale_bounds(
            config.pheromone_floor, config.deposit_unit, config.n_deposit_levels
        )
        self._layout()

    # -- geometry ----------------------------------------------------------------

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the picture in pixels."""
        return self.surface.get_size()

    def cell_rect(self, row: int, col: int) -> Rect:
        """Pixel rectangle of grid cell (row, col), walls included in the grid."""
        c = self.cell_px
        x, y, _, _ = self.map_rect
        return x + col * c, y + row * c, c, c

    def cell_at(self, x: int, y: int) -> tuple[int, int] | None:
        """The grid cell under pixel (x, y), or None outside the map."""
        mx, my, mw, mh = self.map_rect
        if not (mx <= x < mx + mw and my <= y < my + mh):
            return None
        return (y - my) // self.cell_px, (x - mx) // self.cell_px

    def set_keys(self, keys: Sequence[tuple[str, str]]) -> None:
        """Show ``(keys, action)`` pairs in a keys panel (the picture grows to fit it)."""
        self.keys = tuple((str(k), str(a)) for k, a in keys)
        self._layout()

    def _layout(self) -> None:
        rows, cols = self.config.height + 2, self.config.width + 2
        c = self.cell_px
        self.map_rect: Rect = (PAD, PAD, cols * c, rows * c)
        status_rows = min(self.config.n_robots, MAX_STATUS_ROWS)
        status_rows += self.config.n_robots > MAX_STATUS_ROWS
        heights = {
            "header": 2 * INSET + 4 * LINE,
            "compass": COMPASS_HEIGHT,
            "status": 2 * INSET + LINE * (1 + status_rows),
            "legend": 2 * INSET + LINE * 8 + 4,
        }
        if self.keys:
            heights["keys"] = 2 * INSET + LINE * (1 + len(self.keys))
        x = PAD + cols * c + PAD
        y = PAD
        self.panels: dict[str, Rect] = {}
        for name, height in heights.items():
            self.panels[name] = (x, y, SIDE_WIDTH, height)
            y += height + PAD
        width = x + SIDE_WIDTH + PAD
        height = max(PAD + rows * c + PAD, y)
        self.legend_swatches: dict[str, Rect] = {}
        lx, ly, _, _ = self.panels["legend"]
        for i, (label, _) in enumerate(LEGEND):
            column, line = divmod(i, 3)
            top = ly + INSET + LINE * (1 + line)
            self.legend_swatches[label] = (lx + INSET + column * 150, top + 1, 14, 14)
        self.surface = self._pygame.Surface((width, height))

    # -- output --------------------------------------------------------------------

    def frame(self, state: WorldState, behaviours: Mapping[str, str] | None = None) -> np.ndarray:
        """The picture of ``state`` as an (height, width, 3) uint8 array."""
        self.draw(state, behaviours)
        width, height = self.size
        pixels = self._pygame.image.tobytes(self.surface, "RGB")  # row by row
        return np.frombuffer(pixels, dtype=np.uint8).reshape(height, width, 3).copy()

    def show(self, state: WorldState, behaviours: Mapping[str, str] | None = None) -> None:
        """Draw ``state`` into the window (opened on first use) and hold to :attr:`fps`."""
        pygame = self._pygame
        self.draw(state, behaviours)
        if self._display is None or self._display.get_size() != self.size:
            pygame.display.init()
            pygame.display.set_caption(self.title)
            self._display = pygame.display.set_mode(self.size)
        self._display.blit(self.surface, (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self.fps or 0)

    def close(self) -> None:
        """Close the window, if one is open."""
        if self._display is not None:
            self._pygame.display.quit()
            self._display = None

    # -- drawing -----------------------------------------------------------------

    def draw(self, state: WorldState, behaviours: Mapping[str, str] | None = None) -> None:
        """Draw every panel of ``state`` onto :attr:`surface`."""
        self.selected %= state.n_robots
        if self.overlay not in OVERLAYS:
            raise ValueError(f"overlay={self.overlay!r}: must be one of {OVERLAYS}")
        self.surface.fill(BACKGROUND_RGB)
        self._draw_map(state)
        self._draw_header(state)
        self._draw_compass(state)
        self._draw_status(state, behaviours or {})
        self._draw_legend()
        if self.keys:
            self._draw_keys()

    def overlay_field(self, state: WorldState) -> np.ndarray | None:
        """(H, W) pheromone shown under the current overlay, None when it is off."""
        if self.overlay == "own":
            return dense_field(state.pheromone, self.selected % state.n_robots)
        if self.overlay == "all":
            return summed_field(state.pheromone)
        return None

    def map_pixels(self, state: WorldState) -> np.ndarray:
        """(H·cell_px, W·cell_px, 3) uint8 — cells, overlay and resources, robots excluded."""
        c = self.cell_px
        rim = background_colours(state)
        field = self.overlay_field(state)
        if field is not None:
            rim = heatmap.overlay(rim, field, self._low, self._high)
        # Goals and resources keep their own colour in the middle of their cell, so the
        # overlay tints only a rim around them and never hides what lies there.
        middle = rim.copy()
        middle[state.goal == Item.TYPE_A] = GOAL_A_RGB
        middle[state.goal == Item.TYPE_B] = GOAL_B_RGB
        kinds = resource_cells(state)
        middle[kinds == Item.TYPE_A] = TYPE_A_RGB
        middle[kinds == Item.TYPE_B] = TYPE_B_RGB
        rows, cols = state.solid.shape
        margin = max(1, c // 6)
        image = np.empty((rows, c, cols, c, 3), dtype=np.uint8)
        image[:] = rim[:, None, :, None, :]
        image[:, margin : c - margin, :, margin : c - margin] = middle[:, None, :, None, :]
        return image.reshape(rows * c, cols * c, 3)

    def _draw_map(self, state: WorldState) -> None:
        pygame = self._pygame
        x, y, _, _ = self.map_rect
        picture = pygame.surfarray.make_surface(self.map_pixels(state).transpose(1, 0, 2))
        self.surface.blit(picture, (x, y))
        carried = state.carried_type()
        for i, ((row, col), heading) in enumerate(
            zip(state.robot_pos.tolist(), state.robot_heading.tolist(), strict=True)
        ):
            left, top, c, _ = self.cell_rect(row, col)
            centre = (left + c / 2, top + c / 2)
            self._draw_robot(centre, c, robot_rgb(i), heading, int(carried[i]))
            if i == self.selected:
                pygame.draw.rect(self.surface, SOLID_RGB, (left, top, c, c), 1 + (c >= 10))

    def _draw_robot(
        self,
        centre: tuple[float, float],
        size: float,
        rgb: tuple[int, int, int],
        heading: int,
        carrying: int,
    ) -> None:
        """A disc with a line towards ``heading`` and, if it carries, a square of its load."""
        pygame = self._pygame
        radius = 0.45 * size
        pygame.draw.circle(self.surface, rgb, centre, radius)
        pygame.draw.circle(self.surface, SOLID_RGB, centre, radius, 1 + (size >= 24))
        d_row, d_col = HEADINGS[heading]
        norm = math.hypot(d_row, d_col)
        reach = size / 2 - 1  # to the cell's edge, not into the next cell
        tip = (centre[0] + d_col / norm * reach, centre[1] + d_row / norm * reach)
        pygame.draw.line(self.surface, SOLID_RGB, centre, tip, max(2, round(size / 7)))
        if carrying:
            side = max(2, round(0.36 * size))
            square = pygame.Rect(0, 0, side, side)
            square.center = (round(centre[0]), round(centre[1]))
            pygame.draw.rect(self.surface, ITEM_RGB[Item(carrying)], square)
            if size >= 10:
                pygame.draw.rect(self.surface, FLOOR_RGB, square, 1)

    def _panel(self, name: str, title: str) -> tuple[int, int]:
        """Draw panel ``name``'s box and title; returns the (x, y) of its first line."""
        pygame = self._pygame
        x, y, w, h = self.panels[name]
        pygame.draw.rect(self.surface, PANEL_RGB, (x, y, w, h))
        pygame.draw.rect(self.surface, BORDER_RGB, (x, y, w, h), 1)
        if title:
            self._text(title, (x + INSET, y + INSET), MUTED_RGB, self._small)
            return x + INSET, y + INSET + LINE
        return x + INSET, y + INSET

    def _text(
        self,
        text: str,
        position: tuple[float, float],
        rgb: tuple[int, int, int] = TEXT_RGB,
        font: Any = None,
        max_width: int | None = None,
    ) -> int:
        """Blit one line of text; returns its width in pixels. Too long a line ends in '…'."""
        font = font or self._font
        if max_width is not None and font.size(text)[0] > max_width:
            while text and font.size(text + "…")[0] > max_width:
                text = text[:-1]
            text += "…"
        image = font.render(text, True, rgb)
        self.surface.blit(image, position)
        return image.get_width()

    def _draw_header(self, state: WorldState) -> None:
        x, y = self._panel("header", "")
        a, b = state.delivered(Item.TYPE_A), state.delivered(Item.TYPE_B)
        if self.window and self._display is not None:
            rate = f"{self._clock.get_fps():.1f} fps"
        else:
            rate = f"{self.fps:g} fps" if self.fps else ""
        overlay = {
            "off": "overlay off",
            "own": f"overlay: robot_{self.selected}'s pheromone",
            "all": "overlay: all robots' pheromone",
        }[self.overlay]
        lines = (
            f"step {state.step} of {self.config.max_cycles}",
            f"delivered {a + b} of {self.config.n_targets}   (A {a}, B {b})",
            f"{rate}   {overlay}" if rate else overlay,
            self.note,
        )
        for i, line in enumerate(lines):
            self._text(line, (x, y + i * LINE), max_width=SIDE_WIDTH - 2 * INSET)

    def _draw_compass(self, state: WorldState) -> None:
        pygame = self._pygame
        x, y = self._panel("compass", "compass")
        i = self.selected
        heading = int(state.robot_heading[i])
        radius = 38
        centre = (x + 6 + radius, y + 2 + radius)
        pygame.draw.circle(self.surface, FLOOR_RGB, centre, radius)
        pygame.draw.circle(self.surface, BORDER_RGB, centre, radius, 1)
        for h, name in enumerate(HEADING_NAMES):
            d_row, d_col = HEADINGS[h] / np.hypot(*HEADINGS[h])
            outer = (centre[0] + d_col * radius, centre[1] + d_row * radius)
            inner = (centre[0] + d_col * (radius - 5), centre[1] + d_row * (radius - 5))
            pygame.draw.line(self.surface, MUTED_RGB, inner, outer, 1)
            if len(name) == 1:
                label = self._small.render(name, True, MUTED_RGB)
                spot = (centre[0] + d_col * (radius - 13), centre[1] + d_row * (radius - 13))
                self.surface.blit(label, label.get_rect(center=spot))
        d_row, d_col = HEADINGS[heading] / np.hypot(*HEADINGS[heading])
        tip = (centre[0] + d_col * (radius - 4), centre[1] + d_row * (radius - 4))
        base = (centre[0] - d_col * 10, centre[1] - d_row * 10)
        pygame.draw.line(self.surface, robot_rgb(i), base, tip, 4)
        pygame.draw.circle(self.surface, SOLID_RGB, centre, 3)
        counters = state.counters[i]
        carried = int(state.carried_type()[i])
        text_x = x + 2 * radius + 24
        lines = (
            f"robot_{i}",
            f"heading {HEADING_NAMES[heading]} ({heading})",
            f"moves {int(counters[Counter.MOVES])}   turns {int(counters[Counter.TURNS])}",
            f"blocked moves {int(counters[Counter.BLOCKED_MOVES])}",
            f"carrying {_item_name(carried)}",
        )
        for n, line in enumerate(lines):
            rgb = robot_rgb(i) if n == 0 else TEXT_RGB
            self._text(line, (text_x, y + n * LINE), rgb)

    def _draw_status(self, state: WorldState, behaviours: Mapping[str, str]) -> None:
        pygame = self._pygame
        x, y = self._panel("status", "status: behaviour · carrying")
        n = state.n_robots
        shown = min(n, MAX_STATUS_ROWS)
        first = min(max(self.selected - shown // 2, 0), n - shown)
        carried = state.carried_type()
        for row, i in enumerate(range(first, first + shown)):
            top = y + row * LINE
            if i == self.selected:
                pygame.draw.rect(
                    self.surface, HIGHLIGHT_RGB, (x - 2, top - 1, SIDE_WIDTH - 8, LINE)
                )
            pygame.draw.rect(self.surface, robot_rgb(i), (x, top + 2, 11, 11))
            self._text(f"robot_{i}", (x + 16, top), font=self._small)
            label = behaviours.get(f"robot_{i}", "—")
            self._text(label, (x + 84, top), max_width=SIDE_WIDTH - 84 - 30)
            kind = int(carried[i])
            rgb = ITEM_RGB[Item(kind)] if kind else MUTED_RGB
            self._text("AB"[kind - 1] if kind else "–", (x + SIDE_WIDTH - 2 * INSET - 16, top), rgb)
        if n > shown:
            self._text(f"… {n - shown} more (select to scroll)", (x, y + shown * LINE), MUTED_RGB,
                       self._small)  # fmt: skip

    def _draw_legend(self) -> None:
        pygame = self._pygame
        x, y = self._panel("legend", "legend")
        for label, rgb in LEGEND:
            sx, sy, sw, sh = self.legend_swatches[label]
            pygame.draw.rect(self.surface, rgb, (sx, sy, sw, sh))
            pygame.draw.rect(self.surface, BORDER_RGB, (sx - 1, sy - 1, sw + 2, sh + 2), 1)
            self._text(label, (sx + sw + 6, sy - 1), font=self._small)
        top = y + 3 * LINE + 2
        symbols = (
            ("robot; the line points where it heads", 0, None),
            ("a robot carrying type A", Item.TYPE_A, None),
            ("selected robot (framed)", 0, "framed"),
        )
        for n, (label, carrying, frame) in enumerate(symbols):
            centre = (x + 8, top + n * LINE + 8)
            self._draw_robot(centre, 16, robot_rgb(0), 2, int(carrying))
            if frame:
                pygame.draw.rect(self.surface, SOLID_RGB, (x, top + n * LINE, 16, 16), 1)
            self._text(label, (x + 24, top + n * LINE), font=self._small)
        bar_top = top + 3 * LINE + 2
        bar = heatmap.colour_bar(140)
        for i, rgb in enumerate(bar.tolist()):
            pygame.draw.line(self.surface, rgb, (x + i, bar_top), (x + i, bar_top + 12))
        pygame.draw.rect(self.surface, BORDER_RGB, (x - 1, bar_top - 1, 142, 14), 1)
        self._text(
            f"pheromone {self._low:.0e} … {self._high:g} (log)",
            (x + 148, bar_top - 1),
            font=self._small,
            max_width=SIDE_WIDTH - 160,
        )

    def _draw_keys(self) -> None:
        x, y = self._panel("keys", "keys")
        for n, (keys, action) in enumerate(self.keys):
            self._text(keys, (x, y + n * LINE), font=self._small, max_width=92)
            self._text(action, (x + 96, y + n * LINE), MUTED_RGB, self._small,
                       max_width=SIDE_WIDTH - 2 * INSET - 96)  # fmt: skip


def _item_name(kind: int) -> str:
    return {Item.NONE: "nothing", Item.TYPE_A: "type A", Item.TYPE_B: "type B"}[Item(kind)]
