"""Animated camera moves: SLERP for the orientation, eased target and distance.

Every jump of the view (reset, fit, standard views, a new rotation centre, a bookmark)
goes through a `CameraTransition`, so the model turns along the shortest arc instead of
popping. Pure: cameras in, cameras out; the window supplies the clock.
"""

from __future__ import annotations

import math
from dataclasses import replace

from pyglm import glm

from orbitview.camera.camera import Camera
from orbitview.camera.rotation import slerp

#: Default length of a view change, in seconds (`--transition-ms`).
DEFAULT_DURATION = 0.35


def smoothstep(s: float) -> float:
    """Ease in and out: zero speed at both ends, so moves start and stop gently."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def blend(start: Camera, end: Camera, s: float) -> Camera:
    """The camera a fraction `s` (0..1) of the way: slerp orientation, log-lerp distance."""
    s = min(max(s, 0.0), 1.0)
    distance = math.exp((1.0 - s) * math.log(start.distance) + s * math.log(end.distance))
    return replace(
        end,
        target=glm.mix(start.target, end.target, s),
        distance=distance,
        orientation=slerp(start.orientation, end.orientation, s),
        fov_y=(1.0 - s) * start.fov_y + s * end.fov_y,
    )


class CameraTransition:
    """A timed move from one camera to another; `at(elapsed)` gives the camera then."""

    def __init__(self, start: Camera, end: Camera, duration: float = DEFAULT_DURATION) -> None:
        self.start = start
        self.end = end
        self.duration = max(float(duration), 0.0)

    def at(self, elapsed: float) -> Camera:
        if self.duration <= 0.0 or elapsed >= self.duration:
            return self.end
        return blend(self.start, self.end, smoothstep(elapsed / self.duration))

    def done(self, elapsed: float) -> bool:
        return elapsed >= self.duration
