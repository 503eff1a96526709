"""The drag-to-rotation maps behind `CameraManipulator`: trackball, arcball and turntable.

Conventions (the same as `orbitview.camera.camera`):
- window pixels, origin top-left, x right, y down; `height` and `width` in pixels;
- view space (eye frame): x right, y up, z toward the viewer; right-handed, world +y up;
- quaternions are w-first `glm.quat`; a camera orientation maps world -> eye, so a rotation
  `delta` expressed in view space is applied as `normalize(delta * orientation)`;
- angles in radians. A drag across the full window height turns the model by
  `RADIANS_PER_HEIGHT` (pi, i.e. 180 degrees) in trackball and turntable mode, so a drag
  of W/4 pixels turns by pi * W / (4 * H); the window width never changes the rate.

Modes (`Mode`, what a left drag uses):
- TRACKBALL: each cursor event composes a small view-space turn (`drag_rotation`);
- ARCBALL: Shoemake's arcball on Bell's sphere + hyperbolic sheet, always computed from the
  orientation saved when the drag started, so dragging out and back restores it exactly;
- TURNTABLE: yaw about the model's up axis (world +y, or z with the manipulator's
  `up_rotation`) and pitch about the screen's horizontal axis, clamped to +-90 degrees.
  Yaw/pitch/roll are read from the current orientation when a turntable drag starts, so
  entering turntable from a rolled pose never jumps; the roll is then levelled lazily,
  shrinking by exp(-LEVEL_RATE * dragged_pixels / height). A level pose never rolls.

Pure functions of numbers and glm values: no window, no GL, no time.
"""

from __future__ import annotations

import math
from enum import Enum

from pyglm import glm

#: Trackball / turntable rate: radians per drag of one window height.
RADIANS_PER_HEIGHT = math.pi
LEVEL_RATE = 3.0  #: turntable: roll *= exp(-rate * dragged_pixels / height)

_X = glm.vec3(1.0, 0.0, 0.0)
_Y = glm.vec3(0.0, 1.0, 0.0)
_Z = glm.vec3(0.0, 0.0, 1.0)


class Mode(Enum):
    """How a left drag rotates; all share the camera's quaternion, so switching never jumps."""

    TRACKBALL = "trackball"  # small view-space rotations composed per cursor event
    ARCBALL = "arcball"  # Shoemake/Bell arcball from the drag-start pose: path independent
    TURNTABLE = "turntable"  # yaw about the up axis, pitch clamped to +-90 deg, roll eased out

    @classmethod
    def _missing_(cls, value: object) -> Mode | None:
        """Accept names in any case: Mode("Arcball") is Mode.ARCBALL."""
        if isinstance(value, str):
            return next((m for m in cls if m.value == value.lower()), None)
        return None


def drag_rotation(dx: float, dy: float, height: float) -> glm.quat:
    """View-space rotation for a small drag of (dx, dy) pixels (trackball step).

    Dragging right turns the model's front to the right (about view +y); dragging down
    turns its front downward (about view +x). The angle is proportional to the pixel length.
    """
    length = math.hypot(dx, dy)
    if length == 0.0 or height <= 0.0:
        return glm.quat()
    angle = RADIANS_PER_HEIGHT * length / height
    return glm.angleAxis(angle, glm.vec3(dy / length, dx / length, 0.0))


def arcball_point(x: float, y: float, width: float, height: float) -> glm.vec3:
    """The unit view-space vector under pixel (x, y) on Shoemake's arcball.

    The ball is centred on the window with radius min(width, height) / 2 pixels. Inside
    d^2 <= r^2 / 2 the point lies on the sphere z = sqrt(r^2 - d^2); outside on Bell's
    hyperbolic sheet z = (r^2 / 2) / d, which joins the sphere smoothly, so the map is
    continuous everywhere (also far outside the window). r = 1 after scaling.
    """
    radius = max(min(width, height) / 2.0, 0.5)
    nx = (x - width / 2.0) / radius
    ny = (height / 2.0 - y) / radius
    d2 = nx * nx + ny * ny
    z = math.sqrt(1.0 - d2) if d2 <= 0.5 else 0.5 / math.sqrt(d2)
    return glm.normalize(glm.vec3(nx, ny, z))


def arcball_rotation(p0: glm.vec3, p1: glm.vec3) -> glm.quat:
    """Shoemake's arcball quaternion q = p1 p0^* = (p0 . p1, p0 x p1).

    It turns by twice the arc from p0 to p1 (a drag from the centre to the ball's rim is
    180 degrees) and depends only on the two points, so a drag is path independent.
    """
    c = glm.cross(p0, p1)
    return glm.normalize(glm.quat(glm.dot(p0, p1), c.x, c.y, c.z))


def turntable_quat(yaw: float, pitch: float, roll: float = 0.0) -> glm.quat:
    """Orientation roll(view z) * pitch(view x) * yaw(world y).

    Yaw turns the model about its up axis (world +y); pitch tilts it about the screen's
    horizontal axis; roll spins the image (turntable mode eases it to zero).
    """
    q = glm.angleAxis(roll, _Z) * glm.angleAxis(pitch, _X) * glm.angleAxis(yaw, _Y)
    return glm.normalize(q)


def turntable_angles(q: glm.quat) -> tuple[float, float, float]:
    """(yaw, pitch, roll) with `turntable_quat(yaw, pitch, roll)` == q (up to sign).

    pitch is in [-pi/2, pi/2]; at exactly +-pi/2 (looking straight along the up axis) yaw
    and roll turn about the same axis, so roll is set to 0 and yaw takes the whole turn.
    """
    m = glm.mat3_cast(glm.normalize(q))  # m[column][row]
    up_x, up_y, up_z = m[1][0], m[1][1], m[1][2]  # image of world +y in view space
    pitch = math.asin(max(-1.0, min(1.0, up_z)))
    roll = math.atan2(-up_x, up_y) if math.hypot(up_x, up_y) > 1e-6 else 0.0
    rest = glm.inverse(glm.angleAxis(pitch, _X)) * glm.inverse(glm.angleAxis(roll, _Z)) * q
    yaw = 2.0 * math.atan2(rest.y, rest.w)
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return yaw, pitch, roll


def turntable_step(
    angles: tuple[float, float, float], dx: float, dy: float, height: float
) -> tuple[float, float, float]:
    """The turntable's (yaw, pitch, roll) after a drag of (dx, dy) pixels: yaw by dx,
    pitch by dy (clamped to +-pi/2), the roll eased out by the length of the drag."""
    yaw, pitch, roll = angles
    rate = RADIANS_PER_HEIGHT / height
    yaw = math.remainder(yaw + rate * dx, 2.0 * math.pi)
    pitch = min(max(pitch + rate * dy, -math.pi / 2.0), math.pi / 2.0)
    roll *= math.exp(-LEVEL_RATE * math.hypot(dx, dy) / height)
    return yaw, pitch, roll
