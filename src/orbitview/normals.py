"""Vertex normals with a crease angle, vectorised with numpy.

Scans want smooth normals, CAD parts want their sharp edges kept. The usual answer is
a crease angle: at each corner of each triangle, average the normals of the triangles
around that vertex that face within `crease_deg` of this triangle, and no others. Corners
on either side of a sharp edge then get different normals, and the vertex is split.

Comparing every pair of triangles around every vertex costs the degree squared, so it is
done only where it can matter. If two faces at a vertex differ by more than the crease
angle, at least one of them differs from the vertex's average normal by more than half
of it; vertices where no face does are smooth, and take the average normal as it is.
On a scan that is nearly every vertex; on a CAD part, only those along its edges.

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
    length = np.sqrt(np.einsum("ij,ij->i", cross, cross))[:, None]
    unit = np.divide(cross, length, out=np.zeros_like(cross), where=length > 0)
    return cross, unit


def _mix(h: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: every input bit reaches every output bit."""
    h = h ^ (h >> np.uint64(30))
    h *= np.uint64(0xBF58476D1CE4E5B9)
    h ^= h >> np.uint64(27)
    h *= np.uint64(0x94D049BB133111EB)
    return h ^ (h >> np.uint64(31))


def position_ids(positions: np.ndarray, copy: bool = True) -> np.ndarray:
    """One id per distinct position (as float32): vertices at the same place share an id.

    Sorts one 64-bit hash of each position's 96 bits instead of whole rows (a third of
    the time of `np.unique(axis=0)`). Two different positions share a hash with odds of
    about n^2 / 2^65: one in ten million for a 2-million-vertex mesh. `copy=False` says
    the caller's float32 array has no -0.0 in it (saving a copy of a big mesh).
    """
    exact = np.ascontiguousarray(positions, dtype=np.float32)
    if copy:
        exact = exact + np.float32(0.0)  # -0.0 -> +0.0
    bits = exact.view(np.uint32).reshape(-1, 3)
    xy = np.ascontiguousarray(bits[:, :2]).view(np.uint64).ravel()
    with np.errstate(over="ignore"):
        key = _mix(_mix(xy) ^ bits[:, 2].astype(np.uint64))
    del xy
    order = np.argsort(key)
    sorted_key = key[order]
    del key
    n = len(sorted_key)
    new = np.empty(n, dtype=np.int32)
    new[:1] = 0
    np.not_equal(sorted_key[1:], sorted_key[:-1], out=new[1:], casting="unsafe")
    del sorted_key
    ids = np.empty(n, dtype=np.int64)
    ids[order] = np.cumsum(new, dtype=np.int64)
    return ids


def _unit_rows(vectors: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    if fallback is None:
        fallback = np.broadcast_to(np.array([0.0, 0.0, 1.0]), vectors.shape)
    with np.errstate(invalid="ignore", over="ignore"):
        scaled = vectors / np.maximum(length, 1e-30)
    return np.where(length > 1e-30, scaled, fallback)


def crease_normals(
    positions: np.ndarray, faces: np.ndarray, crease_deg: float = DEFAULT_CREASE_DEG,
    ids: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals for every corner of every face, and which corners are split.

    Returns (normals (len(faces) * 3, 3) float32, sharp (len(faces) * 3,) bool): corners
    not marked sharp carry their vertex's smooth normal, so they can share one vertex.
    `crease_deg >= 180` gives fully smooth normals, `crease_deg <= 0` flat ones. `ids`
    are the `position_ids` of the vertices, if the caller has them already.
    """
    weighted, unit = face_normals(positions, faces)
    n_corners = faces.size
    corner_face = np.repeat(np.arange(len(faces), dtype=np.int32 if len(faces) < 2**31
                                      else np.int64), 3)
    if crease_deg <= 0 or n_corners == 0:
        flat = _unit_rows(unit[corner_face])
        return flat.astype(np.float32), np.ones(n_corners, dtype=bool)

    pid = (position_ids(positions) if ids is None else ids)[faces.ravel()]
    n_ids = int(pid.max()) + 1
    summed = np.stack([np.bincount(pid, np.repeat(weighted[:, a], 3), n_ids)
                       for a in range(3)], axis=1)
    vertex_normal = _unit_rows(summed).astype(np.float32)
    normals = vertex_normal[pid]
    if crease_deg >= 180.0:
        return normals, np.zeros(n_corners, dtype=bool)

    deviation = np.einsum("fkj,fj->fk", normals.reshape(-1, 3, 3), unit).ravel()
    has_area = np.repeat(np.einsum("ij,ij->i", unit, unit) > 0, 3)
    bent = has_area & (deviation < np.cos(np.radians(crease_deg) / 2.0) - 1e-7)
    sharp_vertex = np.zeros(n_ids, dtype=bool)
    sharp_vertex[pid[bent]] = True
    sharp = sharp_vertex[pid]
    if sharp.any():
        corners = np.flatnonzero(sharp)
        normals[corners] = _pairwise(corners, pid[corners], corner_face, weighted, unit,
                                     crease_deg)
    return normals, sharp


def _pairwise(corners: np.ndarray, pid: np.ndarray, corner_face: np.ndarray,
              weighted: np.ndarray, unit: np.ndarray, crease_deg: float) -> np.ndarray:
    """Exact crease normals for `corners` (all corners of some vertices): for each, the sum
    of the faces at its vertex within `crease_deg` of its own face."""
    n = len(corners)
    order = np.argsort(pid, kind="stable")
    sorted_pid = pid[order]
    starts = np.flatnonzero(np.r_[True, sorted_pid[1:] != sorted_pid[:-1]])
    sizes = np.diff(np.r_[starts, n])
    size_of = np.repeat(sizes, sizes)
    start_of = np.repeat(starts, sizes)

    small = size_of <= MAX_GROUP
    rows = np.flatnonzero(small)
    pair_counts = size_of[rows]
    left = np.repeat(rows, pair_counts)
    first_pair = np.cumsum(pair_counts) - pair_counts
    right = start_of[left] + np.arange(left.size) - np.repeat(first_pair, pair_counts)

    face = corner_face[corners[order]]
    left_face, right_face = face[left], face[right]
    cos_limit = np.cos(np.radians(crease_deg))
    keep = np.einsum("ij,ij->i", unit[left_face], unit[right_face]) >= cos_limit - 1e-9
    left, right_face = left[keep], right_face[keep]
    summed = np.stack([np.bincount(left, weighted[right_face, a], n) for a in range(3)], 1)
    own = unit[face]
    summed[~small] = own[~small]  # big fans: flat
    result = np.empty((n, 3))
    result[order] = _unit_rows(summed, _unit_rows(own))
    return result
