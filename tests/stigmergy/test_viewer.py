"""The viewer's picture: colours against the legend, the overlay, robots, panels, windows."""

import functools
import sys

import numpy as np
import pytest

pytest.importorskip("pygame")

from gymnasium.error import DependencyNotInstalled  # noqa: E402
from pettingzoo.test import render_test  # noqa: E402

import stigmergy  # noqa: E402
from stigmergy.constants import Motion, encode_action  # noqa: E402
from stigmergy.fixtures import world_from_ascii  # noqa: E402
from stigmergy.render import (  # noqa: E402
    FLOOR_RGB,
    GOAL_A_RGB,
    GOAL_B_RGB,
    SOLID_RGB,
    TYPE_A_RGB,
    TYPE_B_RGB,
    robot_rgb,
)
from stigmergy.ui.viewer import LEGEND, Viewer  # noqa: E402

# robot_0 faces east at (1, 2) next to a type-A resource; robot_1 faces south at (3, 7).
ART = """
##########
#.>a.....#
#........#
#..##..v.#
#..##.b..#
#AAA..BBB#
##########
"""
FLOOR, RESOURCE_A, RESOURCE_B, GOAL_A, GOAL_B = (2, 5), (1, 3), (4, 6), (5, 2), (5, 7)
WALL, OBSTACLE, ROBOT_0, ROBOT_1 = (0, 0), (3, 3), (1, 2), (3, 7)
STAY = encode_action(Motion.STAY)


def make_env(render_mode="rgb_array"):
    config, layout = world_from_ascii(ART)
    env = stigmergy.parallel_env(config=config, world=layout, render_mode=render_mode)
    env.reset(seed=0)
    return env


@pytest.fixture
def env():
    env = make_env()
    yield env
    env.close()


def centre(viewer, cell):
    x, y, c, _ = viewer.cell_rect(*cell)
    return y + c // 2, x + c // 2


def region(frame, rect):
    x, y, w, h = rect
    return frame[y : y + h, x : x + w]


def changed(a, b):
    return (a != b).any(axis=-1)


def cell_mask(viewer, cells):
    """(frame height, frame width) bool — the pixels of the given cells."""
    width, height = viewer.size
    mask = np.zeros((height, width), dtype=bool)
    for cell in cells:
        x, y, c, _ = viewer.cell_rect(*cell)
        mask[y : y + c, x : x + c] = True
    return mask


def inset_mask(viewer, cells):
    """The middle of each cell, where goals and resources keep their own colour."""
    width, height = viewer.size
    mask = np.zeros((height, width), dtype=bool)
    margin = max(1, viewer.cell_px // 6)
    for cell in cells:
        x, y, c, _ = viewer.cell_rect(*cell)
        mask[y + margin : y + c - margin, x + margin : x + c - margin] = True
    return mask


def test_frame_is_an_rgb_image_of_the_whole_picture(env):
    frame = env.render()
    width, height = env.viewer.size
    assert frame.shape == (height, width, 3)
    assert frame.dtype == np.uint8
    mx, my, mw, mh = env.viewer.map_rect
    assert (mw, mh) == (10 * env.viewer.cell_px, 7 * env.viewer.cell_px)
    assert mx + mw < width and my + mh <= height  # panels to the right of the map


def test_cells_have_the_colours_the_legend_shows(env):
    frame = env.render()
    viewer = env.viewer
    expected = {
        "wall / obstacle": [WALL, OBSTACLE],
        "floor": [FLOOR],
        "type A": [RESOURCE_A],
        "type B": [RESOURCE_B],
        "goal A": [GOAL_A],
        "goal B": [GOAL_B],
    }
    legend = dict(LEGEND)
    for label, cells in expected.items():
        x, y, w, h = viewer.legend_swatches[label]
        swatch = frame[y + h // 2, x + w // 2]
        assert tuple(swatch) == legend[label], label
        for cell in cells:
            assert tuple(frame[centre(viewer, cell)]) == legend[label], (label, cell)
    # The paper's figure 2: black solids, green A, blue B, teal goals.
    assert legend["wall / obstacle"] == SOLID_RGB and legend["floor"] == FLOOR_RGB
    assert legend["type A"] == TYPE_A_RGB and legend["type B"] == TYPE_B_RGB
    assert {legend["goal A"], legend["goal B"]} == {GOAL_A_RGB, GOAL_B_RGB}


def test_robot_is_a_disc_of_its_colour_with_a_dark_line_towards_its_heading(env):
    frame = env.render()
    viewer = env.viewer
    r = round(0.3 * viewer.cell_px)
    row, col = centre(viewer, ROBOT_0)  # robot_0 faces east
    assert tuple(frame[row, col - r]) == robot_rgb(0)
    assert tuple(frame[row, col + r]) == SOLID_RGB
    row, col = centre(viewer, ROBOT_1)  # robot_1 faces south
    assert tuple(frame[row - r, col]) == robot_rgb(1)
    assert tuple(frame[row + r, col]) == SOLID_RGB
    assert robot_rgb(0) != robot_rgb(1)


def test_a_carrying_robot_shows_its_load_in_its_centre(env):
    env.step({"robot_0": encode_action(Motion.FORWARD), "robot_1": STAY})
    before = env.render()
    assert tuple(before[centre(env.viewer, RESOURCE_A)]) != TYPE_A_RGB  # the disc covers it
    env.step({"robot_0": encode_action(Motion.GRAB), "robot_1": STAY})
    after = env.render()
    assert env.world.state.carried_type()[0] == 1
    assert tuple(after[centre(env.viewer, RESOURCE_A)]) == TYPE_A_RGB


def test_frame_changes_where_a_robot_moves_and_nowhere_else_on_the_map(env):
    before = env.render()
    env.step({"robot_0": encode_action(Motion.FORWARD), "robot_1": STAY})
    after = env.render()
    viewer = env.viewer
    diff = changed(before, after)
    on_map = np.zeros_like(diff)
    mx, my, mw, mh = viewer.map_rect
    on_map[my : my + mh, mx : mx + mw] = True
    old, new = cell_mask(viewer, [ROBOT_0]), cell_mask(viewer, [RESOURCE_A])
    assert diff[old].any() and diff[new].any()
    assert not (diff & on_map & ~(old | new)).any()
    # The header (step) and the compass (moves) change; the legend does not.
    assert changed(
        region(before, viewer.panels["header"]), region(after, viewer.panels["header"])
    ).any()
    assert changed(
        region(before, viewer.panels["compass"]), region(after, viewer.panels["compass"])
    ).any()
    assert np.array_equal(
        region(before, viewer.panels["legend"]), region(after, viewer.panels["legend"])
    )


def test_compass_follows_the_selected_robots_heading(env):
    before = env.render()
    env.step({"robot_0": STAY, "robot_1": encode_action(Motion.TURN_RIGHT)})
    same = env.render()  # robot_0, the selected robot, did not turn
    compass = env.viewer.panels["compass"]
    assert np.array_equal(region(before, compass), region(same, compass))
    env.step({"robot_0": encode_action(Motion.TURN_RIGHT), "robot_1": STAY})
    turned = env.render()
    assert changed(region(same, compass), region(turned, compass)).any()


def put_pheromone(env):
    """A faint trace on the floor, strong ones on a goal and a resource, one under robot_1."""
    fields = env.world.state.pheromone
    fields[:] = 0
    fields[0][FLOOR] = 1.5e-4  # just above the floor of 1e-4
    fields[0][GOAL_A] = 2.0
    fields[1][RESOURCE_A] = 0.5
    fields[1][ROBOT_1] = 1.0
    return {0: [FLOOR, GOAL_A], 1: [RESOURCE_A, ROBOT_1]}


def test_overlay_changes_pixels_exactly_where_pheromone_lies(env):
    cells = put_pheromone(env)
    viewer = env.viewer
    plain = env.render()
    viewer.overlay = "all"
    tinted = env.render()
    diff = changed(plain, tinted)
    mx, my, mw, mh = viewer.map_rect
    map_diff = np.zeros_like(diff)
    map_diff[my : my + mh, mx : mx + mw] = diff[my : my + mh, mx : mx + mw]
    with_pheromone = cells[0] + cells[1]
    keep_colour = inset_mask(viewer, [GOAL_A, RESOURCE_A])
    robot_cell = cell_mask(viewer, [ROBOT_1])
    expected = cell_mask(viewer, with_pheromone) & ~keep_colour & ~robot_cell
    assert np.array_equal(map_diff & ~robot_cell, expected)
    # Under robot_1 the overlay shows in the corners of the cell, around the disc.
    x, y, c, _ = viewer.cell_rect(*ROBOT_1)
    assert diff[y + 1, x + 1] and not diff[y + c // 2, x + c // 4]
    # Outside the map only the header (which names the overlay) changes.
    outside = diff.copy()
    outside[my : my + mh, mx : mx + mw] = False
    hx, hy, hw, hh = viewer.panels["header"]
    assert outside[hy : hy + hh, hx : hx + hw].any()
    outside[hy : hy + hh, hx : hx + hw] = False
    assert not outside.any()


def test_faint_pheromone_is_still_plainly_visible(env):
    put_pheromone(env)
    plain = env.render()
    env.viewer.overlay = "all"
    tinted = env.render()
    x, y, c, _ = env.viewer.cell_rect(*FLOOR)
    delta = np.abs(region(plain, (x, y, c, c)).astype(int) - region(tinted, (x, y, c, c)))
    assert delta.max(axis=-1).min() >= 30  # every pixel of the cell, at 1.5 × the floor


def test_own_overlay_shows_only_the_selected_robots_field(env):
    cells = put_pheromone(env)
    viewer = env.viewer
    plain = env.render()
    viewer.overlay = "own"
    for robot in (0, 1):
        viewer.selected = robot
        tinted = env.render()
        diff = changed(plain, tinted)
        assert all(diff[cell_mask(viewer, [cell])].any() for cell in cells[robot])
        other = [cell for cell in cells[1 - robot] if cell != ROBOT_1]
        assert not diff[cell_mask(viewer, other)].any()


def test_status_panel_shows_annotations_until_the_next_reset(env):
    pristine = env.render()
    env.annotate({"robot_0": "avoid obstacle", "robot_1": "return to goal"})
    labelled = env.render()
    status = env.viewer.panels["status"]
    diff = changed(pristine, labelled)
    assert diff[status[1] : status[1] + status[3], status[0] : status[0] + status[2]].any()
    outside = diff.copy()
    outside[status[1] : status[1] + status[3], status[0] : status[0] + status[2]] = False
    assert not outside.any()
    env.reset(seed=0)
    assert np.array_equal(env.render(), pristine)


def test_selection_frames_the_selected_robot(env):
    viewer = env.viewer
    first = env.render()
    viewer.selected = 1
    second = env.render()
    x, y, c, _ = viewer.cell_rect(*ROBOT_0)
    assert tuple(first[y, x]) == SOLID_RGB and tuple(second[y, x]) == FLOOR_RGB
    x, y, c, _ = viewer.cell_rect(*ROBOT_1)
    assert tuple(first[y, x]) == FLOOR_RGB and tuple(second[y, x]) == SOLID_RGB


def test_keys_panel_grows_the_picture_and_lists_the_keys(env):
    height = env.render().shape[0]
    env.viewer.set_keys([("space", "pause"), ("q", "quit"), ("m", "manual")] * 10)
    frame = env.render()
    assert "keys" in env.viewer.panels
    assert frame.shape[0] > height
    x, y, w, h = env.viewer.panels["keys"]
    assert len(np.unique(region(frame, (x, y, w, h)).reshape(-1, 3), axis=0)) > 2  # text


def test_human_mode_draws_into_a_window_and_returns_none():
    pygame = pytest.importorskip("pygame")
    env = make_env("human")
    try:
        assert env.render() is None
        window = pygame.display.get_surface()
        assert window is not None and window.get_size() == env.viewer.size
        picture = np.transpose(pygame.surfarray.array3d(window), (1, 0, 2))
        frame = env.viewer.frame(env.world.state)
        hx, hy, hw, hh = env.viewer.panels["header"]
        picture[hy : hy + hh, hx : hx + hw] = frame[hy : hy + hh, hx : hx + hw]  # measured fps
        assert np.array_equal(picture, frame)
    finally:
        env.close()
    assert not pygame.display.get_init()


def test_render_test_passes_for_every_render_mode_on_a_fixed_world():
    config, layout = world_from_ascii(ART)
    env = stigmergy.parallel_env(config=config, world=layout)
    assert set(env.metadata["render_modes"]) == {"human", "rgb_array", "ansi"}
    render_test(functools.partial(stigmergy.env, config=config, world=layout))


def test_viewer_takes_only_the_state():
    config, layout = world_from_ascii(ART)
    env = stigmergy.parallel_env(config=config, world=layout, render_mode="rgb_array")
    env.reset(seed=0)
    viewer = Viewer(config, fps=env.metadata["render_fps"])
    assert np.array_equal(viewer.frame(env.world.state), env.render())


def test_missing_pygame_names_the_extra_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)
    env = make_env()
    with pytest.raises(DependencyNotInstalled, match=r"stigmergy\[ui\]"):
        env.render()
    ansi = make_env("ansi")
    assert ansi.render().splitlines()[1] == "#.>a.....#"  # text needs no pygame


def test_a_large_team_keeps_one_picture_size_whoever_is_selected():
    env = stigmergy.parallel_env(n_robots=20, width=20, height=20, render_mode="rgb_array")
    env.reset(seed=1)
    shapes, statuses = set(), []
    for selected in (0, 10, 19):
        env.viewer.selected = selected
        frame = env.render()
        shapes.add(frame.shape)
        statuses.append(region(frame, env.viewer.panels["status"]))
    assert len(shapes) == 1
    assert not np.array_equal(statuses[0], statuses[2])  # the rows shown follow the selection
    env.close()
