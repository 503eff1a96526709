"""Pick and measure math (mesh.picking, Camera.project) on a known cube and sphere."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from pyglm import glm

from orbitview.camera.camera import ORTHOGRAPHIC, Camera
from orbitview.io.loader import from_trimesh
from orbitview.mesh.picking import angle, distance, pick_face

#: A pick lies within this of the true surface point (relative to the part's size): what a
#: 24-bit depth buffer's error gives, and what these tests add to the exact point.
PICK_TOL = 1e-4


def cube(offset=(0.0, 0.0, 0.0)):
    mesh = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    mesh.apply_translation(offset)
    return from_trimesh(mesh)


def test_a_pick_on_the_cube_gives_the_surface_point_face_and_normal():
    model = cube()
    true = np.array([0.3, -0.2, 1.0])  # on the +z face
    seen = true + np.array([0.0, 0.0, 0.5 * PICK_TOL])  # the depth buffer's error
    pick = pick_face(model, seen, tol=PICK_TOL)
    assert pick is not None
    assert np.linalg.norm(pick.point - true) < PICK_TOL
    np.testing.assert_allclose(pick.normal, (0.0, 0.0, 1.0), atol=1e-6)
    prim = model.primitives[0]
    corners = prim.positions[prim.indices.reshape(-1, 3)[pick.face]]
    assert np.allclose(corners[:, 2], 1.0)
    assert pick.vertex is None


def test_a_pick_on_the_sphere_is_on_its_surface_with_an_outward_normal():
    model = from_trimesh(trimesh.creation.icosphere(subdivisions=4, radius=1.0))
    direction = np.array([0.3, 0.5, 0.81])
    direction /= np.linalg.norm(direction)
    # The drawn surface is the facets: hit the facet along the direction, not the sphere.
    prim = model.primitives[0]
    tri = prim.positions[prim.indices.reshape(-1, 3)].astype(np.float64)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    # A ray from inside a convex solid leaves it through the nearest of its planes ahead.
    ahead = n @ direction > 0
    true = direction * np.min(np.einsum("ij,ij->i", n, tri[:, 0])[ahead] / (n @ direction)[ahead])
    pick = pick_face(model, true * (1 + 0.5 * PICK_TOL), tol=PICK_TOL)
    assert pick is not None
    assert np.linalg.norm(pick.point - true) < PICK_TOL
    assert abs(np.linalg.norm(pick.point) - 1.0) < 0.01  # the facets are within 1% of r
    assert np.dot(pick.normal, direction) > 0.99


def test_a_mesh_far_from_the_origin_gives_its_own_coordinates():
    far = np.array([1e6, -2e6, 1e6])
    model = cube(far)
    np.testing.assert_allclose(model.offset, far)
    true = far + np.array([1.0, 0.25, -0.5])  # on the +x face, in the file's coordinates
    pick = pick_face(model, true - model.offset, tol=PICK_TOL)
    assert pick is not None
    assert np.linalg.norm(pick.point - true) < PICK_TOL
    np.testing.assert_allclose(pick.normal, (1.0, 0.0, 0.0), atol=1e-6)


def test_nothing_is_picked_off_the_surface():
    assert pick_face(cube(), np.array([0.0, 0.0, 0.0]), tol=PICK_TOL) is None
    assert pick_face(cube(), np.array([5.0, 0.0, 0.0]), tol=PICK_TOL) is None


def test_project_is_unprojects_inverse():
    camera = Camera(target=glm.vec3(0.1, 0.2, 0.0), distance=5.0)
    size, planes = (400, 300), (0.5, 20.0)
    x, y = camera.project((0.3, -0.4, 0.5), size, *planes)
    clip = camera.projection_matrix(4 / 3, *planes) * camera.view_matrix()
    depth = (
        (clip * glm.vec4(0.3, -0.4, 0.5, 1)).z / (clip * glm.vec4(0.3, -0.4, 0.5, 1)).w + 1
    ) / 2
    back = camera.unproject(x, y, depth, size, *planes)
    assert glm.length(back - glm.vec3(0.3, -0.4, 0.5)) < 1e-4


@pytest.mark.parametrize(("gap", "snaps"), [(3.0, True), (5.9, True), (6.5, False), (40.0, False)])
def test_a_pick_snaps_to_the_corner_drawn_within_six_pixels(gap, snaps):
    model = cube()
    # orthographic: a pixel is the same size at the face as at the target
    camera = Camera(distance=8.0, projection=ORTHOGRAPHIC)  # looks down -z at the +z face
    size = (400, 300)

    def to_pixels(p):
        return camera.project(p, size)

    corner = np.array([1.0, 1.0, 1.0])
    # a surface point `gap` pixels left of the corner's pixel, on the +z face
    per_pixel = camera.units_per_pixel(size[1])
    seen = corner - np.array([gap * per_pixel, 0.0, 0.0])
    pick = pick_face(model, seen, tol=PICK_TOL, to_pixels=to_pixels)
    assert pick is not None
    assert (pick.vertex is not None) == snaps
    if snaps:
        np.testing.assert_array_equal(pick.point, corner)


def test_the_distance_between_two_cube_corners_is_the_edge():
    edge = 2.0
    d, delta = distance((-1.0, -1.0, -1.0), (1.0, -1.0, -1.0))
    assert math.isclose(d, edge, rel_tol=1e-4)
    np.testing.assert_allclose(delta, (2.0, 0.0, 0.0))
    far = np.array([1e6, 1e6, 1e6])  # in the file's coordinates, far from the origin
    d, _ = distance(far + np.array([-1, -1, -1]), far + np.array([-1, 1, -1]))
    assert math.isclose(d, edge, rel_tol=1e-4)


def test_a_cube_corners_edges_meet_at_ninety_degrees():
    assert abs(angle((1, -1, -1), (-1, -1, -1), (-1, 1, -1)) - 90.0) < 0.1
    assert (
        abs(angle((1, 1, 1), (-1, -1, -1), (1, -1, -1)) - 54.73561) < 0.1
    )  # a space diagonal and an edge
    assert math.isnan(angle((0, 0, 0), (0, 0, 0), (1, 0, 0)))


# --- the viewer's pick mode, on an EGL context: the real full-detail depth buffer --------
def far_cube_file(tmp_path, offset=(1e6, -2e6, 1e6)):
    path = tmp_path / "far-cube.stl"
    mesh = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    mesh.apply_translation(offset)
    mesh.export(path)
    return path, np.array(offset)


@pytest.mark.egl
def test_pick_mode_shows_and_copies_the_files_coordinates(egl_viewer, tmp_path):
    import glfw

    path, offset = far_cube_file(tmp_path)
    copied = []
    viewer = egl_viewer([path], clipboard=(lambda: None, copied.append))
    assert not viewer.pick_mode.on
    viewer.key(glfw.KEY_D, glfw.PRESS, 0)
    assert viewer.pick_mode.on
    viewer.cursor_pos(200.0, 150.0, 1.0)  # the middle: the face the front view sees
    pick = viewer.pick_mode.current(viewer)
    assert pick is not None
    axis = int(np.argmax(np.abs(pick.normal)))
    np.testing.assert_allclose(np.abs(pick.normal[axis]), 1.0, atol=1e-6)
    local = pick.point - offset  # the file's coordinates, less the cube's centre
    # on the face, to the depth buffer's precision (2e-3 of the size); inside it
    assert abs(local[axis] - np.sign(pick.normal[axis])) < 2e-3
    assert np.all(np.abs(local) < 1.0 + 2e-3)
    assert any(line.startswith("pick: x=") for p in viewer.text_panels() for line in p.lines)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, 2.0)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, 2.05)
    assert copied == [pick.text()]
    assert f"x={pick.point[0]:.10g}" in copied[0]


@pytest.mark.egl
def test_a_pick_near_a_drawn_corner_snaps_to_it(egl_viewer, tmp_path):
    path, offset = far_cube_file(tmp_path)
    viewer = egl_viewer([path])
    viewer.run_command("pick")
    camera, size = viewer.camera, viewer.framebuffer_size
    planes = viewer.renderer.clip_planes(camera)
    # The front view of a z-up STL looks along +y at the -y face, x right, z up: its
    # top-right corner, in the centred frame.
    corner = np.array([1.0, -1.0, 1.0])
    x, y = camera.project(corner, size, *planes)
    viewer.cursor_pos(x - 3.0, y + 3.0, 1.0)  # inside the face, ~4 pixels from the corner
    pick = viewer.pick_mode.current(viewer)
    assert pick is not None and pick.vertex is not None
    np.testing.assert_allclose(pick.point, offset + corner, atol=1e-6)


@pytest.mark.egl
def test_pick_mode_off_looks_nothing_up(egl_viewer, monkeypatch):
    viewer = egl_viewer()
    calls = []
    monkeypatch.setattr(viewer, "pick", lambda x, y: calls.append((x, y)))
    viewer.cursor_pos(200.0, 150.0, 1.0)
    viewer.image()
    assert calls == [] and viewer.text_panels() == []
    assert viewer.last_frame.rulers == ()  # and no ruler is built or drawn


@pytest.mark.egl
@pytest.mark.parametrize("projection_key", [None, "KEY_O"])
def test_picks_on_a_sphere_lie_on_it_in_both_projections(egl_viewer, tmp_path, projection_key):
    import glfw

    centre = np.array([1e6, 5e5, -3e5])
    path = tmp_path / "sphere.stl"
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=10.0)
    sphere.apply_translation(centre).export(path)
    viewer = egl_viewer([path])
    if projection_key is not None:
        viewer.key(getattr(glfw, projection_key), glfw.PRESS, 0)
        viewer.key(getattr(glfw, projection_key), glfw.RELEASE, 0)
    assert viewer.camera.projection == ("orthographic" if projection_key else "perspective")
    viewer.run_command("pick")
    for pixel in ((200.0, 150.0), (230.0, 120.0), (170.0, 175.0)):
        viewer.cursor_pos(*pixel, 1.0)
        pick = viewer.pick_mode.current(viewer)
        assert pick is not None
        # on the facets: within 1% of the sphere's radius (a facet's sag is ~0.3%)
        assert abs(np.linalg.norm(pick.point - centre) - 10.0) < 0.1
        assert np.dot(pick.normal, (pick.point - centre) / 10.0) > 0.99


def click(viewer, x, y, t):
    import glfw

    viewer.cursor_pos(x, y, t)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0, t)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0, t + 0.05)


def click_near_corner(viewer, corner, t):
    """A click 2 pixels inside the front face from `corner` (centred frame): it snaps."""
    camera, size = viewer.camera, viewer.framebuffer_size
    x, y = camera.project(corner, size, *viewer.renderer.clip_planes(camera))
    click(viewer, x - 2.0 * np.sign(corner[0]), y + 2.0 * np.sign(corner[2]), t)


@pytest.mark.egl
def test_measured_cube_edge_and_corner_angle(egl_viewer, tmp_path):
    path, offset = far_cube_file(tmp_path)
    viewer = egl_viewer([path])
    viewer.run_command("measure")
    # the front (-y) face's top edge, then down its left edge: one ruler, 3 points
    for t, corner in enumerate(((1, -1, 1), (-1, -1, 1), (-1, -1, -1))):
        click_near_corner(viewer, np.array(corner, dtype=float), 10.0 * (t + 1))
        if t == 1:
            (first, _), (second, _) = viewer.measure.rulers[-1]
            np.testing.assert_allclose(first, offset + np.array([1, -1, 1]), atol=1e-6)
            length, delta = distance(first, second)
            assert math.isclose(length, 2.0, rel_tol=1e-4)
            np.testing.assert_allclose(delta, (-2.0, 0.0, 0.0), atol=1e-6)
            assert viewer.measure.drawn(viewer.model)[0].label.startswith("2 units")
    points = [p for p, _ in viewer.measure.rulers[-1]]
    assert abs(angle(*points) - 90.0) < 0.1
    assert viewer.measure.drawn(viewer.model)[0].label == "90.00 deg"
    # the rulers stay while the camera turns; Shift+U clears them
    viewer.run_command("view iso")
    assert len(viewer.measure.drawn(viewer.model)) == 1
    import glfw

    quits = []
    viewer.on_quit = lambda: quits.append(1)
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS, 0)  # Esc clears the rulers first
    assert viewer.measure.drawn(viewer.model) == () and quits == []
    viewer.key(glfw.KEY_ESCAPE, glfw.PRESS, 0)  # then quits, as before
    assert quits == [1]


def label_pixels(image):
    """Pixels of the rulers' label colour (gl.rulers.LABEL_COLOR), not the model's grey."""
    from orbitview.gl.rulers import LABEL_COLOR

    diff = np.abs(image.astype(int) - np.array(LABEL_COLOR)).max(axis=2)
    return diff < 40


@pytest.mark.egl
def test_a_rulers_label_is_drawn_over_the_model_and_inside_the_picture(egl_viewer, tmp_path):
    path, _ = far_cube_file(tmp_path)
    viewer = egl_viewer([path])
    without = viewer.image()
    assert not label_pixels(without).any()
    viewer.run_command("measure")
    # a ruler across the middle of the face the camera sees: its label over the model
    click(viewer, 150.0, 150.0, 10.0)
    click(viewer, 250.0, 150.0, 20.0)
    image = viewer.image()
    near = label_pixels(image)[130:170, 150:250]  # rows, columns around the midpoint
    assert near.sum() > 20  # the label's text shows: the model does not cover it
    # a ruler whose midpoint is past the picture's right edge keeps its label inside
    viewer.run_command("clear rulers")
    click(viewer, 2.0, 150.0, 30.0)  # background: no point, nothing added
    assert viewer.measure.drawn(viewer.model) == ()
    start = np.array([0.5, -1.0, 0.0])
    far_right = np.array([60.0, -1.0, 0.0])
    viewer.measure.rulers = [[(start, start), (far_right, far_right)]]
    edge = label_pixels(viewer.image())
    # (unclamped, a label centred that far right would be wholly off the picture)
    assert edge[:, -60:].sum() > 20


# --- units: the file's, else --units, else "units" ---------------------------------------
def test_the_unit_a_file_states():
    from pathlib import Path

    from orbitview.io.loader import load

    data = Path(__file__).parent / "data"
    assert load(data / "pyramids.3mf").units == "mm"  # its `unit="millimeter"`
    assert load(data / "Duck.glb").units == "m"  # glTF: metres
    assert load(data / "teapot.stl").units is None  # STL: unitless


def test_units_name_the_measurements():
    from orbitview.app.inspect import MeasureMode, ruler_label

    points = [np.zeros(3), np.array([3.0, 4.0, 0.0])]
    assert ruler_label(points, "mm") == "5 mm  (dx 3, dy 4, dz 0)"
    stl, gltf = cube(), cube()
    gltf.units = "m"
    assert MeasureMode().unit_name(stl) == "units"
    assert MeasureMode().unit_name(gltf) == "m"
    assert MeasureMode("in").unit_name(gltf) == "in"  # --units over the file's


def test_the_units_option_reaches_the_viewer():
    from orbitview.cli.main import build_parser, viewer_options

    args = build_parser().parse_args(["part.stl", "--units", "mm"])
    assert viewer_options(args)["units"] == "mm"
    assert viewer_options(build_parser().parse_args(["part.stl"]))["units"] is None


@pytest.mark.egl
@pytest.mark.parametrize(("window_size", "snaps"), [((800, 600), False), ((400, 300), True)])
def test_the_snap_radius_follows_the_hidpi_scale(offscreen, tmp_path, window_size, snaps):
    """9 framebuffer pixels from a corner: past 6 pixels at scale 1, inside 12 at scale 2."""
    from orbitview.app.viewer import Viewer

    path, _ = far_cube_file(tmp_path)
    viewer = Viewer(offscreen.ctx, (800, 600), window_size, transition=0.0, view="front")
    try:
        assert viewer.open_files([path])
        viewer.run_command("pick")
        camera, size = viewer.camera, viewer.framebuffer_size
        corner = np.array([1.0, -1.0, 1.0])  # the front (-y) face's top-right corner
        x, y = camera.project(corner, size, *viewer.renderer.clip_planes(camera))
        viewer.cursor_pos(x - 9.0, y + 1.0, 1.0)  # framebuffer pixels, as the window sends
        pick = viewer.pick_mode.current(viewer)
        assert pick is not None and (pick.vertex is not None) == snaps
    finally:
        viewer.release()


def test_a_pick_is_the_same_a_chunk_of_faces_at_a_time(monkeypatch):
    from orbitview.mesh import picking

    model = from_trimesh(trimesh.creation.icosphere(subdivisions=3, radius=1.0))
    seen = np.array([0.3, 0.5, 0.81]) / np.linalg.norm([0.3, 0.5, 0.81]) * 0.995
    whole = pick_face(model, seen, tol=0.01)
    monkeypatch.setattr(picking, "_CHUNK", 7)
    chunked = pick_face(model, seen, tol=0.01)
    assert whole is not None and chunked is not None
    assert chunked.face == whole.face and np.array_equal(chunked.point, whole.point)


@pytest.mark.egl
def test_the_next_file_starts_without_the_last_ones_rulers(egl_viewer, tmp_path):
    (tmp_path / "other").mkdir()
    first, second = far_cube_file(tmp_path)[0], far_cube_file(tmp_path / "other")[0]
    viewer = egl_viewer([first, second])
    viewer.run_command("measure")
    click(viewer, 150.0, 150.0, 10.0)
    click(viewer, 250.0, 150.0, 20.0)
    assert len(viewer.measure.drawn(viewer.model)) == 1
    assert viewer.step_file(+1)
    from xvfb import wait_for

    wait_for(lambda: (viewer.advance(0.0), not viewer.measure.rulers)[1], 30, "the next file")
