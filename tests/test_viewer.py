"""`Viewer` driven like the window drives it, with GLFW's own codes, on an EGL context.

The codes come from the glfw module here in the test, so these prove that what a real GLFW
window sends is what the viewer understands. No window or display is needed.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import glfw
import numpy as np
import pytest
from PIL import Image
from pyglm import glm

from orbitview.app.keys import bindings_text
from orbitview.camera.camera import ORTHOGRAPHIC, PERSPECTIVE, Camera
from orbitview.camera.manipulator import CameraManipulator
from orbitview.camera.trackball import Mode
from orbitview.camera.views import standard_orientation

pytestmark = pytest.mark.egl

DATA = Path(__file__).parent / "data"
BUNNY = DATA / "bunny.ply"
SIZE = (400, 300)


def press(viewer, key, mods=0):
    viewer.key(key, glfw.PRESS, mods)
    viewer.key(key, glfw.RELEASE, mods)


def drag(viewer, button, points, mods=0, t0=0.0, dt=0.01, hold=1.0):
    """Press at points[0], move through the rest (dt apart), release `hold` s later."""
    t = t0
    viewer.cursor_pos(*points[0], t)
    viewer.mouse_button(button, glfw.PRESS, mods, t)
    for x, y in points[1:]:
        t += dt
        viewer.cursor_pos(x, y, t)
    viewer.mouse_button(button, glfw.RELEASE, mods, t + hold)
    return t + hold


def line(start, end, steps=10):
    (x0, y0), (x1, y1) = start, end
    return [(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps) for i in range(steps + 1)]


def same_camera(a: Camera, b: Camera, tol: float = 1e-5) -> bool:
    return (
        abs(abs(glm.dot(a.orientation, b.orientation)) - 1.0) < tol
        and glm.length(a.target - b.target) < tol * max(1.0, a.distance)
        and math.isclose(a.distance, b.distance, rel_tol=tol)
        and a.projection == b.projection
    )


# --- mouse -------------------------------------------------------------------------------
def test_left_drag_rotates_exactly_like_the_manipulator(egl_viewer):
    viewer = egl_viewer()
    home = viewer.camera
    reference = CameraManipulator(home, *SIZE, scene_radius=viewer.model.radius)
    points = line((100, 100), (250, 180))
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, points)
    for i, (x, y) in enumerate(points):
        reference.cursor_pos(x, y, i * 0.01)
        if i == 0:
            reference.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, 0.0)
    assert viewer.camera.orientation == reference.camera.orientation
    assert viewer.camera.target == home.target and viewer.camera.distance == home.distance
    assert not viewer.manipulator.spinning  # held still before the release: no spin


@pytest.mark.parametrize(
    ("button", "mods"), [(glfw.MOUSE_BUTTON_LEFT, glfw.MOD_SHIFT), (glfw.MOUSE_BUTTON_MIDDLE, 0)]
)
def test_shift_left_and_middle_drag_pan(egl_viewer, button, mods):
    viewer = egl_viewer()
    home = viewer.camera
    drag(viewer, button, line((200, 150), (260, 150)), mods)
    assert viewer.camera.orientation == home.orientation
    assert viewer.camera.distance == home.distance
    moved = viewer.camera.target - home.target
    assert moved.x < 0 and abs(moved.y) < 1e-6  # the scene follows the cursor to the right


def test_right_drag_up_and_wheel_up_zoom_in(egl_viewer):
    viewer = egl_viewer()
    start = viewer.camera.distance
    drag(viewer, glfw.MOUSE_BUTTON_RIGHT, line((200, 250), (200, 100)))
    after_drag = viewer.camera.distance
    assert after_drag < start
    viewer.scroll(0.0, 1.0)
    assert viewer.camera.distance == pytest.approx(after_drag / 1.2)
    viewer.scroll(0.0, -2.0)
    assert viewer.camera.distance == pytest.approx(after_drag * 1.2)


def test_ctrl_wheel_zooms_to_the_cursor_with_x11s_modifier_bits(egl_viewer):
    """X11 reports Ctrl's own press with mods 0 and its release with MOD_CONTROL: the
    viewer must still know Ctrl is held between the two."""
    viewer = egl_viewer()
    home = viewer.camera
    viewer.cursor_pos(50, 40, 0.0)
    viewer.key(glfw.KEY_LEFT_CONTROL, glfw.PRESS, 0)
    viewer.scroll(0.0, 1.0)
    assert glm.length(viewer.camera.target - home.target) > 1e-3 * home.distance
    zoomed = viewer.camera
    viewer.key(glfw.KEY_LEFT_CONTROL, glfw.RELEASE, glfw.MOD_CONTROL)
    viewer.scroll(0.0, 1.0)
    assert viewer.camera.target == zoomed.target  # plain wheel: toward the centre
    # the window passes the held modifiers to scroll() directly, which also works
    viewer.scroll(0.0, 1.0, glfw.MOD_CONTROL)
    assert viewer.camera.target != zoomed.target


def test_inertia_spins_on_and_slows_down_by_time(egl_viewer):
    viewer = egl_viewer()
    end = drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 150), (200, 150)), hold=0.0)
    assert viewer.manipulator.spinning and viewer.animating
    released = viewer.camera
    viewer.advance(0.05)
    first = math.degrees(glm.angle(viewer.camera.orientation * glm.inverse(released.orientation)))
    moved = viewer.camera
    viewer.advance(0.05)
    second = math.degrees(glm.angle(viewer.camera.orientation * glm.inverse(moved.orientation)))
    assert first > 0 and 0 < second < first  # spinning, and slowing
    for _ in range(200):
        viewer.advance(0.05)
    assert not viewer.animating
    assert viewer.history.current == viewer.camera  # the spin's end is one undo step
    assert end > 0


def test_inertia_key_and_option_turn_it_off(egl_viewer):
    viewer = egl_viewer()
    press(viewer, glfw.KEY_I)
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 150), (200, 150)), hold=0.0)
    assert not viewer.manipulator.spinning
    viewer = egl_viewer(inertia=False)
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 150), (200, 150)), hold=0.0)
    assert not viewer.manipulator.spinning


def test_pick_finds_the_surface_point_drawn_under_the_cursor(egl_viewer):
    viewer = egl_viewer()
    home = viewer.camera
    pixel = (170.0, 140.0)
    point = viewer.pick(*pixel)
    assert point is not None
    # the picked point is drawn at the clicked pixel
    clip = (
        home.projection_matrix(SIZE[0] / SIZE[1], *viewer.renderer.clip_planes(home))
        * home.view_matrix()
        * glm.vec4(point, 1.0)
    )
    x = (clip.x / clip.w + 1) / 2 * SIZE[0]
    y = (1 - (clip.y / clip.w + 1) / 2) * SIZE[1]
    assert abs(x - (pixel[0] + 0.5)) < 1.0 and abs(y - (pixel[1] + 0.5)) < 1.0


def test_double_click_on_the_background_recentres_on_the_model(egl_viewer):
    viewer = egl_viewer()
    drag(viewer, glfw.MOUSE_BUTTON_MIDDLE, line((200, 150), (300, 200)))
    assert viewer.pick(2, 2) is None
    viewer.cursor_pos(2, 2, 10.0)
    for t in (10.0, 10.2):
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, t)
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, t + 0.05)
    centre = (viewer.model.bounds[0] + viewer.model.bounds[1]) / 2
    assert np.allclose(viewer.camera.target.to_list(), centre, atol=1e-6)


def test_two_slow_clicks_are_not_a_double_click(egl_viewer):
    viewer = egl_viewer()
    home = viewer.camera
    viewer.cursor_pos(170, 140, 0.0)
    for t in (0.0, 1.0):
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, t)
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, t + 0.05)
    assert viewer.camera == home


# --- keys --------------------------------------------------------------------------------
def test_view_keys_fit_and_reset(egl_viewer):
    viewer = egl_viewer()
    home = viewer.camera
    press(viewer, glfw.KEY_7)
    assert viewer.camera.orientation == standard_orientation("top")
    press(viewer, glfw.KEY_1, glfw.MOD_CONTROL)
    assert viewer.camera.orientation == standard_orientation("back")
    press(viewer, glfw.KEY_KP_3)
    assert viewer.camera.orientation == standard_orientation("right")
    viewer.scroll(0, 5)
    zoomed = viewer.camera.distance
    press(viewer, glfw.KEY_F)
    width, height = viewer.framebuffer_size
    right = home.with_orientation(standard_orientation("right"))
    expected = right.fit(viewer.model.bounds, aspect=width / height)
    assert viewer.camera.distance == pytest.approx(expected.distance)  # the box, from the right
    assert viewer.camera.distance != pytest.approx(zoomed)
    assert viewer.camera.orientation == standard_orientation("right")
    press(viewer, glfw.KEY_R)
    assert viewer.camera == home


def test_z_up_files_get_z_up_standard_views(egl_viewer):
    viewer = egl_viewer([DATA / "20mm-xyz-cube.stl"])
    assert viewer.up == "z"
    press(viewer, glfw.KEY_7)
    assert viewer.camera.orientation == standard_orientation("top", "z")


def test_view_changes_animate_along_a_slerp(egl_viewer):
    viewer = egl_viewer(transition=0.4)
    home = viewer.camera
    press(viewer, glfw.KEY_3)
    assert viewer.animating and viewer.camera == home
    viewer.advance(0.2)
    halfway = math.degrees(glm.angle(viewer.camera.orientation * glm.inverse(home.orientation)))
    assert halfway == pytest.approx(45.0, abs=0.5)  # smoothstep(0.5) = 0.5 of 90 degrees
    viewer.advance(0.25)
    assert not viewer.animating
    assert viewer.camera.orientation == standard_orientation("right")


def test_input_stops_a_transition_where_it_is(egl_viewer):
    viewer = egl_viewer(transition=0.4)
    press(viewer, glfw.KEY_3)
    viewer.advance(0.1)
    there = viewer.camera
    viewer.mouse_button(glfw.MOUSE_BUTTON_RIGHT, glfw.PRESS, 0, 1.0)
    assert viewer.transition is None
    assert same_camera(viewer.camera, there)


def test_toggle_keys(egl_viewer, capsys):
    viewer = egl_viewer()
    style = viewer.style
    for key, field in (
        (glfw.KEY_W, "wireframe"),
        (glfw.KEY_S, "flat_shading"),
        (glfw.KEY_C, "cull_backfaces"),
        (glfw.KEY_X, "show_axes"),
        (glfw.KEY_G, "show_grid"),
    ):
        before = getattr(style, field)
        press(viewer, key)
        assert getattr(style, field) is (not before), field
        press(viewer, key)
        assert getattr(style, field) is before, field
    press(viewer, glfw.KEY_O)
    assert viewer.camera.projection == ORTHOGRAPHIC
    press(viewer, glfw.KEY_5)
    assert viewer.camera.projection == PERSPECTIVE
    modes = []
    for _ in range(3):
        press(viewer, glfw.KEY_M)
        modes.append(viewer.manipulator.mode)
    assert modes == [Mode.ARCBALL, Mode.TURNTABLE, Mode.TRACKBALL]
    capsys.readouterr()
    press(viewer, glfw.KEY_H)
    assert "Ctrl+F1-F9" in capsys.readouterr().out


def test_every_toggle_draws_without_errors(egl_viewer, offscreen):
    viewer = egl_viewer()
    screen = offscreen.ctx.simple_framebuffer(SIZE)
    try:
        for key in (glfw.KEY_W, glfw.KEY_S, glfw.KEY_C, glfw.KEY_X, glfw.KEY_G, glfw.KEY_O):
            press(viewer, key)
            assert viewer.dirty
            viewer.draw(screen)
            assert not viewer.dirty
    finally:
        screen.release()


def test_screenshot_key_writes_the_current_view(egl_viewer, tmp_path):
    viewer = egl_viewer(screenshot_dir=tmp_path / "shots")
    press(viewer, glfw.KEY_P)
    press(viewer, glfw.KEY_F12)
    shots = sorted((tmp_path / "shots").glob("orbitview-*.png"))
    assert len(shots) == 2
    image = np.asarray(Image.open(shots[0]).convert("RGB"))
    assert image.shape == (SIZE[1], SIZE[0], 3)
    assert np.array_equal(image, viewer.image())


def test_quit_keys_call_on_quit(egl_viewer):
    calls = []
    viewer = egl_viewer(on_quit=lambda: calls.append(1))
    press(viewer, glfw.KEY_Q)
    press(viewer, glfw.KEY_ESCAPE)
    assert calls == [1, 1]


# --- clipboard, history, bookmarks, tour, snap ------------------------------------------
def test_copy_and_paste_the_camera_as_json(egl_viewer, capsys):
    board = {"text": None}
    clipboard = (lambda: board["text"], lambda text: board.update(text=text))
    viewer = egl_viewer(clipboard=clipboard)
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 100), (200, 150)))
    copied = viewer.camera
    press(viewer, glfw.KEY_C, glfw.MOD_CONTROL)
    assert Camera.from_dict(json.loads(board["text"])) == copied
    press(viewer, glfw.KEY_R)
    assert viewer.camera != copied
    press(viewer, glfw.KEY_V, glfw.MOD_CONTROL)
    assert viewer.camera == copied
    assert "does not look at the model" not in capsys.readouterr().out
    board["text"] = "not a camera"
    press(viewer, glfw.KEY_V, glfw.MOD_CONTROL)
    assert viewer.camera == copied
    assert "the clipboard holds no camera" in capsys.readouterr().err
    board["text"] = json.dumps({**copied.to_dict(), "distance": 1e30})
    press(viewer, glfw.KEY_V, glfw.MOD_CONTROL)
    assert "the pasted camera does not look at the model; F fits it back" in capsys.readouterr().out


def test_undo_and_redo_walk_the_camera_history(egl_viewer):
    viewer = egl_viewer()
    home = viewer.camera
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 100), (200, 150)))
    turned = viewer.camera
    viewer.scroll(0, 1)
    viewer.scroll(0, 1)  # one burst of wheel notches is one step
    zoomed = viewer.camera
    press(viewer, glfw.KEY_Z, glfw.MOD_CONTROL)
    assert viewer.camera == turned
    press(viewer, glfw.KEY_Z, glfw.MOD_CONTROL)
    assert viewer.camera == home
    press(viewer, glfw.KEY_Z, glfw.MOD_CONTROL)
    assert viewer.camera == home
    press(viewer, glfw.KEY_Y, glfw.MOD_CONTROL)
    assert viewer.camera == turned
    press(viewer, glfw.KEY_Z, glfw.MOD_CONTROL | glfw.MOD_SHIFT)
    assert viewer.camera == zoomed


def test_undo_animates(egl_viewer):
    viewer = egl_viewer(transition=0.3)
    home = viewer.camera
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 100), (200, 150)))
    press(viewer, glfw.KEY_Z, glfw.MOD_CONTROL)
    assert viewer.transition is not None
    viewer.advance(0.5)
    assert same_camera(viewer.camera, home)


def test_bookmarks_save_and_recall(egl_viewer, capsys):
    viewer = egl_viewer()
    press(viewer, glfw.KEY_9)
    iso = viewer.camera
    press(viewer, glfw.KEY_F1, glfw.MOD_CONTROL)
    press(viewer, glfw.KEY_R)
    capsys.readouterr()
    press(viewer, glfw.KEY_F2)  # an empty slot: no move, and a line saying so
    assert "no bookmark 2 yet (Ctrl+F2 saves the view as one)" in capsys.readouterr().out
    assert viewer.camera != iso
    press(viewer, glfw.KEY_F1)
    assert viewer.camera == iso


def test_bookmarks_file_is_saved_on_change_and_loaded_at_start(egl_viewer, tmp_path):
    views = tmp_path / "views" / "bookmarks.json"
    viewer = egl_viewer(views_file=views)
    assert not views.exists()
    press(viewer, glfw.KEY_7)
    press(viewer, glfw.KEY_F3, glfw.MOD_CONTROL)
    press(viewer, glfw.KEY_3)
    press(viewer, glfw.KEY_F1, glfw.MOD_CONTROL)
    data = json.loads(views.read_text())
    assert len(data) == 3 and data[1] is None  # entry i is slot i + 1
    assert Camera.from_dict(data[0]).orientation == standard_orientation("right")
    assert Camera.from_dict(data[2]).orientation == standard_orientation("top")
    again = egl_viewer(views_file=views)
    assert sorted(again.bookmarks) == [1, 3]
    press(again, glfw.KEY_F3)
    assert again.camera.orientation == standard_orientation("top")


def test_an_unreadable_bookmarks_file_is_reported_and_not_overwritten(egl_viewer, tmp_path, capsys):
    views = tmp_path / "views.json"
    views.write_text("{ this is not json")
    viewer = egl_viewer(views_file=views)
    assert "cannot read the bookmarks" in capsys.readouterr().err
    press(viewer, glfw.KEY_F1, glfw.MOD_CONTROL)
    assert views.read_text() == "{ this is not json"
    assert 1 in viewer.bookmarks


def test_tour_loops_through_the_bookmarks_until_any_input(egl_viewer, capsys):
    viewer = egl_viewer()
    press(viewer, glfw.KEY_T)
    assert viewer.tour is None  # needs two bookmarks
    assert "two or more bookmarks" in capsys.readouterr().out
    for key, slot in (
        (glfw.KEY_1, glfw.KEY_F1),
        (glfw.KEY_3, glfw.KEY_F2),
        (glfw.KEY_7, glfw.KEY_F3),
    ):
        press(viewer, key)
        press(viewer, slot, glfw.MOD_CONTROL)
    press(viewer, glfw.KEY_T)
    assert viewer.tour is not None and viewer.animating
    seen = []
    for _ in range(30):
        viewer.advance(0.25)
        seen.append(viewer.camera.orientation)
    assert len({tuple(q) for q in seen}) > 20  # it moves
    # at the start of its second lap it is back at the first bookmark
    assert abs(
        glm.dot(viewer.tour.path.at(0.0).orientation, viewer.bookmarks[1].orientation)
    ) == pytest.approx(1.0)
    viewer.key(glfw.KEY_LEFT_SHIFT, glfw.PRESS, 0)  # a modifier alone does not stop it
    press(viewer, glfw.KEY_P)  # nor does a screenshot of it
    assert viewer.tour is not None
    assert viewer.tour is not None
    viewer.key(glfw.KEY_A, glfw.PRESS, 0)  # an unbound key does
    assert viewer.tour is None and not viewer.animating
    press(viewer, glfw.KEY_T)
    viewer.scroll(0, 1)
    assert viewer.tour is None
    press(viewer, glfw.KEY_T)
    press(viewer, glfw.KEY_T)  # T again stops it too
    assert viewer.tour is None
    press(viewer, glfw.KEY_T)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, 100.0)
    assert viewer.tour is None


def test_snap_lands_a_drag_near_a_standard_view_on_it(egl_viewer):
    viewer = egl_viewer(transition=0.2)
    press(viewer, glfw.KEY_N)
    assert viewer.snap
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((200, 150), (208, 152)))  # a few degrees
    assert viewer.camera.orientation != standard_orientation("front")
    assert viewer.transition is not None  # SLERPing onto it
    viewer.advance(0.3)
    assert abs(glm.dot(viewer.camera.orientation, standard_orientation("front"))) == pytest.approx(
        1.0, abs=1e-6
    )
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 150), (250, 150)), t0=10.0)  # far away
    assert viewer.transition is None
    press(viewer, glfw.KEY_R)
    viewer.advance(1.0)
    press(viewer, glfw.KEY_N)
    assert not viewer.snap
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((200, 150), (208, 152)), t0=20.0)
    assert viewer.transition is None
    assert viewer.camera.orientation != standard_orientation("front")


def test_snap_ignores_zoom_drags(egl_viewer):
    viewer = egl_viewer()
    press(viewer, glfw.KEY_N)
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((200, 150), (206, 150)))
    snapped = viewer.camera
    assert snapped.orientation == standard_orientation("front")
    drag(viewer, glfw.MOUSE_BUTTON_RIGHT, line((200, 150), (200, 100)), t0=5.0)
    assert viewer.camera.distance < snapped.distance  # the zoom stays
    assert viewer.history.current == viewer.camera


# --- files, window, title ---------------------------------------------------------------
def test_a_bad_file_is_reported_and_the_model_stays(egl_viewer, tmp_path, capsys):
    viewer = egl_viewer()
    model, camera = viewer.model, viewer.camera
    assert not viewer.open_files([tmp_path / "missing.stl"])
    assert "missing.stl" in capsys.readouterr().err
    assert viewer.model is model and viewer.camera == camera
    assert viewer.files == [BUNNY, tmp_path / "missing.stl"] and viewer.index == 0


def test_the_window_drop_callback_opens_files(egl_viewer, tmp_path, capsys):
    from orbitview.app.window import Window

    viewer = egl_viewer()
    model = viewer.model
    bad = tmp_path / "bad.obj"
    bad.write_text("this is no obj\n")
    window = SimpleNamespace(viewer=viewer)
    Window._dropped(window, [str(tmp_path / "nothing.ply")])
    assert viewer.model is model
    assert "nothing.ply" in capsys.readouterr().err
    Window._dropped(window, [str(DATA / "box.obj")])
    assert viewer.model.name == "box.obj" and viewer.index == 2  # nothing.ply stays at 1


def test_next_and_previous_skip_bad_files(egl_viewer, tmp_path, capsys):
    bad = tmp_path / "bad.stl"
    bad.write_bytes(b"\x00" * 10)
    viewer = egl_viewer([BUNNY, bad, DATA / "box.obj", tmp_path / "gone.ply"])
    assert viewer.model.name == "bunny.ply"
    press(viewer, glfw.KEY_RIGHT)
    assert viewer.model.name == "box.obj"
    assert "bad.stl" in capsys.readouterr().err
    press(viewer, glfw.KEY_PAGE_DOWN)  # gone.ply is skipped, round to the bunny
    assert viewer.model.name == "bunny.ply"
    assert "gone.ply" in capsys.readouterr().err
    press(viewer, glfw.KEY_LEFT)
    assert viewer.model.name == "box.obj"
    press(viewer, glfw.KEY_PAGE_UP)
    assert viewer.model.name == "bunny.ply"
    assert capsys.readouterr().err == ""  # each bad file is reported once
    assert [Path(f).name for f in viewer.files] == ["bunny.ply", "bad.stl", "box.obj", "gone.ply"]
    bad.write_bytes((DATA / "teapot.stl").read_bytes())  # it finished downloading
    press(viewer, glfw.KEY_RIGHT)
    assert viewer.model.name == "bad.stl" and capsys.readouterr().err == ""
    bad.write_bytes(b"\x00" * 10)  # broken again: reported again
    press(viewer, glfw.KEY_RIGHT)
    press(viewer, glfw.KEY_LEFT)
    assert viewer.model.name == "bunny.ply" and "bad.stl" in capsys.readouterr().err


def test_the_first_good_file_of_many_is_shown(egl_viewer, tmp_path):
    viewer = egl_viewer([tmp_path / "a.stl", tmp_path / "b.obj", DATA / "box.obj"])
    assert viewer.model.name == "box.obj"


def test_meshes_from_python(egl_viewer):
    import trimesh

    box = trimesh.creation.box()
    viewer = egl_viewer([(box.vertices, box.faces)])
    assert viewer.model.triangle_count == 12
    viewer = egl_viewer([trimesh.Scene([box, trimesh.creation.icosphere()])])
    assert viewer.model.triangle_count > 12
    assert viewer.image().std() > 5


def test_title_names_the_file_and_triangles_and_the_frame_time_while_moving(egl_viewer):
    viewer = egl_viewer()
    assert viewer.title().startswith("bunny.ply - 16,301 triangles")
    assert "ms/frame" not in viewer.title()
    viewer.cursor_pos(100, 100, 0.0)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, 0.0)
    viewer.image()
    assert "ms/frame" in viewer.title()
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, 0.1)
    assert "ms/frame" not in viewer.title()


def test_resize_keeps_the_aspect_and_survives_zero(egl_viewer, offscreen):
    viewer = egl_viewer()
    camera = viewer.camera
    viewer.resize((0, 0), (0, 0))  # minimised
    assert viewer.framebuffer_size == SIZE
    viewer.resize((1, 1), (1, 1))
    assert viewer.image().shape == (1, 1, 3)
    viewer.resize((600, 200), (300, 100))  # HiDPI: 2 framebuffer pixels per window pixel
    assert viewer.style.ui_scale == 2.0
    assert viewer.manipulator.width == 600 and viewer.manipulator.height == 200
    assert viewer.image().shape == (200, 600, 3)
    assert viewer.camera == camera
    screen = offscreen.ctx.simple_framebuffer((600, 200))
    try:
        viewer.draw(screen)
    finally:
        screen.release()


def test_a_left_drag_after_a_hidpi_resize_uses_framebuffer_pixels(egl_viewer):
    viewer = egl_viewer()
    viewer.resize((800, 600), (400, 300))
    home = viewer.camera
    reference = CameraManipulator(home, 800, 600, scene_radius=viewer.model.radius)
    points = line((200, 300), (500, 300))
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, points)
    reference.cursor_pos(*points[0], 0.0)
    reference.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, 0.0)
    for x, y in points[1:]:
        reference.cursor_pos(x, y)
    assert viewer.camera.orientation == reference.camera.orientation
    turned = math.degrees(glm.angle(viewer.camera.orientation))
    assert turned == pytest.approx(270 / 600 * 180, abs=1.0)  # half-height drag: 90 deg


def test_idle_viewer_needs_no_frames(egl_viewer):
    viewer = egl_viewer()
    viewer.image()
    viewer.dirty = False
    assert not viewer.advance(0.1)
    viewer.cursor_pos(10, 10, 0.0)  # hovering moves nothing
    assert not viewer.advance(0.1)
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 100), (150, 100)))
    assert viewer.advance(0.0)


def test_set_model_keeps_mode_and_inertia_and_resets_camera(egl_viewer):
    viewer = egl_viewer([BUNNY, DATA / "box.obj"])
    press(viewer, glfw.KEY_M)
    press(viewer, glfw.KEY_I)
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((100, 100), (150, 100)))
    press(viewer, glfw.KEY_RIGHT)
    assert viewer.manipulator.mode is Mode.ARCBALL
    assert not viewer.manipulator.inertia_enabled
    assert viewer.camera.orientation == standard_orientation("front")
    assert viewer.history.undo() is None


def test_pasting_a_non_finite_camera_is_an_error_not_a_crash(egl_viewer, capsys):
    clipboard = {"text": '{"target": [NaN, 0, 0], "distance": 2}'}
    viewer = egl_viewer(clipboard=(lambda: clipboard["text"], lambda t: None))
    before = viewer.camera
    press(viewer, glfw.KEY_V, glfw.MOD_CONTROL)
    viewer.advance(0.1)
    assert viewer.camera == before
    assert "the clipboard holds no camera" in capsys.readouterr().err


def test_plus_and_minus_change_the_point_size_within_its_range(egl_viewer, capsys):
    from orbitview.gl.frame import DEFAULT_POINT_SIZE, POINT_SIZE_RANGE

    viewer = egl_viewer()
    style = viewer.style
    assert style.point_size == DEFAULT_POINT_SIZE
    press(viewer, glfw.KEY_EQUAL)
    assert style.point_size == pytest.approx(DEFAULT_POINT_SIZE * 1.25)
    assert "point size 3.8 pixels" in capsys.readouterr().out
    press(viewer, glfw.KEY_KP_ADD)  # '+' on the keypad, and Shift+'=' (the '+' of US keyboards)
    press(viewer, glfw.KEY_EQUAL, mods=glfw.MOD_SHIFT)
    assert style.point_size == pytest.approx(DEFAULT_POINT_SIZE * 1.25**3)
    for _ in range(40):
        press(viewer, glfw.KEY_MINUS)
    assert style.point_size == POINT_SIZE_RANGE[0]
    for _ in range(40):
        press(viewer, glfw.KEY_KP_ADD)
    assert style.point_size == POINT_SIZE_RANGE[1]


def test_paths_that_cannot_be_mesh_files_are_reported_at_the_start(tmp_path, capsys):
    from orbitview.errors import LoadError
    from orbitview.io.files import usable_paths

    assert usable_paths([tmp_path / "typo.stl", BUNNY, tmp_path]) == [BUNNY]
    err = capsys.readouterr().err
    assert "typo.stl: no such file (check the path and the spelling); skipped" in err
    assert f"{tmp_path}: a folder with no mesh files in it (supported: " in err
    assert "; skipped" in err
    with pytest.raises(LoadError, match=r"typo\.stl: no such file"):
        usable_paths([tmp_path / "typo.stl", tmp_path / "other.stl"])


def test_a_folder_stands_for_the_mesh_files_in_it(tmp_path):
    from orbitview.io.files import usable_paths

    (tmp_path / "sub").mkdir()
    for name in ("b.stl", "a.ply", "sub/c.obj", "notes.txt"):
        (tmp_path / name).write_bytes(b"x")
    assert usable_paths([tmp_path]) == [
        tmp_path / "a.ply",
        tmp_path / "b.stl",
        tmp_path / "sub" / "c.obj",
    ]


def screen_position(viewer, point):
    """Framebuffer pixel (top-left origin) where the world `point` is drawn."""
    width, height = viewer.framebuffer_size
    near, far = viewer.renderer.clip_planes(viewer.camera)
    projection = viewer.camera.projection_matrix(width / height, near, far)
    clip = projection * viewer.camera.view_matrix() * glm.vec4(point, 1.0)
    ndc = glm.vec3(clip) / clip.w
    return (ndc.x + 1) / 2 * width - 0.5, height - 1 - ((ndc.y + 1) / 2 * height - 0.5)


def test_double_click_turns_about_the_clicked_point_without_moving_it(egl_viewer):
    viewer = egl_viewer()
    home = viewer.camera
    pixel = (250.0, 170.0)  # on the bunny, off the centre
    point = viewer.pick(*pixel)
    assert point is not None
    for t in (10.0, 10.1):  # a double click
        viewer.cursor_pos(*pixel, t)
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, t)
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, t + 0.02)
    viewer.advance(1.0)
    assert viewer.camera == home  # nothing jumps
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((200, 150), (260, 110)), t0=20.0)
    assert viewer.camera.orientation != home.orientation  # it turned...
    x, y = screen_position(viewer, point)
    assert (x, y) == pytest.approx(pixel, abs=0.5)  # ...about the point, which stayed put
    press(viewer, glfw.KEY_R)  # reset: about the centre again
    drag(viewer, glfw.MOUSE_BUTTON_LEFT, line((200, 150), (260, 110)), t0=30.0)
    assert glm.distance(viewer.camera.target, home.target) < 1e-6


def test_a_message_is_drawn_over_the_window_picture_but_not_into_screenshots(egl_viewer):
    viewer = egl_viewer()
    clean = viewer.image()
    viewer.say("wireframe on")
    assert [p.lines for p in viewer.text_panels()] == [("wireframe on",)]
    viewer.render_frame()  # as the window draws it
    shown = viewer.target.read()
    corner = (slice(SIZE[1] - 50, SIZE[1]), slice(0, SIZE[0] // 2))  # bottom-left
    assert (np.abs(shown[corner].astype(int) - clean[corner]).max(axis=2) > 40).sum() > 50
    assert np.array_equal(viewer.image(), clean)  # screenshots stay clean
    since = viewer.messages.current[1]
    assert viewer.text_panels(now=since + 2.25)[0].alpha == pytest.approx(0.5)  # fading
    assert viewer.text_panels(now=since + 3.0) == []  # gone


def window_picture(viewer) -> np.ndarray:
    """The frame as the window shows it (messages and help included), as ints."""
    viewer.render_frame()
    return viewer.target.read().astype(int)


def differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > 40


def test_a_message_hides_nothing_just_turned_on(egl_viewer):
    """X: the "axes on" message leaves the gizmo (bottom left) and its labels alone; in a
    small window, a message said while the help is shown leaves every row of it alone."""
    viewer = egl_viewer()
    press(viewer, glfw.KEY_X)
    assert "axes on" in viewer.messages.current[0]
    said = window_picture(viewer)
    viewer.messages.current = None
    gizmo = window_picture(viewer)
    square = (slice(SIZE[1] - 110, SIZE[1]), slice(0, 110))  # the gizmo's corner
    assert differs(said, gizmo)[square].sum() == 0
    assert differs(said, gizmo).sum() > 50  # the message is shown: elsewhere

    small = egl_viewer(size=(240, 180))
    press(small, glfw.KEY_H)
    press(small, glfw.KEY_G)
    assert "grid on" in small.messages.current[0]
    (table,) = small.text_panels()  # one panel: the message its first line, over no row
    assert table.lines[:2] == (small.messages.current[0], "") and table.corner == "centre"
    assert table.lines[2:] == tuple(bindings_text().splitlines())
    press(small, glfw.KEY_H)
    assert [p.lines for p in small.text_panels()] == [(small.messages.current[0],)]


def double_click(viewer, pixel, t):
    for when in (t, t + 0.1):
        viewer.cursor_pos(*pixel, when)
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, when)
        viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, when + 0.02)


def test_double_click_says_the_new_rotation_centre_in_the_files_coordinates(egl_viewer, capsys):
    viewer = egl_viewer()
    pixel = (250.0, 170.0)
    point = np.asarray(viewer.pick(*pixel), dtype=np.float64) + viewer.model.offset
    assert np.abs(viewer.model.offset).max() > 0  # the bunny's file frame is not the centred one
    capsys.readouterr()
    double_click(viewer, pixel, 10.0)
    said = viewer.messages.current[0]
    found = re.fullmatch(r"rotation centre: x=(\S+) y=(\S+) z=(\S+)", said)
    assert found, said
    assert np.array([float(v) for v in found.groups()]) == pytest.approx(point, abs=1e-6)
    assert capsys.readouterr().out == f"orbitview: {said}\n"
    double_click(viewer, (2.0, 2.0), 20.0)  # the background: the model's centre again
    assert viewer.messages.current[0] == "rotation centre: the model's centre"


def test_each_clouds_point_size_follows_its_density_until_plus_or_minus(egl_viewer, tmp_path):
    from orbitview.gl.frame import DEFAULT_POINT_SIZE, point_size_for

    cloud = tmp_path / "tiny.xyz"
    np.savetxt(cloud, np.random.default_rng(1).normal(size=(100, 3)))
    viewer = egl_viewer([cloud, BUNNY])
    assert viewer.style.point_size == pytest.approx(point_size_for(100, SIZE))
    assert viewer.style.point_size > 5.0
    press(viewer, glfw.KEY_RIGHT)
    assert viewer.model.name == "bunny.ply" and viewer.style.point_size == DEFAULT_POINT_SIZE
    press(viewer, glfw.KEY_EQUAL)  # chosen: it stays, cloud or not
    press(viewer, glfw.KEY_RIGHT)
    assert viewer.style.point_size == pytest.approx(DEFAULT_POINT_SIZE * 1.25)


def test_a_dark_model_gets_the_lighter_gradient_and_the_next_the_default(egl_viewer):
    from orbitview.gl.frame import BACKGROUND_TOP, LIGHT_BACKGROUND_TOP, RenderStyle

    viewer = egl_viewer([DATA / "blue_cube.dae", BUNNY])
    assert viewer.style.background_top == LIGHT_BACKGROUND_TOP
    press(viewer, glfw.KEY_RIGHT)
    assert viewer.style.background_top == BACKGROUND_TOP
    white = RenderStyle().with_background((1.0, 1.0, 1.0))
    chosen = egl_viewer([DATA / "blue_cube.dae"], style=white)
    assert chosen.style.background_top == (1.0, 1.0, 1.0)  # chosen: kept


def test_the_new_rotation_centre_is_marked_while_its_message_shows(egl_viewer):
    viewer = egl_viewer()
    pixel = (250, 170)

    def marked(image: np.ndarray) -> int:  # the rulers' yellow, around the clicked pixel
        box = image[pixel[1] - 8 : pixel[1] + 8, pixel[0] - 8 : pixel[0] + 8].astype(int)
        return int(((box[..., 0] > 200) & (box[..., 1] > 150) & (box[..., 2] < 120)).sum())

    assert marked(window_picture(viewer)) == 0
    double_click(viewer, pixel, 10.0)
    assert marked(window_picture(viewer)) >= 25
    assert marked(viewer.image()) == 0  # not in screenshots
    assert viewer.messages.expire(now=viewer.messages.current[1] + 10.0)
    assert marked(window_picture(viewer)) == 0  # gone with its message


def test_stepping_past_a_bad_file_says_skipped_in_the_window_each_time(egl_viewer, tmp_path):
    bad = tmp_path / "bad.stl"
    bad.write_bytes(b"\x00" * 10)
    viewer = egl_viewer([BUNNY, bad, DATA / "box.obj"])
    press(viewer, glfw.KEY_RIGHT)  # first: the error itself, and that it was skipped
    assert viewer.messages.current[0].startswith(f"error: {bad}: ")
    assert viewer.messages.current[0].endswith("; skipped")
    press(viewer, glfw.KEY_LEFT)  # again, the other way: still said
    assert viewer.model.name == "bunny.ply"
    assert viewer.messages.current[0].startswith(f"{bad}: ")
    assert viewer.messages.current[0].endswith("; skipped")
