"""Camera: the view formula, the eye, framing, saving and projection basics."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from pyglm import glm
from scipy.spatial.transform import Rotation

from orbitview.camera.camera import FIT_MARGIN, ORTHOGRAPHIC, PERSPECTIVE, Camera


def mat(m) -> np.ndarray:
    """glm matrices list columns; numpy wants rows."""
    return np.array(m.to_list(), dtype=np.float64).T


def rotation_of(q: glm.quat) -> np.ndarray:
    return Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()


CAMERAS = [
    Camera(),
    Camera(target=(1.0, -2.0, 0.5), distance=7.5, orientation=(0.9, 0.1, -0.3, 0.2)),
    Camera(target=(0, 0, 0), distance=0.01, orientation=glm.angleAxis(1.0, glm.vec3(1, 0, 0))),
    Camera(
        target=(100, 3, -4),
        distance=250.0,
        orientation=glm.angleAxis(2.9, glm.normalize(glm.vec3(1, 2, 3))),
        fov_y=80.0,
        projection=ORTHOGRAPHIC,
    ),
]


@pytest.mark.parametrize("cam", CAMERAS)
def test_view_matrix_is_the_formula(cam: Camera):
    r = rotation_of(cam.orientation)
    t = np.array(cam.target)
    expected = np.eye(4)
    expected[:3, :3] = r
    expected[:3, 3] = -r @ t - np.array([0.0, 0.0, cam.distance])
    assert np.allclose(mat(cam.view_matrix()), expected, atol=1e-4 * max(1.0, np.abs(t).max()))
    assert np.allclose(cam.rotation_matrix(), r, atol=1e-6)


@pytest.mark.parametrize("cam", CAMERAS)
def test_eye_is_at_distance_and_maps_to_the_origin(cam: Camera):
    eye = np.array(cam.eye)
    scale = max(1.0, cam.distance, np.abs(np.array(cam.target)).max())
    assert np.linalg.norm(eye - np.array(cam.target)) == pytest.approx(cam.distance, rel=1e-5)
    at_eye = mat(cam.view_matrix()) @ np.r_[eye, 1.0]
    assert np.allclose(at_eye[:3], 0.0, atol=1e-5 * scale)
    at_target = mat(cam.view_matrix()) @ np.r_[np.array(cam.target), 1.0]
    assert np.allclose(at_target[:3], [0.0, 0.0, -cam.distance], atol=1e-5 * scale)
    up = glm.inverse(cam.orientation) * glm.vec3(0, 1, 0)
    look = glm.lookAt(cam.eye, cam.target, up)
    assert np.allclose(mat(look), mat(cam.view_matrix()), atol=1e-4 * scale)


def box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array(np.meshgrid(*zip(lo, hi, strict=False))).reshape(3, -1).T


def corners_on_screen(cam: Camera, lo: np.ndarray, hi: np.ndarray, aspect: float) -> np.ndarray:
    """Normalised device x, y of the box's corners (within [-1, 1] means on screen)."""
    radius = np.linalg.norm(hi - lo) / 2.0
    clip = mat(cam.projection_matrix(aspect, *cam.clip_planes(radius)))
    view = mat(cam.view_matrix())
    points = [clip @ view @ np.r_[corner, 1.0] for corner in box_corners(lo, hi)]
    return np.array([p[:2] / p[3] for p in points])


@pytest.mark.parametrize("aspect", [0.5, 1.0, 16 / 9])
@pytest.mark.parametrize(
    "cam",
    [
        *CAMERAS[:2],
        dataclasses.replace(CAMERAS[1], fov_y=20.0),
        dataclasses.replace(CAMERAS[1], projection=ORTHOGRAPHIC),
    ],
)
def test_fit_frames_the_projected_box(cam: Camera, aspect: float):
    lo, hi = np.array([-1.0, 2.0, 0.0]), np.array([3.0, 2.5, 9.0])
    fitted = cam.fit((lo, hi), aspect)
    assert np.allclose(np.array(fitted.target), (lo + hi) / 2.0, atol=1e-5)
    assert fitted.orientation == cam.orientation
    reach = np.abs(corners_on_screen(fitted, lo, hi, aspect)).max()
    assert reach <= 1.0 / FIT_MARGIN + 1e-6  # every corner on screen, with the margin
    assert reach >= 1.0 / FIT_MARGIN - 1e-6  # and the box fills the view that far


def test_a_flat_box_fills_the_view_far_better_than_its_bounding_sphere_would():
    lo, hi = np.array([-10.0, -0.1, -10.0]), np.array([10.0, 0.1, 10.0])
    top = Camera(orientation=glm.angleAxis(math.pi / 2, glm.vec3(1, 0, 0))).fit((lo, hi))
    width = np.ptp(corners_on_screen(top, lo, hi, 1.0)[:, 0]) / 2.0
    assert width > 0.9  # a sphere around the plate would leave it at 1 / sqrt(2) = 0.71


def test_fit_over_several_orientations_keeps_the_box_on_screen_in_each():
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([8.0, 1.0, 2.0])
    turn = [glm.angleAxis(2 * math.pi * k / 12, glm.vec3(0, 1, 0)) for k in range(12)]
    fitted = Camera().fit((lo, hi), 16 / 9, orientations=turn)
    reaches = [
        np.abs(corners_on_screen(fitted.with_orientation(q), lo, hi, 16 / 9)).max() for q in turn
    ]
    assert max(reaches) == pytest.approx(1.0 / FIT_MARGIN, abs=1e-6)


def test_fit_survives_a_degenerate_box():
    cam = Camera().fit(((1, 1, 1), (1, 1, 1)))
    assert math.isfinite(cam.distance) and cam.distance > 0


@pytest.mark.parametrize("cam", CAMERAS)
def test_dict_round_trip_through_json(cam: Camera):
    back = Camera.from_dict(json.loads(json.dumps(cam.to_dict())))
    assert back == cam
    assert Camera.from_dict({}) == Camera()


def test_replacing_a_field_keeps_the_orientation_bits():
    cam = CAMERAS[3]
    assert dataclasses.replace(cam, distance=1.0).orientation == cam.orientation


def test_perspective_projection_facts():
    cam = Camera(distance=5.0, fov_y=60.0)
    near, far = 1.0, 10.0
    p = mat(cam.projection_matrix(2.0, near, far))
    assert p[3, 2] == pytest.approx(-1.0)  # divides by depth
    for z, ndc in ((-near, -1.0), (-far, 1.0)):
        v = p @ np.array([0.0, 0.0, z, 1.0])
        assert v[2] / v[3] == pytest.approx(ndc, abs=1e-5)
    top = p @ np.array([0.0, math.tan(math.radians(30.0)) * 4.0, -4.0, 1.0])
    assert top[1] / top[3] == pytest.approx(1.0, abs=1e-5)
    right = p @ np.array([2.0 * math.tan(math.radians(30.0)) * 4.0, 0.0, -4.0, 1.0])
    assert right[0] / right[3] == pytest.approx(1.0, abs=1e-5)


def test_orthographic_projection_facts():
    cam = Camera(distance=5.0, fov_y=60.0, projection=ORTHOGRAPHIC)
    half = cam.ortho_half_height()
    assert half == pytest.approx(5.0 * math.tan(math.radians(30.0)))
    p = mat(cam.projection_matrix(1.5, 1.0, 10.0))
    assert np.allclose(p[3], [0.0, 0.0, 0.0, 1.0])  # no perspective divide
    for depth in (-2.0, -9.0):
        v = p @ np.array([1.5 * half, half, depth, 1.0])
        assert v[:2] == pytest.approx([1.0, 1.0], abs=1e-5)


def test_projection_guards_bad_aspect_and_defaults_planes():
    cam = Camera()
    assert np.all(np.isfinite(mat(cam.projection_matrix(0.0))))
    assert np.all(np.isfinite(mat(cam.projection_matrix(math.nan))))
    near, far = cam.clip_planes(1.0)
    assert 0.0 < near < far
    near, far = Camera(projection=ORTHOGRAPHIC).clip_planes(1.0)
    assert near < far


@pytest.mark.parametrize(
    "kwargs",
    [
        {"distance": 0.0},
        {"distance": -1.0},
        {"distance": math.nan},
        {"distance": math.inf},
        {"fov_y": 0.0},
        {"fov_y": 180.0},
        {"projection": "fisheye"},
    ],
)
def test_camera_rejects_bad_values(kwargs):
    with pytest.raises(ValueError):
        Camera(**kwargs)


def test_camera_is_immutable_and_normalises():
    cam = Camera(orientation=(2.0, 0.0, 0.0, 0.0))
    assert cam.orientation == glm.quat()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cam.distance = 2.0  # type: ignore[misc]
    assert cam.projection == PERSPECTIVE


@pytest.mark.parametrize(
    "changes",
    [
        {"target": (float("nan"), 0.0, 0.0)},
        {"target": (0.0, float("inf"), 0.0)},
        {"orientation": (float("nan"), 0.0, 0.0, 0.0)},
        {"orientation": (0.0, 0.0, 0.0, 0.0)},
    ],
)
def test_camera_rejects_non_finite_or_zero_values(changes):
    with pytest.raises(ValueError):
        Camera(**changes)


def test_from_dict_rejects_what_is_not_an_object():
    with pytest.raises(TypeError):
        Camera.from_dict([1, 2, 3])


def test_depth_of_a_point_agrees_with_the_view_matrix():
    camera = Camera(
        target=(0.3, -0.2, 0.1),
        distance=4.0,
        orientation=glm.angleAxis(0.7, glm.normalize(glm.vec3(1, 2, 3))),
    )
    for point in ((0, 0, 0), (1.0, -2.0, 0.5), (0.3, -0.2, 0.1)):
        expected = -(camera.view_matrix() * glm.vec4(*point, 1.0)).z
        assert abs(camera.depth_of(point) - expected) < 1e-5
    assert Camera(distance=1e30).depth_of((0, 0, 0)) == 1e30  # the float32 matrix gives NaN


@pytest.mark.parametrize("cam", CAMERAS)
@pytest.mark.parametrize("pixel", [(0.5, 0.5), (160.5, 120.5), (301.25, 17.75)])
def test_unproject_inverts_the_projection_of_a_point_drawn_at_a_pixel(cam: Camera, pixel):
    size = (320, 240)
    near, far = cam.clip_planes(2.0)
    depth = 0.37
    point = cam.unproject(*pixel, depth, size, near, far)
    clip = cam.projection_matrix(size[0] / size[1], near, far) * cam.view_matrix()
    seen = clip * glm.vec4(point, 1.0)
    ndc = glm.vec3(seen) / seen.w
    x, y = (ndc.x + 1) / 2 * size[0], (1 - ndc.y) / 2 * size[1]  # top-left origin, y down
    assert (x, y) == pytest.approx(pixel, abs=1e-2)
    assert (ndc.z + 1) / 2 == pytest.approx(depth, abs=1e-4)


def test_unproject_puts_the_screen_centre_on_the_view_axis():
    cam = Camera(target=(1, 2, 3), distance=5.0, orientation=glm.angleAxis(0.4, glm.vec3(0, 1, 0)))
    point = cam.unproject(160.0, 120.0, 0.5, (320, 240))
    axis = glm.normalize(cam.target - cam.eye)
    assert glm.length(glm.cross(glm.normalize(point - cam.eye), axis)) < 1e-4


def test_screen_axes_and_units_per_pixel_are_what_a_pan_moves_by():
    cam = Camera(distance=2.0, orientation=glm.angleAxis(1.0, glm.vec3(0, 0, 1)))
    right, up = cam.screen_axes()
    assert np.allclose(cam.orientation * right, [1, 0, 0], atol=1e-6)
    assert np.allclose(cam.orientation * up, [0, 1, 0], atol=1e-6)
    assert cam.units_per_pixel(100) == pytest.approx(2 * 2.0 * math.tan(math.radians(22.5)) / 100)


def test_pivot_target_keeps_the_pivot_where_the_eye_sees_it():
    cam = Camera(target=(0.5, 0, 0), distance=3.0)
    pivot = glm.vec3(1.0, 0.5, -0.2)
    turned = glm.angleAxis(0.8, glm.normalize(glm.vec3(1, 1, 0)))
    moved = dataclasses.replace(cam, orientation=turned, target=cam.pivot_target(pivot, turned))
    before = cam.view_matrix() * glm.vec4(pivot, 1.0)
    after = moved.view_matrix() * glm.vec4(pivot, 1.0)
    assert np.allclose(list(before), list(after), atol=1e-5)
