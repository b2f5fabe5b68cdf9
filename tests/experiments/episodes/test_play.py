"""``stigmergy play``: sessions, manual control by key events, the window loop, recordings."""

from __future__ import annotations

import numpy as np
import pytest

pygame = pytest.importorskip("pygame")

from experiment_helpers import SMALL_WORLD, WANDER  # noqa: E402

from experiments.cli import main  # noqa: E402
from experiments.episodes.episode import simulate  # noqa: E402
from experiments.episodes.session import Session, record_episode  # noqa: E402
from experiments.reports.report import report_media  # noqa: E402
from stigmergy.fixtures import world_from_ascii  # noqa: E402
from stigmergy.ui.controls import KEYS, SPEEDS, Controls, keys_help, watch  # noqa: E402
from stigmergy.ui.recording import record, save_still  # noqa: E402

# robot_0 faces east at (1, 2), a type-A resource just ahead; robot_1 faces south.
ART = """
##########
#.>a.....#
#........#
#..##..v.#
#..##.b..#
#AAA..BBB#
##########
"""
SITTER = "experiment_helpers:Sitter"


def session(render_mode="rgb_array", team=SITTER) -> Session:
    config, layout = world_from_ascii(ART)
    return Session(config, team, seed=0, render_mode=render_mode, layout=layout)


def robot(s: Session, index: int = 0) -> tuple[tuple[int, int], int, int]:
    """(cell, heading, carried type) of a robot."""
    state = s.env.world.state
    cell = tuple(int(v) for v in state.robot_pos[index])
    return cell, int(state.robot_heading[index]), int(state.carried_type()[index])


KEY_CODES = {
    "up": pygame.K_UP, "down": pygame.K_DOWN, "left": pygame.K_LEFT, "right": pygame.K_RIGHT,
    "tab": pygame.K_TAB, "space": pygame.K_SPACE, "=": pygame.K_EQUALS, "-": pygame.K_MINUS,
}  # fmt: skip


def key(name: str, shift: bool = False):
    """The KEYDOWN event pygame sends for the key called ``name``."""
    code = KEY_CODES.get(name) or getattr(pygame, f"K_{name}")
    mod = pygame.KMOD_LSHIFT if shift else pygame.KMOD_NONE
    return pygame.event.Event(pygame.KEYDOWN, key=code, mod=mod)


@pytest.fixture
def paused():
    s = session()
    controls = Controls(s, s.env.viewer, paused=True)
    yield s, controls
    s.close()


def test_an_untouched_session_replays_the_recorded_episode():
    world = dict(SMALL_WORLD, n_robots=2, max_cycles=120)
    record, env = simulate(world, WANDER, 7)
    s = Session(world, WANDER, 7)
    while not s.done:
        s.step()
    assert s.steps == record.steps and s.truncated == record.truncated
    assert np.array_equal(s.env.state(), env.state())
    assert np.array_equal(s.env.pheromone_fields(), env.pheromone_fields())
    assert s.behaviours == {"robot_0": "wander", "robot_1": "wander"}
    env.close()
    s.close()


def test_manual_keys_drive_the_selected_robot_as_documented(paused):
    s, controls = paused
    controls.handle_event(key("up"))  # forward, onto the resource
    assert robot(s) == ((1, 3), 2, 0) and s.steps == 1
    assert "robot_0" in s.manual and s.behaviours["robot_0"] == "manual: forward"
    controls.handle_event(key("g"))
    assert robot(s)[2] == 1 and s.behaviours["robot_0"] == "manual: grab"
    controls.handle_event(key("left"))
    assert robot(s)[1] == 1  # 45° anticlockwise: north-east
    controls.handle_event(key("right"))
    controls.handle_event(key("right"))
    assert robot(s)[1] == 3  # south-east
    controls.handle_event(key("down"))
    assert robot(s) == ((1, 3), 3, 1) and s.behaviours["robot_0"] == "manual: wait"
    controls.handle_event(key("d"))
    assert robot(s)[2] == 0 and s.env.world.state.resource_at[1, 3] >= 0  # left on the floor
    assert s.steps == 7
    assert robot(s, 1) == ((3, 7), 4, 0)  # robot_1 followed its own policy (sitting)


def test_deposit_keys_lay_pheromone_where_the_robot_is(paused):
    s, controls = paused
    assert not s.env.pheromone_fields().any()
    controls.handle_event(key("p"))
    fields = s.env.pheromone_fields()  # arena only: cell (1, 2) is (0, 1)
    assert fields[0, 0, 1] > 0 and not fields[1].any()
    assert s.behaviours["robot_0"] == "manual: wait, deposit 1"
    controls.handle_event(key("up", shift=True))  # move and deposit
    assert robot(s)[0] == (1, 3) and s.env.pheromone_fields()[0, 0, 2] > 0


def test_manual_control_is_handed_back_with_m(paused):
    s, controls = paused
    controls.handle_event(key("m"))
    assert s.manual == {"robot_0"}
    controls.handle_event(key("n"))  # a step with no queued action: the robot waits
    assert s.behaviours["robot_0"] == "manual: wait"
    controls.handle_event(key("m"))
    controls.handle_event(key("n"))
    assert s.manual == set() and s.behaviours["robot_0"] == "sit"


def test_while_running_manual_keys_queue_one_action_per_step():
    s = session()
    controls = Controls(s, s.env.viewer, speed=10)
    controls.handle_event(key("up"))
    controls.handle_event(key("g"))
    assert s.steps == 0 and s.queued("robot_0") == 2
    assert controls.advance(0.1) == 1 and robot(s)[0] == (1, 3)
    assert controls.advance(0.1) == 1 and robot(s)[2] == 1
    assert controls.advance(0.3) == 3 and robot(s) == ((1, 3), 2, 1)  # queue empty: waits
    s.close()


def test_selection_overlay_pause_and_speed_keys(paused):
    s, controls = paused
    viewer = s.env.viewer
    controls.handle_event(key("tab"))
    assert controls.selected == 1 and viewer.selected == 1
    controls.handle_event(key("tab", shift=True))
    assert viewer.selected == 0
    controls.handle_event(key("1"))
    assert viewer.selected == 1
    controls.handle_event(key("7"))  # no robot_7: ignored
    assert viewer.selected == 1
    x, y, c, _ = viewer.cell_rect(1, 2)
    click = pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=(x + c // 2, y + c // 2), button=1)
    controls.handle_event(click)
    assert viewer.selected == 0
    seen = []
    for _ in range(3):
        controls.handle_event(key("o"))
        seen.append(viewer.overlay)
    assert seen == ["own", "all", "off"]
    controls.handle_event(key("up"))  # drives robot_0, the selected one
    assert robot(s)[0] == (1, 3) and robot(s, 1)[0] == (3, 7)
    speed = controls.speed
    controls.handle_event(key("="))
    assert controls.speed == SPEEDS[SPEEDS.index(speed) + 1]
    controls.handle_event(key("-"))
    controls.handle_event(key("-"))
    assert controls.speed == SPEEDS[SPEEDS.index(speed) - 1]
    controls.handle_event(key("space"))
    assert not controls.paused and "running" in viewer.note
    assert controls.advance(1.0) == controls.speed
    controls.handle_event(key("space"))
    assert controls.paused and controls.advance(1.0) == 0
    controls.handle_event(key("q"))
    assert controls.quit


def test_every_key_is_listed_in_help(capsys):
    with pytest.raises(SystemExit):
        main(["play", "--help"])
    text = capsys.readouterr().out
    assert keys_help() in text
    for keys, action in KEYS:
        assert keys in text and action in text


def test_the_window_loop_reads_real_key_events():
    s = session(render_mode="human")
    pygame.display.init()
    pygame.display.set_mode((10, 10))
    for name in ("up", "g", "q"):
        pygame.event.post(key(name))
    try:
        watch(s, speed=10, paused=True, overlay="all", selected=0)
        assert robot(s) == ((1, 3), 2, 1) and s.steps == 2
        assert s.env.viewer.overlay == "all"
        assert pygame.display.get_surface().get_size() == s.env.viewer.size  # keys panel
    finally:
        s.close()


def test_gif_records_every_step_until_the_episode_ends_or_max_frames(tmp_path):
    from PIL import Image

    s = session(team=WANDER)
    first = s.env.render()
    result = record(s, tmp_path / "film.gif", fps=5, max_frames=6, overlay="all")
    s.close()
    assert (result.frames, result.last_step, result.episode_over) == (6, 5, False)
    with Image.open(result.path) as gif:
        assert gif.n_frames == 6 and gif.info["duration"] == 200 and gif.info["loop"] == 0
        assert gif.size == (first.shape[1], first.shape[0])
        shown = np.array(gif.convert("RGB"))
    # One palette holds the map's colours exactly; only anti-aliased text is approximated.
    x, y, w, h = s.env.viewer.map_rect
    assert np.array_equal(shown[y : y + h, x : x + w], first[y : y + h, x : x + w])
    hx, hy, hw, hh = s.env.viewer.panels["header"]  # says 5 fps and the overlay now
    shown[hy : hy + hh, hx : hx + hw] = first[hy : hy + hh, hx : hx + hw]
    assert np.abs(shown.astype(int) - first).max() <= 40


def test_film_every_nth_step_and_stop_at_the_episode_end(tmp_path):
    world = dict(SMALL_WORLD, max_cycles=20)
    result = record_episode(world, WANDER, 1, tmp_path / "film.gif", every=4, max_frames=99)
    assert result.episode_over and result.last_step == 20 and result.frames == 6


def test_mp4_is_written_in_whole_macro_blocks(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v3 as iio

    result = record_episode(dict(SMALL_WORLD), WANDER, 1, tmp_path / "film.mp4", max_frames=4)
    frames = iio.imread(result.path, plugin="FFMPEG")  # (frames, height, width, 3)
    assert frames.shape[0] == 4 and frames.shape[1] % 16 == 0 and frames.shape[2] % 16 == 0


def test_recording_refuses_other_suffixes(tmp_path):
    with pytest.raises(ValueError, match=r"\.gif, \.mp4 or \.png"):
        record_episode(dict(SMALL_WORLD), WANDER, 1, tmp_path / "film.avi")


def test_play_record_from_the_command_line(tmp_path, capsys):
    path = tmp_path / "play.gif"
    argv = ["play", "--set", "width=12", "--set", "height=10", "--set", "n_obstacles=0"]
    argv += ["--team", WANDER, "--robots", "2", "--record", str(path), "--max-frames", "3"]
    assert main(argv) == 0
    assert path.exists() and "3 frames of steps 0…2" in capsys.readouterr().out


def test_a_png_recording_is_the_window_at_the_start_step(tmp_path, capsys):
    import imageio.v3 as iio

    path = tmp_path / "shot.png"
    argv = ["play", "--set", "width=12", "--set", "height=10", "--team", WANDER]
    argv += ["--record", str(path), "--start", "15", "--overlay", "all"]
    assert main(argv) == 0
    assert "the frame of step 15" in capsys.readouterr().out
    shot = iio.imread(path)
    s = Session({"width": 12, "height": 10}, WANDER, 0, render_mode="rgb_array")
    s.env.viewer.set_keys(KEYS)  # the window's keys panel is part of the picture
    assert shot.shape == (*s.env.viewer.size[::-1], 3)
    s.close()


def test_still_of_the_last_frame_shows_the_pheromone(tmp_path):
    import imageio.v3 as iio

    record_, env = simulate(dict(SMALL_WORLD, n_robots=2, max_cycles=50), WANDER, 3)
    path = save_still(env, tmp_path / "still.png")
    still = iio.imread(path)
    env.viewer.overlay = "off"
    plain = env.viewer.frame(env.world.state)
    assert still.shape == plain.shape
    x, y, w, h = env.viewer.map_rect
    assert (still[y : y + h, x : x + w] != plain[y : y + h, x : x + w]).any()
    env.close()


def test_report_media_are_a_still_and_a_film_of_the_whole_episode(tmp_path):
    from PIL import Image

    record_, env = simulate(dict(SMALL_WORLD, max_cycles=40), WANDER, 2)
    written = report_media(env, record_, tmp_path, gif=True)
    env.close()
    assert [p.name for p in written] == ["last_frame.png", "episode.gif"]
    with Image.open(written[1]) as gif:
        assert gif.n_frames == 41  # steps 0…40, every one of them


def test_report_media_without_pygame_warn_and_draw_nothing(tmp_path, monkeypatch):
    import sys

    record_, env = simulate(dict(SMALL_WORLD, max_cycles=5), WANDER, 2)
    monkeypatch.setitem(sys.modules, "pygame", None)
    with pytest.warns(UserWarning, match=r"stigmergy\[ui\]"):
        assert report_media(env, record_, tmp_path, gif=True) == []
    assert not list(tmp_path.iterdir())


class Tracker:
    """Sits, and counts the steps it was driven by hand (the ``overridden`` hook)."""

    def __init__(self, **params):
        self.behaviour = "idle"
        self.overrides: list[int] = []

    def reset(self, robot_id, observation_space, action_space, rng, knowledge):
        self.overrides = []

    def act(self, observation):
        self.behaviour = "sit"
        return 0

    def overridden(self, observation, action):
        self.overrides.append(int(action))


def test_a_policy_with_an_overridden_hook_is_told_what_its_robot_did(paused):
    s, controls = paused
    tracker = Tracker()
    s.policies["robot_0"] = tracker
    controls.handle_event(key("up"))
    controls.handle_event(key("p"))
    controls.handle_event(key("m"))  # handed back: the policy acts again
    controls.handle_event(key("n"))
    assert tracker.overrides == [1, 6]  # FORWARD; STAY with deposit level 1
    assert s.behaviours["robot_0"] == "sit"


def test_play_without_pygame_says_what_to_install(tmp_path, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "pygame", None)
    assert main(["play", "--set", "width=12", "--set", "height=10", "--team", WANDER]) == 2
    assert "pip install 'stigmergy[ui]'" in capsys.readouterr().err
    argv = ["play", "--team", WANDER, "--record", str(tmp_path / "x.gif")]
    assert main(argv) == 2 and not (tmp_path / "x.gif").exists()


def test_the_ui_page_lists_every_key():
    from pathlib import Path

    page = (Path(__file__).resolve().parents[3] / "docs" / "ui.md").read_text(encoding="utf-8")
    for keys, action in KEYS:
        assert f"| {keys} | {action} |" in page
