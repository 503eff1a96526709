"""Pick mode (D) and measure mode (U): what is under the cursor, and rulers between picks.

Pick mode shows the file's coordinates, face and normal of the point under the cursor.

Off by default, and then it costs nothing: the viewer asks it for panels only while it is
on. While on, the cursor's point is looked up once per drawn frame after the cursor moved
(the depth of the full-detail model, `Viewer.pick`, then `mesh.picking.pick_face`), shown
at the top left, and a left click copies that line to the clipboard. In measure mode each
click picks a point: two make a distance (with dx, dy, dz), a third turns it into the
angle at the second point, a fourth starts a new ruler; Shift+U clears them all. Rulers
stay (in the centred frame the renderer draws) while the camera turns, and are drawn in
screenshots.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np

from orbitview.gl.frame import Ruler, TextPanel
from orbitview.mesh.picking import SNAP_PIXELS, Pick, angle, distance, face_boxes, pick_face

#: The last picked model (weakly) and its face boxes: made on its first pick, then reused.
_boxes: list[Any] = [lambda: None, None]


def _boxes_of(model: Any) -> list:
    if _boxes[0]() is not model:
        _boxes[:] = [weakref.ref(model), face_boxes(model)]
    return _boxes[1]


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
    model = viewer.model
    return pick_face(model, np.array(point), tol, to_pixels, snap, _boxes_of(model))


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


def ruler_label(points: list[np.ndarray], units: str = "units") -> str:
    """A distance with its components, or the angle at the middle point."""
    if len(points) == 3:
        return f"{angle(*points):.2f} deg"
    length, (dx, dy, dz) = distance(*points)
    return f"{length:.6g} {units}  (dx {dx:.4g}, dy {dy:.4g}, dz {dz:.4g})"


class MeasureMode:
    """Whether measure mode is on, the rulers kept, and the one being clicked."""

    def __init__(self, units: str | None = None) -> None:
        self.on = False
        #: `--units`: what the user says the numbers are, over what the file says.
        self.units = units
        #: Each ruler's picks: (file coordinates, centred frame) per point, 1 to 3 points.
        self.rulers: list[list[tuple[np.ndarray, np.ndarray]]] = []

    def toggle(self) -> bool:
        self.on = not self.on
        return self.on

    def unit_name(self, model: Any) -> str:
        """`--units`, else the unit the file states (`Model.units`), else "units"."""
        return self.units or getattr(model, "units", None) or "units"

    def clear(self) -> None:
        self.rulers = []

    def saved(self) -> tuple[tuple[tuple[float, float, float], ...], ...]:
        """The rulers of two or three points, in the file's coordinates (saved views)."""
        return tuple(
            tuple((float(p[0]), float(p[1]), float(p[2])) for p, _ in ruler)
            for ruler in self.rulers
            if len(ruler) >= 2
        )

    def restore(self, rulers: tuple, offset: Any) -> None:
        """The rulers of a saved view (`saved`), on a model centred at `offset`."""
        centre = np.asarray(offset, dtype=np.float64)
        self.rulers = [
            [(np.array(p, dtype=np.float64), np.array(p, dtype=np.float64) - centre) for p in r]
            for r in rulers
        ]

    def click(self, viewer: Any, x: float, y: float) -> None:
        """A point picked at (x, y) joins the last ruler, or starts one after 3 points."""
        pick = pick_at(viewer, x, y)
        if pick is None:
            viewer.say("measure: no surface there", echo=False)
            return
        centred = pick.point - np.asarray(viewer.model.offset, dtype=np.float64)
        if not self.rulers or len(self.rulers[-1]) == 3:
            self.rulers.append([])
        self.rulers[-1].append((pick.point, centred))
        if len(self.rulers[-1]) >= 2:
            points = [p for p, _ in self.rulers[-1]]
            viewer.say(f"measure: {ruler_label(points, self.unit_name(viewer.model))}")

    def drawn(self, model: Any) -> tuple[Ruler, ...]:
        """The rulers of two or three points as the renderer draws them (measured in the
        file's coordinates, placed in the centred frame), labelled in `model`'s units."""
        units = self.unit_name(model)
        return tuple(
            Ruler(
                tuple(tuple(float(v) for v in c) for _, c in ruler),
                ruler_label([p for p, _ in ruler], units),
            )
            for ruler in self.rulers
            if len(ruler) >= 2
        )


def point_at(renderer: Any, frame: Any, size: tuple[int, int], x: float, y: float) -> Any:
    """The world point (a glm.vec3) a `gl.renderer.Renderer` draws at framebuffer pixel
    (x, y), top-left origin, seen as `frame` sees it; None off the model: the depth of
    the full-detail model at that pixel, unprojected."""
    width, height = size
    px, py = int(x), int(height - 1 - y)
    if not (0 <= px < width and 0 <= py < height) or renderer.model is None:
        return None
    depth = renderer.depth_at(frame, (width, height), (px, py))
    if depth is None or depth >= 1.0:
        return None
    near, far = renderer.clip_planes(frame.camera)
    return frame.camera.unproject(px + 0.5, int(y) + 0.5, depth, (width, height), near, far)


def say_pivot(viewer: Any, point: Any) -> None:
    """A double-click set the rotation centre (`point`, a glm.vec3 in the centred frame,
    or None: the model's centre): say where, in the file's coordinates, and mark it."""
    if point is None or viewer.model is None:
        viewer.say("rotation centre: the model's centre")
        return
    x, y, z = np.asarray(point, dtype=np.float64) + np.asarray(viewer.model.offset)
    viewer.say(f"rotation centre: x={x:.10g} y={y:.10g} z={z:.10g}")
    viewer.messages.mark = (float(point.x), float(point.y), float(point.z))
