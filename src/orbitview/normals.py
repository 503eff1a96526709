"""Vertex normals with a crease angle, vectorised with numpy.

Scans want smooth normals, CAD parts want their sharp edges kept. The usual answer is
a crease angle: at each corner of each triangle, average the normals of the triangles
around that vertex that face within `crease_deg` of this triangle, and no others. Corners
on either side of a sharp edge then get different normals, and the vertex is split.

Vertices are matched by position, not by index, so that seams of UV maps or of files
that store a triangle soup (STL) do not show up as dark lines.
"""

from __future__ import annotations

import numpy as np

#: Edges sharper than this (degrees between face normals) stay sharp.
DEFAULT_CREASE_DEG = 35.0

#: Vertices shared by more corners than this (cone apices, fans) get flat normals:
#: comparing every pair of their corners would cost their degree squared.
MAX_GROUP = 48


def face_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted face normals (cross products) and their unit versions."""
    tri = positions[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    unit = np.divide(cross, length, out=np.zeros_like(cross), where=length > 0)
    return cross, unit


def position_ids(positions: np.ndarray) -> np.ndarray:
    """One id per distinct position: vertices at the same place share an id."""
    rounded = np.ascontiguousarray(positions, dtype=np.float32)
    rows = rounded.view(np.dtype((np.void, rounded.dtype.itemsize * 3))).ravel()
    _, inverse = np.unique(rows, return_inverse=True)
    return inverse.ravel()


def corner_normals(
    positions: np.ndarray, faces: np.ndarray, crease_deg: float = DEFAULT_CREASE_DEG,
    ids: np.ndarray | None = None,
) -> np.ndarray:
    """Unit normals for every corner of every face, shape (len(faces) * 3, 3).

    `crease_deg >= 180` gives fully smooth normals, `crease_deg <= 0` flat ones. `ids`
    are the `position_ids` of the vertices, if the caller has them already.
    """
    weighted, unit = face_normals(positions, faces)
    n_corners = faces.size
    corner_face = np.repeat(np.arange(len(faces)), 3)
    if crease_deg <= 0 or n_corners == 0:
        return unit[corner_face].astype(np.float32)

    pid = (position_ids(positions) if ids is None else ids)[faces.ravel()]
    order = np.argsort(pid, kind="stable")
    sorted_pid = pid[order]
    starts = np.flatnonzero(np.r_[True, sorted_pid[1:] != sorted_pid[:-1]])
    sizes = np.diff(np.r_[starts, n_corners])
    size_of = np.repeat(sizes, sizes)  # group size for each sorted corner
    start_of = np.repeat(starts, sizes)

    small = size_of <= MAX_GROUP
    corners = np.flatnonzero(small)  # indices into `order`
    pair_counts = size_of[corners]
    left = np.repeat(corners, pair_counts)
    first_pair = np.cumsum(pair_counts) - pair_counts
    rank = np.arange(left.size) - np.repeat(first_pair, pair_counts)
    right = start_of[left] + rank

    left_face = corner_face[order[left]]
    right_face = corner_face[order[right]]
    cos_limit = np.cos(np.radians(min(crease_deg, 180.0)))
    keep = np.einsum("ij,ij->i", unit[left_face], unit[right_face]) >= cos_limit - 1e-9
    if crease_deg >= 180.0:
        keep[:] = True
    left, right_face = left[keep], right_face[keep]

    summed = np.zeros((n_corners, 3), dtype=np.float64)
    for axis in range(3):
        summed[:, axis] = np.bincount(left, weights=weighted[right_face, axis],
                                      minlength=n_corners)
    result = np.empty((n_corners, 3), dtype=np.float64)
    result[order] = summed
    # Big groups, and corners whose sum cancelled out, fall back to the face normal.
    result[order[~small]] = unit[corner_face[order[~small]]]
    length = np.linalg.norm(result, axis=1, keepdims=True)
    flat = unit[corner_face]
    flat[np.linalg.norm(flat, axis=1) == 0] = (0.0, 0.0, 1.0)  # degenerate faces
    result = np.where(length > 1e-30, result / np.maximum(length, 1e-300), flat)
    return result.astype(np.float32)
