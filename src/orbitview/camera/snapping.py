"""Snap to a standard view: a drag released within a few degrees of one lands on it."""

from __future__ import annotations

import math

from pyglm import glm

from orbitview.camera.views import VIEW_NAMES, standard_orientation

#: How close (degrees of rotation) a released view must be to snap.
SNAP_DEGREES = 8.0


def rotation_angle(a: glm.quat, b: glm.quat) -> float:
    """The angle in radians of the rotation between two orientations."""
    dot = min(abs(glm.dot(glm.normalize(a), glm.normalize(b))), 1.0)
    return 2.0 * math.acos(dot)


def nearest_standard_view(
    orientation: glm.quat, up: str = "y", limit_deg: float = SNAP_DEGREES
) -> glm.quat | None:
    """The standard view within `limit_deg` of `orientation`, if there is one."""
    best, best_angle = None, math.radians(limit_deg)
    for name in VIEW_NAMES:
        candidate = standard_orientation(name, up)
        angle = rotation_angle(orientation, candidate)
        if angle <= best_angle:
            best, best_angle = candidate, angle
    if best is not None and glm.dot(best, orientation) < 0:
        best = -best
    return best
