"""CameraManipulator: turns GLFW-shaped mouse events into a new `Camera` per change.

Conventions (the same as `orbitview.camera.camera` and `orbitview.camera.trackball`):
- window pixels, origin top-left, y down; times in seconds; angles in radians;
- w-first `glm.quat`; rotations from drags are applied in view space
  (orientation = normalize(delta * orientation)); right-handed, world +y is up;
- inputs are the values of `orbitview.camera.inputs` (`MouseButton`, `InputAction`,
  `Modifier`): GLFW's numbers, so a GLFW app passes its callback arguments straight through
  (dropping the window argument), and any other front end maps its events to those names.

Rates: a left drag across the window height turns 180 degrees (trackball, turntable);
a right drag across the height scales the distance by `ZOOM_DRAG_RATE` = 4; one wheel
notch up divides it by `WHEEL_STEP`. Pans move the target by 2*distance*tan(fov_y/2)/height
world units per pixel (orthographic: 2*ortho_half_height/height, the same number here).

Modes (`trackball.Mode`: trackball, arcball, turntable) are switchable at any time, also
mid-drag, without a jump: all work on the one orientation, and a switch re-anchors a drag
in progress at the current pose.
Inertia (`step(dt)`) replays the release velocity (pixels/second over the last
INERTIA_WINDOW, see `orbitview.camera.inertia`) as a decaying drag in the current mode (arcball
spins like the trackball).

Each button runs idle -> pressed (press) -> tracking (first cursor event: records the start
point, moves nothing) -> idle (release). The action of a drag is fixed at its press from
`BINDINGS`. Hostile input (NaN, huge jumps, zero-size windows, stray releases) is ignored
or clamped; the camera is only ever replaced by a finite, valid one.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections import deque
from enum import Enum

from pyglm import glm

from orbitview.camera.bindings import BUTTON_INPUTS, Action, binding_for
from orbitview.camera.camera import Camera
from orbitview.camera.inertia import decay_step, release_velocity
from orbitview.camera.inputs import MODIFIER_MASK, InputAction, Modifier, MouseButton
from orbitview.camera.trackball import (
    Mode,
    arcball_point,
    arcball_rotation,
    drag_rotation,
    turntable_angles,
    turntable_quat,
    turntable_step,
)

ZOOM_DRAG_RATE = math.log(4.0)  #: distance *= exp(rate * dy / height)
WHEEL_STEP = 1.2  #: distance /= WHEEL_STEP ** notches
MIN_DISTANCE_FACTOR = 1e-2  #: closest zoom, times the scene radius
MAX_DISTANCE_FACTOR = 1e2  #: farthest zoom, times the scene radius
PAN_LIMIT_FACTOR = 1e4  #: the target stays this many scene radii from its home
MAX_COORD = 1e6  #: cursor coordinates are clamped to +-this many pixels
MAX_SIZE = 1e5  #: larger window sizes are taken for garbage and ignored
MAX_SCROLL = 20.0  #: notches per scroll event, at most


class ButtonState(Enum):
    IDLE = "idle"
    PRESSED = "pressed"
    TRACKING = "tracking"


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _camera_ok(cam: Camera) -> bool:
    t, q = cam.target, cam.orientation
    return _finite(t.x, t.y, t.z, q.w, q.x, q.y, q.z, cam.distance) and cam.distance > 0.0


@dataclasses.dataclass
class _Drag:
    """One button's drag: what it does and where it started."""

    action: Action
    state: ButtonState = ButtonState.PRESSED
    start: tuple[float, float] = (0.0, 0.0)
    last: tuple[float, float] = (0.0, 0.0)
    start_orientation: glm.quat = dataclasses.field(default_factory=glm.quat)
    angles: tuple[float, float, float] = (0.0, 0.0, 0.0)  # turntable yaw, pitch, roll
    history: deque = dataclasses.field(default_factory=lambda: deque(maxlen=64))


class CameraManipulator:
    """Mouse-driven orbit camera. Handlers record events; `camera` is replaced on each change.

    `take_changed()` tells the window whether to redraw; `step(dt)` advances inertia.
    `scene_radius` (default: the start distance / 3, about what `Camera.fit` leaves) sets
    the zoom range [MIN_DISTANCE_FACTOR, MAX_DISTANCE_FACTOR] * radius (widened to include
    the start distance) and the pan limit. `home` is the camera `reset()` returns to.
    """

    def __init__(
        self,
        camera: Camera,
        width: float,
        height: float,
        scene_radius: float | None = None,
        mode: Mode | str = Mode.TRACKBALL,
        inertia_enabled: bool = True,
        up_rotation: glm.quat | None = None,
    ) -> None:
        """`up_rotation` stands the model's up axis on world +y for the turntable
        (`views.up_rotation("z")` for z-up files); the default is y-up."""
        if not _camera_ok(camera):
            raise ValueError("camera must be finite")
        self._camera = camera
        self.home = camera
        self._drags: dict[int, _Drag] = {}
        self.width = self.height = 1.0
        self.resize(width, height)
        if scene_radius is None:
            scene_radius = camera.distance / 3.0  # about what Camera.fit leaves
        if not (_finite(scene_radius) and scene_radius > 0.0):
            raise ValueError(f"scene_radius must be finite and > 0, got {scene_radius}")
        self.scene_radius = float(scene_radius)
        self.min_distance = min(MIN_DISTANCE_FACTOR * self.scene_radius, camera.distance)
        self.max_distance = max(MAX_DISTANCE_FACTOR * self.scene_radius, camera.distance)
        self.mode = Mode(mode)
        self.inertia_enabled = inertia_enabled
        self.up_rotation = glm.quat() if up_rotation is None else glm.normalize(up_rotation)
        self.modifiers = Modifier(0)
        self.version = 0
        self._changed = False
        self._cursor: tuple[float, float] | None = None
        self._spin: tuple[float, float] | None = None  # pixels per second
        #: A world point that rotations turn about, staying where it is on the screen
        #: (the viewer's double-click); None: about the target, the screen's centre.
        self.pivot: glm.vec3 | None = None

    # --- state -------------------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        return self._camera

    @camera.setter
    def camera(self, camera: Camera) -> None:
        """Replace the camera from outside (a saved view); live drags continue from it."""
        if not _camera_ok(camera):
            raise ValueError("camera must be finite")
        self.stop_inertia()
        self._commit(camera)
        self._reanchor()

    def button_state(self, button: MouseButton | int) -> ButtonState:
        drag = self._drags.get(button)
        return drag.state if drag else ButtonState.IDLE

    def drag_action(self, button: MouseButton | int) -> Action | None:
        """What the drag of `button` does (fixed at its press), or None when it is up."""
        drag = self._drags.get(button)
        return drag.action if drag else None

    def take_changed(self) -> bool:
        """True once after any change of the camera (events, inertia, reset)."""
        changed, self._changed = self._changed, False
        return changed

    @property
    def spinning(self) -> bool:
        return self._spin is not None

    def stop_inertia(self) -> None:
        self._spin = None

    def reset(self) -> None:
        """Back to the home camera (the one the manipulator started with)."""
        self.stop_inertia()
        self.pivot = None
        self._commit(self.home)
        self._reanchor()

    def set_mode(self, mode: Mode | str) -> None:
        """Switch rotation mode; a drag in progress continues from the current pose."""
        self.mode = Mode(mode)
        self._reanchor()

    def set_modifiers(self, mods: int) -> None:
        """Modifier bits from the window's key callback (GLFW's scroll callback has none)."""
        self.modifiers = int(mods) & MODIFIER_MASK

    # --- GLFW-shaped callbacks -----------------------------------------------------------
    def mouse_button(
        self,
        button: MouseButton | int,
        action: InputAction | int,
        mods: int = 0,
        time: float | None = None,
    ) -> None:
        """GLFW mouse-button callback: press starts a drag, release ends it."""
        if button not in BUTTON_INPUTS or action not in (InputAction.PRESS, InputAction.RELEASE):
            return
        try:
            self.modifiers = int(mods) & MODIFIER_MASK
        except (TypeError, ValueError):
            self.modifiers = Modifier(0)
        if action == InputAction.PRESS:
            self.stop_inertia()
            input_name = BUTTON_INPUTS[button]
            self._drags[button] = _Drag(binding_for(input_name, self.modifiers))
            return
        drag = self._drags.pop(button, None)
        if drag is None or drag.state is not ButtonState.TRACKING:
            return
        if drag.action is Action.ROTATE and self.inertia_enabled:
            self._spin = release_velocity(drag.history, self._now(time), self.height)

    def cursor_pos(self, x: float, y: float, time: float | None = None) -> None:
        """GLFW cursor callback (window pixels, top-left origin; outside the window is fine)."""
        try:
            x, y = float(x), float(y)
        except (TypeError, ValueError):
            return
        if not _finite(x, y):
            return
        x = min(max(x, -MAX_COORD), MAX_COORD)
        y = min(max(y, -MAX_COORD), MAX_COORD)
        self._cursor = (x, y)
        now = self._now(time)
        for drag in self._drags.values():
            if drag.state is ButtonState.PRESSED:
                drag.state = ButtonState.TRACKING
                self._anchor(drag, (x, y))
            else:
                self._drag_to(drag, x, y)
            self._record(drag, now, x, y)

    def scroll(self, dx: float, dy: float, mods: int | None = None) -> None:
        """GLFW scroll callback: dy > 0 (wheel up) zooms in. Ctrl (in `mods` or the last
        known modifiers) zooms toward the cursor."""
        try:
            notches = float(dy)
        except (TypeError, ValueError):
            return
        if not _finite(notches) or notches == 0.0:
            return
        notches = min(max(notches, -MAX_SCROLL), MAX_SCROLL)
        try:
            held = self.modifiers if mods is None else int(mods) & MODIFIER_MASK
        except (TypeError, ValueError):
            held = Modifier(0)
        action = binding_for("wheel", held)
        if action is Action.NONE:
            return
        anchor = self._cursor if action is Action.ZOOM_TO_CURSOR else None
        self._zoom(WHEEL_STEP ** (-notches), anchor)

    def resize(self, width: float, height: float) -> None:
        """GLFW framebuffer/window-size callback; a zero or bad size keeps the last one."""
        try:
            width, height = float(width), float(height)
        except (TypeError, ValueError):
            return
        if not (_finite(width, height) and 1 <= width <= MAX_SIZE and 1 <= height <= MAX_SIZE):
            return
        if (width, height) != (self.width, self.height):
            self.width, self.height = width, height
            self._reanchor()

    def step(self, dt: float) -> bool:
        """Advance inertia by dt seconds; True when the camera moved.

        The speed decays as exp(-t / INERTIA_TAU) and each step moves by the exact integral
        over its interval, so the path depends only on the elapsed time, not the frame rate.
        """
        if self._spin is None or not _finite(dt) or dt <= 0.0:
            return False
        (dx, dy), self._spin = decay_step(self._spin, dt, self.height)
        before = self._camera
        self._rotate_by(dx, dy)
        return self._camera is not before

    # --- internals ---------------------------------------------------------------------
    @staticmethod
    def _now(time: float | None) -> float:
        if time is None:
            return _time.monotonic()
        try:
            return float(time)
        except (TypeError, ValueError):
            return math.nan

    def _commit(self, camera: Camera) -> None:
        if camera is self._camera or not _camera_ok(camera):
            return
        if camera != self._camera:
            self._camera = camera
            self.version += 1
            self._changed = True

    def _replace(self, **changes: object) -> None:
        try:
            camera = dataclasses.replace(self._camera, **changes)
            if self.pivot is not None and "orientation" in changes and "target" not in changes:
                target = self._camera.pivot_target(self.pivot, camera.orientation)
                camera = dataclasses.replace(camera, target=target)
        except (ValueError, TypeError, OverflowError):
            return
        self._commit(camera)

    def _anchor(self, drag: _Drag, point: tuple[float, float]) -> None:
        drag.start = drag.last = point
        drag.start_orientation = self._camera.orientation
        drag.angles = self._turntable_angles()

    def _reanchor(self) -> None:
        for drag in self._drags.values():
            if drag.state is ButtonState.TRACKING:
                self._anchor(drag, drag.last)

    def _record(self, drag: _Drag, now: float, x: float, y: float) -> None:
        if drag.action is not Action.ROTATE:
            return
        if not math.isfinite(now) or (drag.history and now < drag.history[-1][0]):
            drag.history.clear()
            return
        drag.history.append((now, x, y))

    def _drag_to(self, drag: _Drag, x: float, y: float) -> None:
        step = 2.0 * max(self.width, self.height)  # one event moves at most this far
        dx = min(max(x - drag.last[0], -step), step)
        dy = min(max(y - drag.last[1], -step), step)
        drag.last = (x, y)
        if drag.action is Action.ROTATE:
            if self.mode is Mode.ARCBALL:
                self._arcball(drag, x, y)
            elif self.mode is Mode.TURNTABLE:
                drag.angles = self._turntable(drag.angles, dx, dy)
            else:
                self._rotate_by(dx, dy)
        elif drag.action is Action.PAN:
            self._pan(dx, dy)
        elif drag.action in (Action.ZOOM, Action.ZOOM_TO_CURSOR):
            exponent = min(max(ZOOM_DRAG_RATE * dy / self.height, -50.0), 50.0)
            self._zoom(math.exp(exponent), None)

    def _rotate_by(self, dx: float, dy: float) -> None:
        """A view-space turn for a drag of (dx, dy) pixels in the current mode's sense."""
        if dx == 0.0 and dy == 0.0:
            return
        if self.mode is Mode.TURNTABLE:
            self._turntable(self._turntable_angles(), dx, dy)
            return
        delta = drag_rotation(dx, dy, self.height)
        self._replace(orientation=glm.normalize(delta * self._camera.orientation))

    def _arcball(self, drag: _Drag, x: float, y: float) -> None:
        if (x, y) == drag.start:  # back where it started: exactly the start pose
            self._replace(orientation=drag.start_orientation)
            return
        p0 = arcball_point(*drag.start, self.width, self.height)
        p1 = arcball_point(x, y, self.width, self.height)
        q = arcball_rotation(p0, p1) * drag.start_orientation
        self._replace(orientation=glm.normalize(q))

    def _turntable(
        self, angles: tuple[float, float, float], dx: float, dy: float
    ) -> tuple[float, float, float]:
        """Turn the turntable by a drag of (dx, dy) pixels; returns the new angles."""
        angles = turntable_step(angles, dx, dy, self.height)
        self._replace(orientation=glm.normalize(turntable_quat(*angles) * self.up_rotation))
        return angles

    def _turntable_angles(self) -> tuple[float, float, float]:
        """Yaw, pitch, roll of the current view about the model's up axis."""
        return turntable_angles(self._camera.orientation * glm.inverse(self.up_rotation))

    def _pan(self, dx: float, dy: float) -> None:
        """Move the target so the scene follows the cursor by (dx, dy) pixels."""
        right, up = self._camera.screen_axes()
        units = self._camera.units_per_pixel(self.height)
        target = self._camera.target - right * (units * dx) + up * (units * dy)
        offset = target - self.home.target
        limit = PAN_LIMIT_FACTOR * self.scene_radius
        if glm.length(offset) > limit:
            target = self.home.target + glm.normalize(offset) * limit
        self._replace(target=target)

    def _zoom(self, factor: float, anchor: tuple[float, float] | None) -> None:
        """Scale the distance (clamped); with an anchor pixel, keep the point under it fixed."""
        cam = self._camera
        distance = min(max(cam.distance * factor, self.min_distance), self.max_distance)
        if not math.isfinite(distance):
            return
        if anchor is None:
            self._replace(distance=distance)
            return
        f = distance / cam.distance
        ax = min(max(anchor[0], 0.0), self.width) - self.width / 2.0
        ay = min(max(anchor[1], 0.0), self.height) - self.height / 2.0
        right, up = cam.screen_axes()
        offset = (right * ax - up * ay) * cam.units_per_pixel(self.height)
        self._replace(distance=distance, target=cam.target + offset * (1.0 - f))
