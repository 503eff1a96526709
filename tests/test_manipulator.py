"""CameraManipulator: expected outcomes per mode, hostile input, recordings and inertia."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pyglm import glm

from orbitview.camera.bindings import BINDINGS, Action, binding_for, bindings_markdown
from orbitview.camera.camera import ORTHOGRAPHIC, PERSPECTIVE, Camera
from orbitview.camera.inertia import INERTIA_TAU
from orbitview.camera.inputs import InputAction, Modifier, MouseButton
from orbitview.camera.manipulator import WHEEL_STEP, ZOOM_DRAG_RATE, ButtonState, CameraManipulator
from orbitview.camera.trackball import Mode

# The manipulator's inputs are values, not GLFW's module: this file never imports glfw.
LEFT, RIGHT, MIDDLE = MouseButton.LEFT, MouseButton.RIGHT, MouseButton.MIDDLE
PRESS, RELEASE = InputAction.PRESS, InputAction.RELEASE
MOD_SHIFT, MOD_CONTROL = Modifier.SHIFT, Modifier.CONTROL

W, H = 800, 600
CX, CY = W / 2, H / 2
RECORDINGS = Path(__file__).parent / "recordings"
X, Y = glm.vec3(1, 0, 0), glm.vec3(0, 1, 0)


# --- helpers ----------------------------------------------------------------------------
def make(mode: Mode = Mode.TRACKBALL, camera: Camera | None = None, **kw) -> CameraManipulator:
    return CameraManipulator(camera or Camera(), W, H, mode=mode, **kw)


def drag(m, path, button=LEFT, mods=0, t0=None, dt=1 / 120, release=True) -> None:
    """Press, visit `path` (the first point only records the start), optionally release."""
    t = t0
    m.mouse_button(button, PRESS, mods, time=t)
    for x, y in path:
        m.cursor_pos(x, y, time=t)
        t = None if t is None else t + dt
    if release:
        m.mouse_button(button, RELEASE, mods, time=None if t is None else t - dt)


def line(start, delta, steps=10):
    return [
        (start[0] + delta[0] * i / steps, start[1] + delta[1] * i / steps) for i in range(steps + 1)
    ]


def qarr(q) -> np.ndarray:
    return np.array([q.w, q.x, q.y, q.z], dtype=np.float64)


def rot_angle(a, b) -> float:
    """Angle of the rotation between two quaternions (sign-insensitive, accurate near 0)."""
    a, b = qarr(a), qarr(b)
    w = float(np.dot(a, b))  # real part of a * conj(b)
    v = b[0] * a[1:] - a[0] * b[1:] - np.cross(a[1:], b[1:])
    return 2.0 * math.atan2(float(np.linalg.norm(v)), abs(w))


def same_rotation(a, b, tol=1e-5) -> bool:
    return rot_angle(a, b) < tol


def view_delta(before: Camera, after: Camera) -> glm.quat:
    """The view-space rotation that took `before` to `after`."""
    return after.orientation * glm.inverse(before.orientation)


def pixel_of(cam: Camera, point) -> np.ndarray:
    clip = cam.projection_matrix(W / H) * cam.view_matrix() * glm.vec4(*point, 1.0)
    ndc = np.array([clip.x, clip.y]) / clip.w
    return np.array([(ndc[0] + 1) / 2 * W, (1 - ndc[1]) / 2 * H])


def point_at_target_depth(cam: Camera, px, py) -> np.ndarray:
    """World point under pixel (px, py) in the plane through the target facing the eye."""
    units = 2 * cam.distance * math.tan(math.radians(cam.fov_y) / 2) / H
    r = cam.rotation_matrix()
    return np.array(cam.target) + units * ((px - CX) * r[0] - (py - CY) * r[1])


def assert_sane(m: CameraManipulator) -> None:
    cam = m.camera
    q = qarr(cam.orientation)
    assert np.all(np.isfinite(q)) and abs(np.linalg.norm(q) - 1) < 1e-6
    r = np.array(glm.mat3(cam.view_matrix()).to_list())
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-5)
    assert np.all(np.isfinite(np.array(cam.target)))
    assert m.min_distance <= cam.distance <= m.max_distance


# --- expected outcomes per mode ---------------------------------------------------------
ROTATIONS = [
    # mode, drag delta from the centre (px), view axis, angle (rad)
    (Mode.TRACKBALL, (W / 4, 0), Y, math.pi * (W / 4) / H),  # 200 px = 60 degrees
    (Mode.TRACKBALL, (-W / 4, 0), Y, -math.pi * (W / 4) / H),
    (Mode.TRACKBALL, (0, H / 4), X, math.pi / 4),  # down turns the front downward
    (Mode.TRACKBALL, (0, -H / 2), X, -math.pi / 2),
    (Mode.TRACKBALL, (90, 120), glm.normalize(glm.vec3(120, 90, 0)), math.pi * 150 / H),
    (Mode.ARCBALL, (W / 4, 0), Y, 2 * math.asin(200 / 300)),  # ball radius min(W,H)/2
    (Mode.ARCBALL, (0, 100), X, 2 * math.asin(100 / 300)),
    (Mode.ARCBALL, (-250, 0), -Y, 2 * math.atan2(250 / 300, 0.5 / (250 / 300))),  # sheet
    (Mode.TURNTABLE, (W / 4, 0), Y, math.pi / 3),
    (Mode.TURNTABLE, (0, H / 4), X, math.pi / 4),
    (Mode.TURNTABLE, (0, -H), X, -math.pi / 2),  # pitch clamps at -90 degrees
]


@pytest.mark.parametrize(("mode", "delta", "axis", "angle"), ROTATIONS)
def test_left_drag_turns_by_the_documented_angle(mode, delta, axis, angle):
    m = make(mode)
    before = m.camera
    drag(m, line((CX, CY), delta))
    got = view_delta(before, m.camera)
    assert same_rotation(got, glm.angleAxis(angle, axis)), (got, angle)
    assert m.camera.distance == before.distance and m.camera.target == before.target


@pytest.mark.parametrize("mode", [Mode.TRACKBALL, Mode.ARCBALL])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotation_is_in_view_space_whatever_the_orientation(mode, seed):
    rng = np.random.default_rng(seed)
    start = Camera(orientation=glm.normalize(glm.quat(*rng.normal(size=4))))
    m = make(mode, start)
    drag(m, line((CX, CY), (W / 4, 0)))
    expected = math.pi / 3 if mode is Mode.TRACKBALL else 2 * math.asin(200 / 300)
    assert same_rotation(view_delta(start, m.camera), glm.angleAxis(expected, Y))


@pytest.mark.parametrize("mode", [Mode.TRACKBALL, Mode.ARCBALL])
def test_no_gimbal_lock_looking_down_the_up_axis(mode):
    top = Camera(orientation=glm.angleAxis(math.pi / 2, X))  # eye above, looking down -y
    before = top.rotation_matrix()
    assert np.allclose(before[2], [0, 1, 0], atol=1e-6)  # view axis is world +y
    m = make(mode, top)
    drag(m, line((CX, CY), (W / 4, 0)))
    after = np.array(glm.mat3(m.camera.view_matrix()).to_list()).T  # rows: eye axes
    # the world axis shown as screen vertical is unchanged...
    assert np.allclose(after[1], before[1], atol=1e-5)
    # ...and the screen-horizontal axis turned about it by the drag angle
    expected = math.pi / 3 if mode is Mode.TRACKBALL else 2 * math.asin(200 / 300)
    assert math.acos(np.clip(after[0] @ before[0], -1, 1)) == pytest.approx(expected, abs=1e-5)


def test_turntable_looking_down_spins_about_the_up_axis_without_roll():
    m = make(Mode.TURNTABLE, Camera(orientation=glm.angleAxis(math.pi / 2, X)))
    drag(m, line((CX, CY), (W / 4, 0)))
    r = m.camera.rotation_matrix()
    assert np.allclose(r[2], [0, 1, 0], atol=1e-5)  # still looking straight down


def test_turntable_never_rolls_a_level_view():
    m = make(Mode.TURNTABLE)
    rng = np.random.default_rng(3)
    for _ in range(20):
        drag(m, [(CX, CY), *rng.uniform(-400, 1200, size=(5, 2))])
        up_in_view = m.camera.rotation_matrix()[:, 1]  # image of world +y
        assert abs(up_in_view[0]) < 1e-5  # world up never leans left or right on screen


def test_turntable_from_a_rolled_pose_does_not_jump_and_levels_lazily():
    rolled = Camera(orientation=glm.angleAxis(0.6, glm.normalize(glm.vec3(0.3, 0.2, 1.0))))
    m = make(Mode.TURNTABLE, rolled)
    drag(m, [(CX, CY), (CX + 1, CY)], release=False)
    assert rot_angle(rolled.orientation, m.camera.orientation) < 2 * math.pi / H  # 1 px, no jump
    for i in range(2, 1500):  # 2.5 window heights: roll shrinks by exp(-3 * 2.5)
        m.cursor_pos(CX + i, CY)
    assert abs(m.camera.rotation_matrix()[0, 1]) < 1e-3  # horizon level after a long drag


@pytest.mark.parametrize("new_mode", list(Mode))
@pytest.mark.parametrize("old_mode", list(Mode))
def test_switching_modes_mid_drag_does_not_jump(old_mode, new_mode):
    m = make(old_mode, Camera(orientation=glm.angleAxis(0.4, glm.vec3(0.6, 0.8, 0.0))))
    drag(m, line((CX, CY), (120, 40)), release=False)
    before = m.camera
    m.set_mode(new_mode)
    m.cursor_pos(CX + 121, CY + 40)
    assert rot_angle(before.orientation, m.camera.orientation) < 0.02
    assert m.mode is new_mode


# --- path (in)dependence ----------------------------------------------------------------
def wiggle(n=200, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, n)
    x = CX + 500 * np.sin(3 * t) + rng.normal(0, 20, n)
    y = CY + 350 * np.sin(5 * t) * np.cos(2 * t) + rng.normal(0, 20, n)
    return [(CX, CY), *zip(x, y, strict=False)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_arcball_out_and_back_is_exact(seed):
    start = Camera(orientation=glm.angleAxis(0.9, glm.normalize(glm.vec3(1, 2, 3))))
    m = make(Mode.ARCBALL, start)
    path = wiggle(seed=seed)
    drag(m, [*path, (5000.0, -3000.0), (CX, CY)], release=False)
    assert m.camera.orientation == start.orientation
    m.cursor_pos(600, 100)
    via_path = m.camera.orientation
    m2 = make(Mode.ARCBALL, start)
    drag(m2, [(CX, CY), (600, 100)])
    assert via_path == m2.camera.orientation  # only the end point matters


def test_trackball_out_and_back_returns_within_tolerance():
    start = Camera(orientation=glm.angleAxis(0.9, glm.normalize(glm.vec3(1, 2, 3))))
    m = make(Mode.TRACKBALL, start)
    path = wiggle()
    drag(m, path + path[::-1])
    assert same_rotation(m.camera.orientation, start.orientation, 1e-5)
    m2 = make(Mode.TRACKBALL, start)
    drag(m2, path)
    assert not same_rotation(m2.camera.orientation, start.orientation, 1e-3)


# --- zoom and pan ----------------------------------------------------------------------
@pytest.mark.parametrize("dy", [-150, -300, 75, 300])
def test_right_drag_zooms_exponentially(dy):
    m = make()
    drag(m, line((CX, CY), (0, dy)), button=RIGHT)
    assert m.camera.distance == pytest.approx(3.0 * math.exp(ZOOM_DRAG_RATE * dy / H), rel=1e-6)
    assert m.camera.orientation == Camera().orientation


@pytest.mark.parametrize("dy", [-1e6, 1e6])
def test_zoom_is_clamped_relative_to_the_scene(dy):
    m = make(scene_radius=2.0)
    drag(m, line((CX, CY), (0, dy), steps=50), button=RIGHT)
    assert m.camera.distance == pytest.approx(0.02 if dy < 0 else 200.0)
    for _ in range(200):
        m.scroll(0, 1e9 if dy < 0 else -1e9)
    assert_sane(m)


@pytest.mark.parametrize("notches", [1, 3, -2, 0.5])
def test_wheel_zooms_per_notch(notches):
    m = make()
    m.scroll(0, notches)
    assert m.camera.distance == pytest.approx(3.0 / WHEEL_STEP**notches)
    assert m.camera.target == Camera().target


@pytest.mark.parametrize("projection", [PERSPECTIVE, ORTHOGRAPHIC])
@pytest.mark.parametrize(("button", "mods"), [(MIDDLE, 0), (LEFT, MOD_SHIFT)])
def test_pan_keeps_the_point_under_the_cursor(projection, button, mods):
    start = Camera(
        orientation=glm.angleAxis(0.7, glm.normalize(glm.vec3(1, 1, 0))),
        target=(0.5, -1, 2),
        projection=projection,
    )
    m = make(camera=start)
    grab = point_at_target_depth(start, 300, 200)
    assert np.allclose(pixel_of(start, grab), [300, 200], atol=1e-3)
    drag(m, line((300, 200), (170, -90)), button=button, mods=mods)
    assert np.allclose(pixel_of(m.camera, grab), [470, 110], atol=1e-2)
    assert m.camera.orientation == start.orientation and m.camera.distance == start.distance


@pytest.mark.parametrize("projection", [PERSPECTIVE, ORTHOGRAPHIC])
@pytest.mark.parametrize("notches", [2, -3])
def test_ctrl_wheel_zooms_toward_the_cursor(projection, notches):
    start = Camera(orientation=glm.angleAxis(-0.5, glm.vec3(0, 1, 0)), projection=projection)
    m = make(camera=start)
    m.cursor_pos(650, 120)
    fixed = point_at_target_depth(start, 650, 120)
    m.scroll(0, notches, MOD_CONTROL)
    assert m.camera.distance == pytest.approx(3.0 / WHEEL_STEP**notches)
    assert np.allclose(pixel_of(m.camera, fixed), [650, 120], atol=1e-2)
    m.set_modifiers(MOD_CONTROL)  # the window may report ctrl from its key callback
    m.scroll(0, 1)
    assert np.allclose(pixel_of(m.camera, fixed), [650, 120], atol=1e-2)


# --- the state machine and hostile input ---------------------------------------------------
def test_button_state_machine_and_first_event_moves_nothing():
    m = make()
    assert m.button_state(LEFT) is ButtonState.IDLE
    m.mouse_button(LEFT, PRESS, 0)
    assert m.button_state(LEFT) is ButtonState.PRESSED
    m.cursor_pos(10, 10)
    assert m.button_state(LEFT) is ButtonState.TRACKING
    assert m.camera == Camera() and not m.take_changed()
    m.cursor_pos(30, 10)
    assert m.take_changed() and not m.take_changed()
    m.mouse_button(LEFT, RELEASE, 0)
    assert m.button_state(LEFT) is ButtonState.IDLE


def test_release_without_press_and_unknown_codes_are_ignored():
    m = make()
    for args in [
        (LEFT, RELEASE, 0),
        (RIGHT, RELEASE, 0),
        (7, PRESS, 0),
        (LEFT, 2, 0),
        (-1, PRESS, 0),
        (LEFT, RELEASE, 255),
    ]:
        m.mouse_button(*args)
    m.cursor_pos(100, 100)
    assert m.camera == Camera() and m.version == 0


def test_two_buttons_at_once_do_both_jobs():
    m = make()
    m.mouse_button(LEFT, PRESS, 0)
    m.mouse_button(RIGHT, PRESS, 0)
    m.cursor_pos(CX, CY)
    m.cursor_pos(CX + 60, CY - 60)
    assert m.camera.orientation != Camera().orientation and m.camera.distance < 3.0
    m.mouse_button(LEFT, RELEASE, 0)
    assert m.button_state(RIGHT) is ButtonState.TRACKING
    q = m.camera.orientation
    m.cursor_pos(CX + 60, CY)
    assert m.camera.orientation == q and m.camera.distance > 2.0


def test_nan_inf_and_bad_sizes_are_ignored():
    m = make()
    drag(m, [(CX, CY), (math.nan, 3), (math.inf, CY), (CX, -math.inf)], release=False)
    assert m.camera == Camera()
    for w, h in [(0, 0), (-5, 10), (math.nan, 100), (100, math.inf)]:
        m.resize(w, h)
        assert (m.width, m.height) == (W, H)
    m.scroll(math.nan, math.nan)
    m.scroll(0, math.inf)
    m.step(math.nan)
    m.step(-1.0)
    assert m.camera == Camera()


def test_huge_jumps_stay_finite():
    m = make()
    drag(m, [(0, 0), (1e300, -1e300), (-1e300, 1e300)], button=MIDDLE)
    drag(m, [(0, 0), (1e300, -1e300), (3, 4)])
    drag(m, [(0, 0), (0, 1e300)], button=RIGHT)
    assert_sane(m)


def test_reset_goes_home():
    start = Camera(distance=5.0, target=(1, 2, 3))
    m = make(camera=start)
    drag(m, line((CX, CY), (100, 40)))
    m.scroll(0, 3)
    m.take_changed()
    m.reset()
    assert m.camera == start and m.take_changed()


@pytest.mark.parametrize("name", ["trackball", "arcball", "turntable", "ArcBall"])
def test_set_mode_by_name(name):
    m = make()
    m.set_mode(name)
    assert m.mode is Mode(name.lower())
    with pytest.raises(ValueError):
        m.set_mode("fly")


def test_random_hostile_events_keep_the_camera_sane():
    """10^5 events: buttons, cursor, scroll, resize, steps, mode switches; hostile values."""
    rng = np.random.default_rng(1234)
    n = 100_000
    kinds = rng.choice(8, size=n, p=[0.1, 0.5, 0.1, 0.05, 0.1, 0.05, 0.05, 0.05])
    vals = rng.normal(0, 400, size=(n, 2)) + np.array([CX, CY])
    hostile = rng.random(n) < 0.05
    specials = np.array([math.nan, math.inf, -math.inf, 1e30, -1e12, 0.0, -1.0])
    vals[hostile] = rng.choice(specials, size=(hostile.sum(), 2))
    ints = rng.integers(-1, 4, size=(n, 3))
    mods = rng.choice([0, 0, 0, MOD_SHIFT, MOD_CONTROL, 255], size=n)
    modes = list(Mode)
    m = make(scene_radius=1.0)
    t = 0.0
    for i in range(n):
        k, (a, b) = kinds[i], vals[i]
        t += 0.004
        if k == 0:
            m.mouse_button(
                int(ints[i, 0]), int(ints[i, 1]) % 3 - (ints[i, 2] < 0), int(mods[i]), time=t
            )
        elif k == 1:
            m.cursor_pos(a, b, time=t)
        elif k == 2:
            m.scroll(a / 400, (b - CY) / 200, int(mods[i]))
        elif k == 3:
            m.resize(a, b)
        elif k == 4:
            m.step(abs(a) / 1e4 if i % 7 else a)
        elif k == 5:
            m.set_mode(modes[i % 3])
        elif k == 6:
            m.mouse_button(LEFT, RELEASE, 0, time=t)
        elif i % 50 == 0:
            m.reset()
        if i % 100 == 0:
            assert_sane(m)
    assert_sane(m)
    assert m.version > 1000  # the events really moved the camera


# --- inertia ---------------------------------------------------------------------------
def flick(m, t0=0.0):
    drag(m, line((CX, CY), (120, 0), steps=12), t0=t0, dt=1 / 120)


def yaw_of(cam: Camera) -> float:
    r = cam.rotation_matrix()
    return math.atan2(r[0, 2], r[0, 0])


def test_release_while_moving_spins_and_decays():
    m = make()
    flick(m)
    assert m.spinning
    angle0 = yaw_of(m.camera)
    steps = [m.step(1 / 60) for _ in range(600)]
    assert steps[0] and not steps[-1] and not m.spinning
    speed = 120 / (12 / 120)  # px/s over the drag's last 0.1 s
    total = math.pi / H * speed * INERTIA_TAU
    assert yaw_of(m.camera) - angle0 == pytest.approx(total, rel=1e-2)


def test_inertia_is_frame_rate_independent_and_deterministic():
    results = []
    for dt in (1 / 30, 1 / 120, 1 / 120):
        m = make()
        flick(m)
        for _ in range(round(1 / dt)):
            m.step(dt)
        results.append(m.camera.orientation)
    assert same_rotation(results[0], results[1], 1e-6)
    assert results[1] == results[2]


def test_press_stops_inertia_and_the_flag_disables_it():
    m = make()
    flick(m)
    m.mouse_button(RIGHT, PRESS, 0)
    assert not m.spinning and not m.step(0.1)
    m2 = make(inertia_enabled=False)
    flick(m2)
    assert not m2.spinning
    m3 = make()
    drag(m3, line((CX, CY), (120, 0)), t0=0.0, release=False)
    m3.mouse_button(LEFT, RELEASE, 0, time=1.0)  # rested before letting go
    assert not m3.spinning


@pytest.mark.parametrize("mode", list(Mode))
def test_inertia_works_in_every_mode(mode):
    m = make(mode)
    flick(m)
    before = m.camera
    assert m.step(0.05) and m.camera != before
    assert_sane(m)


# --- bindings ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "mods", "action"),
    [
        ("left drag", 0, Action.ROTATE),
        ("left drag", MOD_SHIFT, Action.PAN),
        ("left drag", MOD_SHIFT | 16, Action.PAN),  # caps lock does not matter
        ("left drag", MOD_CONTROL, Action.ROTATE),  # unbound combos fall back
        ("middle drag", 0, Action.PAN),
        ("right drag", 0, Action.ZOOM),
        ("wheel", 0, Action.ZOOM),
        ("wheel", MOD_CONTROL, Action.ZOOM_TO_CURSOR),
        ("pedal", 0, Action.NONE),
    ],
)
def test_binding_lookup(name, mods, action):
    assert binding_for(name, mods) is action


def test_bindings_markdown_lists_every_binding():
    text = bindings_markdown()
    lines = text.strip().splitlines()
    assert lines[0].startswith("| Input") and len(lines) == len(BINDINGS) + 2
    assert "| Shift+left drag |" in text and "| Ctrl+wheel |" in text


# --- recordings ---------------------------------------------------------------------------
def replay(path: Path) -> list[tuple[int, Camera, dict[str, list[float]]]]:
    """Feed a recording into a fresh manipulator; return its `expect` lines with the state.

    Format, one event a line (# comments): `button B A MODS [T]`, `cursor X Y [T]`,
    `scroll DX DY [MODS]`, `resize W H`, `step DT`, `mode NAME`, `reset`,
    `camera KEY VALUES...` (before the first event: fields of the start camera), and
    `expect orientation W X Y Z distance D [target X Y Z]`.
    """
    start: dict[str, object] = {}
    m: CameraManipulator | None = None
    checks = []
    for number, raw in enumerate(path.read_text().splitlines(), 1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        op, args = words[0], words[1:]
        if op == "camera":
            values = [float(v) for v in args[1:]]
            start[args[0]] = values if len(values) > 1 else values[0]
            continue
        if m is None:
            m = CameraManipulator(Camera(**start), W, H)  # type: ignore[arg-type]
        nums = [float(v) for v in args] if op not in ("mode", "expect") else []
        if op == "button":
            m.mouse_button(int(nums[0]), int(nums[1]), int(nums[2]), *nums[3:])
        elif op == "cursor":
            m.cursor_pos(*nums)
        elif op == "scroll":
            m.scroll(nums[0], nums[1], *(int(v) for v in nums[2:]))
        elif op == "resize":
            m.resize(*nums)
        elif op == "step":
            m.step(nums[0])
        elif op == "mode":
            m.set_mode(args[0])
        elif op == "reset":
            m.reset()
        elif op == "expect":
            fields: dict[str, list[float]] = {}
            for word in args:
                if word[0].isalpha() and word not in ("nan", "inf"):
                    key = fields.setdefault(word, [])
                else:
                    key.append(float(word))
            checks.append((number, m.camera, fields))
        else:
            raise ValueError(f"{path.name}:{number}: unknown event {op!r}")
    return checks


@pytest.mark.parametrize("name", sorted(p.name for p in RECORDINGS.glob("*.txt")))
def test_recording_replays_to_the_expected_states(name):
    checks = replay(RECORDINGS / name)
    assert checks, "a recording needs at least one expect line"
    for number, cam, fields in checks:
        where = f"{name}:{number}"
        if "orientation" in fields:
            assert same_rotation(cam.orientation, glm.quat(*fields["orientation"]), 1e-6), where
        if "distance" in fields:
            assert cam.distance == pytest.approx(fields["distance"][0], rel=1e-5), where
        if "target" in fields:
            assert np.allclose(np.array(cam.target), fields["target"], atol=1e-5), where


def test_there_are_recordings_of_each_kind():
    names = {p.stem for p in RECORDINGS.glob("*.txt")}
    assert {"rotate_drag", "zoom_drag", "pan_wheel"} <= names
