"""Camera paths made from one view: the turntable, a seamless loop about the up axis.

Pure camera math (pyglm only): the headless videos build their path here, below the layers
that draw and write files, so any front end can spin a model the same way. The elevation
is in degrees, like every angle a user types.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from pyglm import glm

from orbitview.camera.camera import Camera
from orbitview.camera.tour import CameraPath
from orbitview.camera.trackball import turntable_angles, turntable_quat
from orbitview.camera.views import up_rotation, up_vector

TURNTABLE_KEYS = 4  # quarter turns: SQUAD through them is a uniform spin


def turntable_path(
    start: Camera,
    up: str = "y",
    bounds: Any = None,
    aspect: float = 1.0,
    elevation_deg: float | None = None,
) -> CameraPath:
    """A seamless 360-degree loop about the model's up axis, starting at `start`.

    `elevation_deg` tilts the start view to that height above the model's equator (it
    keeps its bearing); with `bounds`, the distance frames the box in every frame of the
    turn, not only the first (a long part swings wider than it starts).
    """
    axis = up_vector(up)
    if elevation_deg is not None:
        start = replace(start, orientation=_at_elevation(start.orientation, up, elevation_deg))
    turn = [
        glm.normalize(start.orientation * glm.angleAxis(2.0 * math.pi * k / 32, axis))
        for k in range(32)
    ]
    if bounds is not None:
        start = start.fit(bounds, aspect=aspect, orientations=turn)
    keys = [
        replace(start, orientation=turn[k * 32 // TURNTABLE_KEYS]) for k in range(TURNTABLE_KEYS)
    ]
    return CameraPath(keys, loop=True)


def _at_elevation(orientation: glm.quat, up: str, elevation_deg: float) -> glm.quat:
    """`orientation` turned to look down at the model from `elevation_deg` above its
    equator, keeping the bearing it looks from."""
    stand = up_rotation(up)
    yaw, _pitch, _roll = turntable_angles(orientation * glm.inverse(stand))
    return glm.normalize(turntable_quat(yaw, math.radians(elevation_deg), 0.0) * stand)
