"""Recordings of episodes: GIF or MP4 films and still pictures of the viewer's frames.

The frames are the env's ``rgb_array`` pictures, the same panels a person sees in
``stigmergy play``. GIFs are written with Pillow, each frame reduced to its own
256-colour palette as it is taken (one byte per pixel is held until the file is
written); MP4s stream through imageio's ffmpeg plugin (``pip install
imageio-ffmpeg``). A still is a PNG of one frame, by default with every robot's
pheromone overlaid.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.session import Session

FILM_SUFFIXES = (".gif", ".mp4")
#: Frames a film holds unless told otherwise; at 10 fps, half a minute.
DEFAULT_MAX_FRAMES = 300


@dataclass(frozen=True)
class Recording:
    """What a film holds: ``frames`` pictures of steps ``0 … last_step``."""

    path: Path
    frames: int
    last_step: int
    episode_over: bool


class GifWriter:
    """Collects frames as palette images and writes an endlessly looping GIF on :meth:`close`."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = path
        self.duration_ms = round(1000 / fps)
        self._frames: list[Any] = []

    def append(self, frame: np.ndarray) -> None:
        from PIL import Image

        image = Image.fromarray(np.ascontiguousarray(frame, dtype=np.uint8))
        self._frames.append(
            image.quantize(256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
        )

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


def film_writer(path: Path, fps: float) -> GifWriter | Mp4Writer:
    """A writer for ``path``, chosen by its suffix (``.gif`` or ``.mp4``)."""
    suffix = path.suffix.lower()
    if suffix not in FILM_SUFFIXES:
        raise ValueError(f"{path}: recordings are {' or '.join(FILM_SUFFIXES)} files")
    if fps <= 0:
        raise ValueError(f"fps={fps}: must be positive")
    path.parent.mkdir(parents=True, exist_ok=True)
    return GifWriter(path, fps) if suffix == ".gif" else Mp4Writer(path, fps)


def record(
    session: Session,
    path: Path,
    *,
    fps: float = 10,
    every: int = 1,
    max_frames: int = DEFAULT_MAX_FRAMES,
    overlay: str = "off",
    selected: int = 0,
) -> Recording:
    """Film ``session`` from its current step until its episode ends or ``max_frames``.

    Args:
        session: A session whose env renders ``"rgb_array"``.
        path: ``.gif`` or ``.mp4`` file to write.
        fps: Playback frames per second.
        every: Film every ``every``-th step (and always the last).
        max_frames: Stop after this many frames.
        overlay: Pheromone overlay of the frames (``"off"``, ``"own"``, ``"all"``).
        selected: Index of the robot whose compass and own field are shown.
    """
    if session.env.render_mode != "rgb_array":
        raise ValueError("record needs a session whose env has render_mode='rgb_array'")
    if every < 1 or max_frames < 1:
        raise ValueError(f"every={every}, max_frames={max_frames}: must be at least 1")
    viewer = session.env.viewer
    viewer.fps, viewer.overlay, viewer.selected = fps, overlay, selected
    writer = film_writer(Path(path), fps)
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
    return Recording(Path(path), frames, session.steps, session.done)


def record_episode(world: Any, team: Any, seed: int, path: Path, **options: Any) -> Recording:
    """Film the episode of ``world``, ``team`` and ``seed`` (the one ``stigmergy run``
    records) from its start; ``options`` as for :func:`record`."""
    session = Session(world, team, seed, render_mode="rgb_array")
    try:
        return record(session, path, **options)
    finally:
        session.close()


def save_still(env: Any, path: Path, *, overlay: str = "all", selected: int = 0) -> Path:
    """Write a PNG of the viewer's picture of ``env`` as it stands now.

    Args:
        env: A reset parallel env (any render mode); e.g. the one
            :func:`experiments.episode.simulate` leaves at the end of its episode.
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


def _film_note(session: Session) -> str:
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
