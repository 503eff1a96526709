"""The camera: a small value object that turns a target, a distance and one unit
quaternion into view and projection matrices.

Conventions (used everywhere in orbitview):
- right-handed world, +y up; the eye looks down its own -z axis;
- `fov_y` is the vertical field of view in degrees; every other angle is in radians;
- quaternions are `glm.quat`, stored w-first (`glm.quat(w, x, y, z)`);
- `orientation` rotates the world about `target` into the eye's frame, so
  view = lookAt(eye on +z at distance, origin, +y up) * mat4(orientation) * translate(-target).

The camera is immutable: every change makes a new one (`dataclasses.replace` or the
`with_*` helpers), so the manipulator's history and saved views are plain values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from pyglm import glm

PERSPECTIVE = "perspective"
ORTHOGRAPHIC = "orthographic"
PROJECTIONS = (PERSPECTIVE, ORTHOGRAPHIC)

#: How much room `fit` leaves around the model's box (1.0 = touching the frame).
FIT_MARGIN = 1.08

_EYE_UP = glm.vec3(0.0, 1.0, 0.0)
_ORIGIN = glm.vec3(0.0, 0.0, 0.0)


def _vec3(value: Any) -> glm.vec3:
    return glm.vec3(*(float(v) for v in value))


def _quat(value: Any) -> glm.quat:
    if isinstance(value, glm.quat):
        q = glm.quat(value)
    else:
        w, x, y, z = (float(v) for v in value)
        q = glm.quat(w, x, y, z)
    length = glm.length(q)
    if not (math.isfinite(length) and length > 1e-12):
        raise ValueError(f"camera orientation must be a finite, non-zero quaternion, got {q}")
    # float32 normalize is not idempotent: keep an already-unit quaternion bit for bit, so
    # `replace(camera, distance=...)` does not nudge the orientation.
    return q if abs(glm.length(q) - 1.0) <= 5e-7 else glm.normalize(q)


#: The keys of `Camera.to_dict`, with how many numbers each holds (0: one plain number).
_DICT_SHAPES = {"target": 3, "distance": 0, "orientation": 4, "fov_y": 0, "projection": None}


def _check_numbers(key: str, value: Any, length: int) -> None:
    """`value` is one number (length 0) or a list of `length` numbers, not bools/strings."""

    def is_number(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if length == 0:
        if not is_number(value):
            raise ValueError(f"camera {key!r} must be a number, got {value!r:.40}")
    elif not (
        isinstance(value, (list, tuple))
        and len(value) == length
        and all(is_number(x) for x in value)
    ):
        raise ValueError(f"camera {key!r} must be a list of {length} numbers, got {value!r:.60}")


@dataclass(frozen=True)
class Camera:
    """Where the viewer looks from. All fields are plain values; methods never mutate."""

    target: glm.vec3 = field(default_factory=lambda: glm.vec3(0.0))
    distance: float = 3.0
    orientation: glm.quat = field(default_factory=glm.quat)
    fov_y: float = 45.0
    projection: str = PERSPECTIVE

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", _vec3(self.target))
        object.__setattr__(self, "orientation", _quat(self.orientation))
        object.__setattr__(self, "distance", float(self.distance))
        object.__setattr__(self, "fov_y", float(self.fov_y))
        if not all(math.isfinite(c) for c in self.target):
            raise ValueError(f"camera target must be finite, got {self.target}")
        if not (math.isfinite(self.distance) and self.distance > 0.0):
            raise ValueError(f"camera distance must be finite and > 0, got {self.distance}")
        if not 0.0 < self.fov_y < 180.0:
            raise ValueError(f"fov_y must be in (0, 180) degrees, got {self.fov_y}")
        if self.projection not in PROJECTIONS:
            raise ValueError(f"projection must be one of {PROJECTIONS}, got {self.projection!r}")

    def depth_of(self, point: Any) -> float:
        """How far in front of the eye `point` lies, along the view axis (negative:
        behind it). Eye space is orientation * (p - target) - (0, 0, distance); the
        distance is added in double precision, so a pasted camera 1e30 away (too far for
        the float32 view matrix) still gives a number."""
        offset = glm.vec3(*point) - self.target
        return self.distance - float((self.orientation * offset).z)

    # --- matrices -------------------------------------------------------------------
    def view_matrix(self) -> glm.mat4:
        """World -> eye: lookAt(+z * distance) * mat4(orientation) * translate(-target)."""
        look = glm.lookAt(glm.vec3(0.0, 0.0, self.distance), _ORIGIN, _EYE_UP)
        return look * glm.mat4_cast(self.orientation) * glm.translate(-self.target)

    def projection_matrix(
        self, aspect: float, near: float | None = None, far: float | None = None
    ) -> glm.mat4:
        """Eye -> clip for a viewport of width/height `aspect`.

        Without explicit planes, near/far bracket a unit-ish scene around the target;
        the renderer passes planes computed from the scene radius (`clip_planes`).
        """
        aspect = aspect if math.isfinite(aspect) and aspect > 0 else 1.0
        if near is None or far is None:
            near, far = self.clip_planes(self.distance * 0.5)
        if self.projection == ORTHOGRAPHIC:
            half_h = self.ortho_half_height()
            half_w = half_h * aspect
            return glm.ortho(-half_w, half_w, -half_h, half_h, near, far)
        return glm.perspective(math.radians(self.fov_y), aspect, near, far)

    def ortho_half_height(self) -> float:
        """Half the height the orthographic view shows: what perspective shows at the target."""
        return self.distance * math.tan(math.radians(self.fov_y) / 2.0)

    def clip_planes(self, radius: float) -> tuple[float, float]:
        """Near and far planes for a scene of bounding-sphere `radius` around the target.

        Near hugs the sphere but never comes closer than a thousandth of the far plane,
        which keeps 24-bit depth precise for huge and tiny models alike.
        """
        radius = radius if math.isfinite(radius) and radius > 0 else self.distance
        far = self.distance + radius * 1.5
        if self.projection == ORTHOGRAPHIC:
            # Orthographic depth is linear, and a plane behind the eye is fine.
            return self.distance - radius * 1.5, far
        return max(self.distance - radius * 1.5, far * 1e-3), far

    @property
    def eye(self) -> glm.vec3:
        """The eye position in world space."""
        return self.target + glm.inverse(self.orientation) * glm.vec3(0.0, 0.0, self.distance)

    def rotation_matrix(self) -> np.ndarray:
        """The 3x3 world -> eye rotation as a numpy array (rows are the eye axes)."""
        m = glm.mat3_cast(self.orientation)
        return np.array(m.to_list(), dtype=np.float64).T

    # --- the screen -----------------------------------------------------------------
    def screen_axes(self) -> tuple[glm.vec3, glm.vec3]:
        """The screen's right and up directions in world space (for pans and zooms)."""
        inv = glm.inverse(self.orientation)
        return inv * glm.vec3(1.0, 0.0, 0.0), inv * glm.vec3(0.0, 1.0, 0.0)

    def units_per_pixel(self, height: float) -> float:
        """World units per pixel of a `height`-pixel view, in the plane through the target
        facing the eye (the same for both projections)."""
        return 2.0 * self.ortho_half_height() / height

    def pivot_target(self, pivot: glm.vec3, orientation: glm.quat) -> glm.vec3:
        """The target that keeps the world point `pivot` where this camera shows it, once
        turned to `orientation`: q' (p - t') = q (p - t), so t' = p - q'^-1 q (p - t)."""
        seen = self.orientation * (pivot - self.target)
        return pivot - glm.inverse(orientation) * seen

    def unproject(
        self,
        x: float,
        y: float,
        depth: float,
        size: tuple[int, int],
        near: float | None = None,
        far: float | None = None,
    ) -> glm.vec3 | None:
        """The world point drawn at (x, y) of a `size` (width, height) view with depth-buffer
        value `depth` (0 at the near plane, 1 at the far one), or None where there is none.

        (x, y) are pixels from the top-left corner, y down, as the cursor's; a pixel's
        centre is at +0.5. `near` and `far` are the planes the picture was drawn with (the
        renderer's `clip_planes`); without them, those of `projection_matrix`.
        """
        width, height = size
        projection = self.projection_matrix(width / height, near, far)
        inverse = glm.inverse(projection * self.view_matrix())
        ndc = glm.vec4(2.0 * x / width - 1.0, 1.0 - 2.0 * y / height, 2.0 * depth - 1.0, 1.0)
        world = inverse * ndc
        if world.w == 0:
            return None
        return glm.vec3(world) / world.w

    def project(
        self,
        point: Any,
        size: tuple[int, int],
        near: float | None = None,
        far: float | None = None,
    ) -> tuple[float, float] | None:
        """The pixel (x, y from the top-left, as the cursor's) where the world `point` is
        drawn in a `size` view: `unproject`'s inverse, for snapping to what is on screen.
        None for a point on the eye's plane."""
        width, height = size
        projection = self.projection_matrix(width / height, near, far)
        clip = projection * self.view_matrix() * glm.vec4(glm.vec3(*point), 1.0)
        if clip.w == 0:
            return None
        return (
            (clip.x / clip.w + 1.0) / 2.0 * width,
            (1.0 - clip.y / clip.w) / 2.0 * height,
        )

    # --- framing --------------------------------------------------------------------
    def fit(
        self,
        bounds: Any,
        aspect: float = 1.0,
        margin: float = FIT_MARGIN,
        orientations: list[glm.quat] | None = None,
    ) -> Camera:
        """A camera with the same orientation that frames the box `bounds` = (min, max).

        The box's eight corners, as this orientation sees them, fit the view with `margin`
        to spare, looking at the box's centre. (The bounding sphere, the usual shortcut,
        leaves a long or flat model small in the frame.) With `orientations`, the
        distance fits the box as seen from each of them: a turntable's whole turn.
        """
        lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
        centre = (lo + hi) / 2.0
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()) or np.all(hi <= lo):
            lo, hi = centre - 0.5, centre + 0.5  # nothing to frame: a unit box
        corners = np.array(
            [[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)], dtype=np.float64
        )
        aspect = aspect if math.isfinite(aspect) and aspect > 0 else 1.0
        tan_y = math.tan(math.radians(self.fov_y) / 2.0)
        distance = 0.0
        for orientation in orientations or [self.orientation]:
            seen = (corners - centre) @ replace(self, orientation=orientation).rotation_matrix().T
            x, y, z = np.abs(seen[:, 0]), np.abs(seen[:, 1]), seen[:, 2]
            spread = np.maximum(x / (tan_y * aspect), y / tan_y) * margin
            if self.projection == ORTHOGRAPHIC:  # ortho_half_height = distance * tan_y
                distance = max(distance, float(spread.max()))
            else:  # the eye at z = distance sees a corner at depth distance - z
                distance = max(distance, float((z + spread).max()))
        if not (math.isfinite(distance) and distance > 0.0):
            distance = 1.0
        return replace(self, target=glm.vec3(*centre), distance=distance)

    def with_orientation(self, orientation: glm.quat) -> Camera:
        return replace(self, orientation=orientation)

    # --- saving ---------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: the format of saved views and the clipboard."""
        q = self.orientation
        return {
            "target": [float(self.target.x), float(self.target.y), float(self.target.z)],
            "distance": self.distance,
            "orientation": [float(q.w), float(q.x), float(q.y), float(q.z)],
            "fov_y": self.fov_y,
            "projection": self.projection,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Camera:
        """The inverse of `to_dict`; missing keys take the defaults. Unknown keys, and
        strings or booleans where numbers belong, are a ValueError naming the key (a typo
        must not silently give the default)."""
        if not isinstance(data, dict):
            raise TypeError(f"a camera is a JSON object, got {type(data).__name__}")
        unknown = sorted(str(k) for k in data if k not in _DICT_SHAPES)
        if unknown:
            raise ValueError(
                f"unknown camera key {unknown[0]!r} (known: {', '.join(_DICT_SHAPES)})"
            )
        for key, length in _DICT_SHAPES.items():
            if key in data and key != "projection":
                _check_numbers(key, data[key], length)
        try:
            return cls(**data)
        except OverflowError:
            raise ValueError("a camera number is too big for a float") from None
