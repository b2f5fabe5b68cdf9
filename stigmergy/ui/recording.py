"""Recordings of episodes: GIF or MP4 films and still pictures of the viewer's frames.

The frames are the env's ``rgb_array`` pictures, the same panels a person sees in
``stigmergy play`` (with its keys panel when they are given). GIFs are written with
Pillow, every frame reduced to one palette of the viewer's colours
(:func:`gif_palette`) as it is taken, so one byte per pixel is held until the file
is written; MP4s stream through imageio's ffmpeg plugin (``pip install
imageio-ffmpeg``); a ``.png`` recording is a still of one frame. :func:`save_still`
draws an env as it stands, by default with every robot's pheromone overlaid. What is
filmed is any :class:`~stigmergy.ui.session.PlaySession`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stigmergy.ui.session import PlaySession

FILM_SUFFIXES = (".gif", ".mp4", ".png")
#: Frames a film holds unless told otherwise; at 10 fps, half a minute.
DEFAULT_MAX_FRAMES = 300


@dataclass(frozen=True)
class Recording:
    """What a film holds: ``frames`` pictures of steps ``first_step … last_step``."""

    path: Path
    frames: int
    first_step: int
    last_step: int
    episode_over: bool


def gif_palette() -> np.ndarray:
    """(256, 3) uint8 — the colours of the viewer's pictures, for every frame of a GIF.

    One palette for all frames maps a pixel that did not change to the same index, so
    a GIF stores only the part of each frame that changed. It holds the map's and the
    panels' colours exactly, the heat map over floor and goals at many levels, and
    greys and tints for anti-aliased text.
    """
    from stigmergy import render
    from stigmergy.ui import heatmap, viewer

    exact = [
        render.FLOOR_RGB, render.SOLID_RGB, render.TYPE_A_RGB, render.TYPE_B_RGB,
        render.GOAL_A_RGB, render.GOAL_B_RGB, *render.ROBOT_RGB.tolist(),
        viewer.BACKGROUND_RGB, viewer.PANEL_RGB, viewer.BORDER_RGB, viewer.TEXT_RGB,
        viewer.MUTED_RGB, viewer.HIGHLIGHT_RGB,
    ]  # fmt: skip
    greys = np.repeat(np.linspace(0, 255, 24), 3).reshape(-1, 3)
    heat = [
        heatmap.colour_bar(72),
        heatmap.colour_bar(36, render.GOAL_A_RGB),
        heatmap.colour_bar(36, render.GOAL_B_RGB),
    ]
    text_on = [
        np.linspace(viewer.HIGHLIGHT_RGB, viewer.TEXT_RGB, 8),
        *(np.linspace(viewer.PANEL_RGB, rgb, 5)[1:] for rgb in render.ROBOT_RGB.tolist()),
        *(np.linspace(viewer.PANEL_RGB, rgb, 5)[1:] for rgb in render.ITEM_RGB.values()),
    ]
    colours = np.concatenate([np.array(exact), greys, *heat, *text_on]).round()
    colours = np.unique(colours.astype(np.uint8), axis=0)[:256]
    return np.concatenate([colours, np.repeat(colours[-1:], 256 - len(colours), axis=0)])


def palette_indices(frame: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """(h, w) uint8 — the index of the nearest palette colour of every pixel of an
    (h, w, 3) uint8 frame; a colour in the palette maps to itself exactly.

    (Pillow's own palette conversion looks colours up at reduced precision, which
    would shift exact map colours.)
    """
    rgb = frame.astype(np.int64)
    keys = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    colours, inverse = np.unique(keys.ravel(), return_inverse=True)
    unique_rgb = np.stack([colours >> 16, (colours >> 8) & 255, colours & 255], axis=1)
    distance = ((unique_rgb[:, None, :] - palette[None, :, :].astype(np.int64)) ** 2).sum(-1)
    return distance.argmin(axis=1).astype(np.uint8)[inverse].reshape(frame.shape[:2])


class NearestColour:
    """:func:`palette_indices` with a memory: each colour's index is looked up once.

    Frames of one film share most of their colours, so after the first frame mapping
    one is a table look-up per pixel. The table covers all 2**24 colours but only the
    pages of colours seen are ever touched.
    """

    def __init__(self, palette: np.ndarray) -> None:
        self.palette = palette
        self._index = np.zeros(1 << 24, dtype=np.uint8)
        self._known = np.zeros(1 << 24, dtype=bool)

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        rgb = frame.astype(np.uint32)
        keys = ((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]).ravel()
        new = np.unique(keys[~self._known[keys]])
        if len(new):
            colours = np.stack([new >> 16, (new >> 8) & 255, new & 255], axis=1)
            found = palette_indices(colours.astype(np.uint8)[None], self.palette)[0]
            self._index[new], self._known[new] = found, True
        return self._index[keys].reshape(frame.shape[:2])


class GifWriter:
    """Collects frames as palette images and writes an endlessly looping GIF on :meth:`close`."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = path
        self.duration_ms = round(1000 / fps)
        self._frames: list[Any] = []
        self._palette = gif_palette()
        self._nearest = NearestColour(self._palette)

    def append(self, frame: np.ndarray) -> None:
        from PIL import Image

        image = Image.fromarray(self._nearest(frame))
        image.putpalette(self._palette.ravel().tolist())  # "L" becomes "P"
        self._frames.append(image)

    def close(self) -> None:
        if not self._frames:
            raise ValueError(f"{self.path}: no frames to write")
        first, *rest = self._frames
        first.save(self.path, save_all=True, append_images=rest, duration=self.duration_ms, loop=0)
        self._frames = []


class Mp4Writer:
    """Streams frames to an H.264 MP4 through imageio-ffmpeg."""

    def __init__(self, path: Path, fps: float) -> None:
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as error:
            raise ValueError(
                f"{path}: writing MP4 needs imageio-ffmpeg; run `pip install imageio-ffmpeg` "
                "or record a .gif"
            ) from error
        import imageio.v2 as imageio

        self.path = path
        self._writer = imageio.get_writer(path, fps=fps, codec="libx264", quality=7)

    def append(self, frame: np.ndarray) -> None:
        self._writer.append_data(_pad_to(frame, 16))

    def close(self) -> None:
        self._writer.close()


class StillWriter:
    """Writes the last frame it is given as a PNG on :meth:`close`."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._frame: np.ndarray | None = None

    def append(self, frame: np.ndarray) -> None:
        self._frame = frame

    def close(self) -> None:
        import imageio.v3 as iio

        if self._frame is None:
            raise ValueError(f"{self.path}: no frame to write")
        iio.imwrite(self.path, self._frame)


def film_writer(path: Path, fps: float) -> GifWriter | Mp4Writer | StillWriter:
    """A writer for ``path``, chosen by its suffix (``.gif``, ``.mp4`` or ``.png``)."""
    suffix = path.suffix.lower()
    if suffix not in FILM_SUFFIXES:
        raise ValueError(f"{path}: recordings are .gif, .mp4 or .png (a still) files")
    if fps <= 0:
        raise ValueError(f"fps={fps}: must be positive")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".png":
        return StillWriter(path)
    return GifWriter(path, fps) if suffix == ".gif" else Mp4Writer(path, fps)


def record(
    session: PlaySession,
    path: Path,
    *,
    fps: float = 10,
    every: int = 1,
    max_frames: int = DEFAULT_MAX_FRAMES,
    overlay: str = "off",
    selected: int = 0,
    start: int = 0,
    keys: Sequence[tuple[str, str]] = (),
) -> Recording:
    """Film ``session`` from step ``start`` until its episode ends or ``max_frames``.

    Args:
        session: A session whose env renders ``"rgb_array"``.
        path: ``.gif`` or ``.mp4`` file to write, or a ``.png`` still of one frame.
        fps: Playback frames per second.
        every: Film every ``every``-th step (and always the last).
        max_frames: Stop after this many frames (1 for a still).
        overlay: Pheromone overlay of the frames (``"off"``, ``"own"``, ``"all"``).
        selected: Index of the robot whose compass and own field are shown.
        start: Run the session unfilmed until this step.
        keys: ``(keys, action)`` pairs for the keys panel, as ``stigmergy play`` shows.
    """
    if session.env.render_mode != "rgb_array":
        raise ValueError("record needs a session whose env has render_mode='rgb_array'")
    if every < 1 or max_frames < 1:
        raise ValueError(f"every={every}, max_frames={max_frames}: must be at least 1")
    viewer = session.env.viewer
    viewer.fps, viewer.overlay, viewer.selected = fps, overlay, selected
    if keys:
        viewer.set_keys(keys)
    writer = film_writer(Path(path), fps)
    if isinstance(writer, StillWriter):
        max_frames = 1
    while session.steps < start and not session.done:
        session.step()
    first_step = session.steps
    frames = 0
    try:
        while True:
            viewer.note = _film_note(session)
            writer.append(session.env.render())
            frames += 1
            if session.done or frames >= max_frames:
                break
            for _ in range(every):
                session.step()
                if session.done:
                    break
    finally:
        if frames:
            writer.close()
    return Recording(Path(path), frames, first_step, session.steps, session.done)


def save_still(env: Any, path: Path, *, overlay: str = "all", selected: int = 0) -> Path:
    """Write a PNG of the viewer's picture of ``env`` as it stands now.

    Args:
        env: A reset parallel env (any render mode); e.g. the one
            :func:`experiments.episodes.episode.simulate` leaves at the end of its episode.
        path: The ``.png`` to write.
        overlay: Pheromone overlay; every robot's by default.
        selected: Index of the robot whose compass and own field are shown.
    """
    import imageio.v3 as iio

    viewer = env.viewer
    viewer.overlay, viewer.selected = overlay, selected
    viewer.note = f"still of step {env.world.state.step}"
    frame = env.render() if env.render_mode == "rgb_array" else viewer.frame(env.world.state)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, frame)
    return path


def _film_note(session: PlaySession) -> str:
    if session.done:
        ending = "completed" if session.completed else "truncated"
        return f"episode {ending} at step {session.steps}"
    return f"seed {session.seed}"


def _pad_to(frame: np.ndarray, block: int) -> np.ndarray:
    """``frame`` padded at the bottom and right to multiples of ``block`` pixels (video
    codecs work in macro blocks), with the colour of its bottom-right pixel."""
    height, width = frame.shape[:2]
    tall, wide = -height % block, -width % block
    if not (tall or wide):
        return frame
    return np.pad(frame, ((0, tall), (0, wide), (0, 0)), mode="edge")
