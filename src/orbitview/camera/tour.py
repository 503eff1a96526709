"""Camera paths through saved views: SQUAD for the orientation, Catmull-Rom for the rest.

One `CameraPath` serves the window's looped bookmark tour and the headless `--tour`
videos. The orientation follows `SquadPath` (C1, shortest arcs); the target and the log of
the distance follow uniform Catmull-Rom splines, C1 as well, so the camera neither jerks
nor stops at a key. Knots are uniform: key i sits at u = i / (n - 1), or i / n for a loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from orbitview.camera.camera import Camera
from orbitview.camera.rotation import SquadPath

#: Seconds the window's tour spends between two bookmarks.
SECONDS_PER_VIEW = 2.5


def _catmull_rom(points: np.ndarray, segment: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Uniform Catmull-Rom through `points` (padded: one extra at each end)."""
    p0, p1, p2, p3 = (points[segment + k] for k in range(4))
    u = u[:, None]
    return 0.5 * (
        (2 * p1)
        + (-p0 + p2) * u
        + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u**2
        + (-p0 + 3 * p1 - 3 * p2 + p3) * u**3
    )


class CameraPath:
    """A smooth path through `cameras`; `at(u)` for u in [0, 1], `cameras(us)` for many."""

    def __init__(self, cameras: Sequence[Camera], loop: bool = False) -> None:
        if not cameras:
            raise ValueError("a camera path needs at least one view")
        self.views = list(cameras)
        self.loop = loop and len(cameras) > 1
        n = len(self.views)
        if self.loop:
            # Wrap the neighbours around so the seam is as smooth as any other key.
            padded = [self.views[-1], *self.views, self.views[0], self.views[1 % n]]
        else:
            padded = [self.views[0], *self.views, self.views[-1]]
        self._segments = n if self.loop else max(n - 1, 1)
        orientations = [c.orientation for c in padded]
        self._squad = SquadPath(orientations, times=np.arange(len(padded), dtype=float))
        self._targets = np.array([[c.target.x, c.target.y, c.target.z] for c in padded])
        self._log_distances = np.log([[c.distance] for c in padded])
        self._template = self.views[0]

    def _locate(self, us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        us = np.asarray(us, dtype=np.float64).reshape(-1)
        us = np.mod(us, 1.0) if self.loop else np.clip(us, 0.0, 1.0)
        x = us * self._segments
        segment = np.minimum(np.floor(x).astype(int), self._segments - 1)
        return segment, x - segment

    def sample(self, us: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(orientations (n, 4) w-first, targets (n, 3), distances (n,)) at path fractions."""
        segment, local = self._locate(np.asarray(us))
        if len(self.views) == 1:
            n = len(segment)
            q = self._template.orientation
            return (
                np.tile([q.w, q.x, q.y, q.z], (n, 1)),
                np.tile(self._targets[1], (n, 1)),
                np.full(n, self._template.distance),
            )
        orientations = self._squad.sample(segment + 1 + local)
        targets = _catmull_rom(self._targets, segment, local)
        distances = np.exp(_catmull_rom(self._log_distances, segment, local)[:, 0])
        return orientations, targets, distances

    def cameras(self, us: Sequence[float]) -> list[Camera]:
        orientations, targets, distances = self.sample(us)
        return [
            replace(self._template, target=tuple(t), distance=float(d), orientation=tuple(q))
            for q, t, d in zip(orientations, targets, distances, strict=False)
        ]

    def at(self, u: float) -> Camera:
        return self.cameras([u])[0]

    def frame_fractions(self, frames: int) -> np.ndarray:
        """Where each of `frames` video frames sits on the path: first frame = first view;
        the last frame = the last view, or for a loop the step before the first again."""
        if frames <= 1:
            return np.zeros(max(frames, 0))
        if self.loop:
            return np.arange(frames) / frames
        return np.linspace(0.0, 1.0, frames)


class LoopedTour:
    """The window's bookmark tour: a looped `CameraPath` driven by the clock."""

    def __init__(self, cameras: Sequence[Camera], seconds_per_view: float = SECONDS_PER_VIEW):
        self.path = CameraPath(cameras, loop=True)
        self.period = seconds_per_view * len(cameras)
        self.clock = 0.0

    def advance(self, dt: float) -> Camera:
        self.clock = (self.clock + dt) % self.period
        return self.path.at(self.clock / self.period)
