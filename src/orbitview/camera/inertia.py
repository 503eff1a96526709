"""Inertia: after a flick, the model keeps turning and slows down, stepped by time.

Pure functions of drag samples (time in seconds, window pixels); the manipulator turns
the pixel offsets they give into rotations. The speed decays as exp(-t / INERTIA_TAU)
and each step moves by the exact integral over its interval, so the path depends only on
the elapsed time, never on the frame rate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

INERTIA_TAU = 0.3  #: seconds for the spin speed to fall by 1/e
INERTIA_WINDOW = 0.1  #: seconds of drag history the release velocity is measured over
INERTIA_STILL = 0.05  #: no spin when the cursor rested this long before the release
INERTIA_STOP = 0.005  #: spin stops below this speed, in window heights per second
MAX_SPEED = 10.0  #: window heights per second, at most

Velocity = tuple[float, float]


def release_velocity(
    history: Sequence[tuple[float, float, float]], now: float, height: float
) -> Velocity | None:
    """Pixels/second over the last INERTIA_WINDOW of (time, x, y) samples, or None when the
    cursor was still (or rested before the release)."""
    if len(history) < 2 or not math.isfinite(now) or now - history[-1][0] > INERTIA_STILL:
        return None
    t1, x1, y1 = history[-1]
    t0, x0, y0 = next(h for h in history if h[0] >= t1 - INERTIA_WINDOW)
    if t1 - t0 < 1e-3:
        return None
    vx, vy = (x1 - x0) / (t1 - t0), (y1 - y0) / (t1 - t0)
    speed = math.hypot(vx, vy)
    if speed < INERTIA_STOP * height:
        return None
    limit = MAX_SPEED * height
    if speed > limit:
        vx, vy = vx * limit / speed, vy * limit / speed
    return vx, vy


def decay_step(velocity: Velocity, dt: float, height: float) -> tuple[Velocity, Velocity | None]:
    """(pixels to move during dt, the velocity after it, or None once it has died down)."""
    vx, vy = velocity
    decay = math.exp(-dt / INERTIA_TAU)
    moved = INERTIA_TAU * (1.0 - decay)
    vx, vy = vx * decay, vy * decay
    stopped = math.hypot(vx, vy) < INERTIA_STOP * height
    return (velocity[0] * moved, velocity[1] * moved), None if stopped else (vx, vy)
