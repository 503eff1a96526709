"""Pick and measure on the model's own arrays: the math under the cursor, without GL.

The window gives a point it read from the full-detail depth buffer (centred frame); these
functions find the face it lies on, that face's normal, the vertex it snaps to, and add the
model's `offset` back so what is shown and copied is in the file's own coordinates.
Measurements (a distance with its dx, dy, dz; an angle at a middle point) are plain math.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from orbitview.mesh.model import TRIANGLES, Model

#: A pick snaps to the nearest corner of the picked face when that corner is drawn within
#: this many pixels (logical pixels: the window multiplies by its HiDPI scale).
SNAP_PIXELS = 6.0


@dataclass(frozen=True)
class Pick:
    """A picked surface point, in the file's coordinates (float64)."""

    point: np.ndarray  # (3,) in the file's coordinates
    face: int  # the face's index among all triangles of the model, in primitive order
    normal: np.ndarray  # (3,) unit, the face's geometric normal
    vertex: int | None = None  # the vertex snapped to (index in its primitive), else None

    def text(self) -> str:
        """One line to show and to copy: 10 significant digits, so a part 1e6 from the
        origin still shows its hundredths of a unit."""
        x, y, z = self.point
        nx, ny, nz = self.normal
        snapped = "" if self.vertex is None else f" (vertex {self.vertex})"
        return (
            f"x={x:.10g} y={y:.10g} z={z:.10g}{snapped}  face {self.face}"
            f"  normal ({nx:.3f}, {ny:.3f}, {nz:.3f})"
        )


#: Faces whose corners are gathered at once, making the boxes (36 MB a chunk).
_CHUNK = 1 << 20

Boxes = tuple[np.ndarray, np.ndarray]  # each face's lowest and highest corner, (m, 3)


def _faces(prim: Any) -> np.ndarray:
    indices = prim.indices if prim.indices is not None else np.arange(len(prim.positions))
    return indices.reshape(-1, 3)


def face_boxes(model: Model) -> list[Boxes | None]:
    """Each primitive's face boxes (None for points and lines): made once per model and
    handed to every `pick_face` on it, so a pick on a big mesh only compares boxes."""
    out: list[Boxes | None] = []
    for prim in model.primitives:
        if prim.mode != TRIANGLES:
            out.append(None)
            continue
        faces, parts = _faces(prim), []
        for start in range(0, len(faces), _CHUNK):
            corners = prim.positions[faces[start : start + _CHUNK]]
            parts.append((corners.min(axis=1), corners.max(axis=1)))
        empty = np.zeros((0, 3), np.float32)
        out.append(
            (np.concatenate([lo for lo, _ in parts]), np.concatenate([hi for _, hi in parts]))
            if parts
            else (empty, empty)
        )
    return out


def _face_in(positions: np.ndarray, faces: np.ndarray, boxes: Boxes, point: np.ndarray, tol: float):
    """(face, distance to its plane) of the face under `point`, or None: faces whose box
    (grown by `tol`) holds the point, then the one whose plane is nearest with the
    point's projection inside it (barycentric coordinates >= -1e-6 relative)."""
    low, high = boxes
    near = (low[:, 0] - tol <= point[0]) & (point[0] <= high[:, 0] + tol)
    candidates = np.flatnonzero(near)  # x first: it leaves few for y and z
    for axis in (1, 2):
        lo, hi = low[candidates, axis], high[candidates, axis]
        candidates = candidates[(lo - tol <= point[axis]) & (point[axis] <= hi + tol)]
    if len(candidates) == 0:
        return None
    tri = positions[faces[candidates]].astype(np.float64)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    e1, e2, p = b - a, c - a, point - a
    n = np.cross(e1, e2)
    area2 = np.einsum("ij,ij->i", n, n)
    ok = area2 > 0
    plane = np.abs(np.einsum("ij,ij->i", n, p)) / np.sqrt(np.where(ok, area2, 1.0))
    # Barycentric coordinates of the projection (u on e1, v on e2).
    d11, d12, d22 = (np.einsum("ij,ij->i", x, y) for x, y in ((e1, e1), (e1, e2), (e2, e2)))
    dp1, dp2 = np.einsum("ij,ij->i", p, e1), np.einsum("ij,ij->i", p, e2)
    det = np.where(ok, d11 * d22 - d12 * d12, 1.0)
    u, v = (d22 * dp1 - d12 * dp2) / det, (d11 * dp2 - d12 * dp1) / det
    inside = ok & (u >= -1e-6) & (v >= -1e-6) & (u + v <= 1 + 1e-6)
    if not inside.any():
        return None
    best = np.flatnonzero(inside)[np.argmin(plane[inside])]
    return int(candidates[best]), float(plane[best])


def pick_face(
    model: Model,
    point: np.ndarray,
    tol: float,
    to_pixels: Callable[[np.ndarray], tuple[float, float]] | None = None,
    snap_pixels: float = SNAP_PIXELS,
    boxes: list[Boxes | None] | None = None,
) -> Pick | None:
    """The face of `model` under the centred-frame `point` (within `tol` of its plane), its
    normal, and the point in the file's coordinates; None if no face is there.

    With `to_pixels` (centred point -> cursor pixels), the point snaps to the face's corner
    drawn nearest the cursor's pixel when within `snap_pixels` of it. `boxes`: the
    model's `face_boxes`, made here when not given.
    """
    point = np.asarray(point, dtype=np.float64)
    best, first = None, 0
    for prim, prim_boxes in zip(model.primitives, boxes or face_boxes(model), strict=True):
        if prim_boxes is None:
            continue
        faces = _faces(prim)
        found = _face_in(prim.positions, faces, prim_boxes, point, tol)
        if found is not None and (best is None or found[1] < best[1]):
            best = (first + found[0], found[1], prim.positions, faces[found[0]])
        first += len(faces)
    if best is None:
        return None
    face, _, positions, corners = best
    tri = positions[corners].astype(np.float64)
    normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
    normal /= np.linalg.norm(normal)
    vertex = None
    if to_pixels is not None:
        cursor = np.array(to_pixels(point))
        gaps = [float(np.linalg.norm(np.array(to_pixels(c)) - cursor)) for c in tri]
        nearest = int(np.argmin(gaps))
        if gaps[nearest] <= snap_pixels:
            vertex, point = int(corners[nearest]), tri[nearest]
    offset = np.asarray(model.offset, dtype=np.float64)
    return Pick(point + offset, face, normal, vertex)


def distance(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray]:
    """The distance from `a` to `b` and its components (dx, dy, dz) = b - a, in float64."""
    delta = np.asarray(b, dtype=np.float64) - np.asarray(a, dtype=np.float64)
    return float(np.linalg.norm(delta)), delta


def angle(a: np.ndarray, vertex: np.ndarray, c: np.ndarray) -> float:
    """The angle a-vertex-c in degrees (0 to 180); nan where an arm has no length."""
    u = np.asarray(a, dtype=np.float64) - np.asarray(vertex, dtype=np.float64)
    v = np.asarray(c, dtype=np.float64) - np.asarray(vertex, dtype=np.float64)
    nu, nv = np.linalg.norm(u), np.linalg.norm(v)
    if nu == 0 or nv == 0:
        return math.nan
    # atan2 of |u x v| and u . v stays exact near 0 and 180 degrees, unlike acos.
    return math.degrees(math.atan2(np.linalg.norm(np.cross(u, v)), float(np.dot(u, v))))
