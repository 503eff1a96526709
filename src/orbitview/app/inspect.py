"""Pick mode (D): the file's coordinates, face and normal of the point under the cursor.

Off by default, and then it costs nothing: the viewer asks it for panels only while it is
on. While on, the cursor's point is looked up once per drawn frame after the cursor moved
(the depth of the full-detail model, `Viewer.pick`, then `mesh.picking.pick_face`), shown
at the top left, and a left click copies that line to the clipboard.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from orbitview.gl.frame import TextPanel
from orbitview.mesh.picking import SNAP_PIXELS, Pick, pick_face


def pick_at(viewer: Any, x: float, y: float) -> Pick | None:
    """What `viewer` (an `app.viewer.Viewer`) draws at framebuffer pixel (x, y): the point
    read from the depth buffer, found on its face; it snaps to a corner within
    `SNAP_PIXELS` logical pixels (times the HiDPI scale) of the cursor."""
    point = viewer.pick(x, y)
    if point is None or viewer.model is None:
        return None
    camera, size = viewer.camera, viewer.framebuffer_size
    planes = viewer.renderer.clip_planes(camera)
    lo, hi = viewer.model.bounds
    # The depth buffer's error: under a pixel's size at the target, plus float32 rounding.
    tol = 2.0 * camera.units_per_pixel(size[1]) + 1e-5 * float(np.linalg.norm(hi - lo))

    def to_pixels(p: np.ndarray) -> tuple[float, float]:
        return camera.project(p, size, *planes) or (np.inf, np.inf)

    snap = SNAP_PIXELS * viewer.style.ui_scale
    return pick_face(viewer.model, np.array(point), tol, to_pixels, snap)


class PickMode:
    """Whether pick mode is on, and the pick under the cursor while it is."""

    def __init__(self) -> None:
        self.on = False
        self.shown: Pick | None = None
        self._cursor: tuple[float, float] | None = None
        self._stale = False

    def toggle(self) -> bool:
        self.on, self.shown, self._stale = not self.on, None, not self.on
        return self.on

    def moved(self, x: float, y: float) -> None:
        """The cursor moved: the next frame looks again."""
        self._cursor, self._stale = (x, y), True

    def current(self, viewer: Any) -> Pick | None:
        """The pick under the cursor, looked up again only after it moved."""
        if self._stale and self._cursor is not None:
            self.shown, self._stale = pick_at(viewer, *self._cursor), False
        return self.shown

    def panels(self, viewer: Any) -> list[TextPanel]:
        pick = self.current(viewer)
        text = pick.text() if pick is not None else "no surface under the cursor"
        return [TextPanel((f"pick: {text}", "click copies it; D ends pick mode"))]

    def copy(self, viewer: Any) -> None:
        """A click: the line under the cursor to the clipboard."""
        pick = self.current(viewer)
        if pick is not None and viewer.clipboard is not None:
            viewer.clipboard[1](pick.text())
            viewer.say(f"copied: {pick.text()}", echo=False)
