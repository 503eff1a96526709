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

Vertices are matched by position (`weld.position_ids`), not by index, so that seams of UV
maps or of files that store a triangle soup (STL) do not show up as dark lines.

Big meshes are the reason for the style: every pass works in place or on one face-sized
column at a time, because on the virtual machines these run on, touching fresh memory
costs more than the arithmetic done in it.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from orbitview.chunks import THREADS, each_chunk
from orbitview.weld import position_ids

#: Edges sharper than this (degrees between face normals) stay sharp.
DEFAULT_CREASE_DEG = 35.0

#: Vertices shared by more corners than this (cone apices, fans) get flat normals:
#: comparing every pair of their corners would cost their degree squared.
MAX_GROUP = 48

#: A normal's three coordinates as one record, for fast gathers (`np.take`).
_XYZ = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4")])


@dataclass
class CreaseNormals:
    """Normals for every corner of a mesh, stored the compact way.

    A corner takes its vertex's smooth normal, `vertex[pid[corner]]`, unless it is one of
    the `sharp` corners, whose own normals are `sharp_normals` (same order).
    """

    vertex: np.ndarray  # (number of position ids, 3) float32
    sharp: np.ndarray  # (k,) int64 corner indices, increasing
    sharp_normals: np.ndarray  # (k, 3) float32

    def per_corner(self, pid: np.ndarray) -> np.ndarray:
        """(corners, 3) float32: every corner's normal spelled out (for small meshes)."""
        if len(self.sharp) == len(pid):  # flat: every corner has its own
            return self.sharp_normals.copy()
        normals = self.vertex[pid]
        normals[self.sharp] = self.sharp_normals
        return normals


def corner_ids(ids: np.ndarray, faces: np.ndarray | None) -> np.ndarray:
    """Position id of every corner; `faces=None` means the vertices are a triangle soup."""
    return ids if faces is None else ids[faces.ravel()]


def face_normals(positions: np.ndarray, faces: np.ndarray | None,
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted face normals (cross products, float32) and their unit versions.

    The coordinates are first scaled by a power of two (exact) so that parts measured in
    light years or in nanometres keep their cross products inside float32's range.
    """
    n_faces = len(positions) // 3 if faces is None else len(faces)
    extent = max(float(np.max(positions, initial=0.0)), -float(np.min(positions, initial=0.0)))
    if not np.isfinite(extent):  # unused non-finite vertices (their faces were dropped)
        extent = float(np.abs(positions[np.isfinite(positions)]).max(initial=0.0))
    scale = np.float32(2.0 ** -np.ceil(np.log2(2.0 * extent))) if 0 < extent < np.inf else 1
    weighted = np.empty((n_faces, 3), dtype=np.float32)
    unit = np.empty((n_faces, 3), dtype=np.float32)
    soup = positions.reshape(-1, 3, 3) if faces is None else None

    def normals_of(part: slice) -> None:
        tri = soup[part] if soup is not None else positions[faces[part]]
        # (corner, axis, face): each coordinate a contiguous row, for fast arithmetic
        tri = np.ascontiguousarray(tri.transpose(1, 2, 0), dtype=np.float32)
        tri *= scale
        cross = cross_rows(tri[1] - tri[0], tri[2] - tri[0])
        length = np.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])
        weighted[part] = cross.T
        length[length == 0] = 1.0  # a degenerate face's cross product is 0: its unit too
        unit[part] = (cross / length).T

    each_chunk(normals_of, n_faces, 1 << 16)
    return weighted, unit


def cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross products of vectors laid out as (3, n) rows, one per axis: contiguous rows
    make the arithmetic fast (np.cross on (n, 3) rows is about 2x slower)."""
    cross = np.empty_like(u)
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        np.multiply(u[a], v[b], out=cross[axis])
        cross[axis] -= u[b] * v[a]
    return cross


def _unit_rows(vectors: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    """Rows scaled to length 1; rows of length 0 become `fallback`'s (default +z)."""
    with np.errstate(invalid="ignore", over="ignore"):
        length = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    bad = np.flatnonzero(~(length > 1e-30))
    length[bad] = 1.0
    unit = np.empty(vectors.shape)
    np.divide(vectors, length[:, None], out=unit)
    if len(bad):
        unit[bad] = (0.0, 0.0, 1.0) if fallback is None else fallback[bad]
    return unit


def _unit_columns(sums: np.ndarray) -> np.ndarray:
    """(3, n) sums of normals -> (n, 3) float32 unit rows (+z where a sum is 0), written
    straight into the result: no full-size temporaries for a big mesh."""
    length = np.square(sums[0])
    for axis in (1, 2):
        length += np.square(sums[axis])
    np.sqrt(length, out=length)
    bad = np.flatnonzero(~(length > 1e-30))
    length[bad] = 1.0
    unit = np.empty((sums.shape[1], 3), dtype=np.float32)
    for axis in range(3):
        np.divide(sums[axis], length, out=unit[:, axis], casting="same_kind")
    unit[bad] = (0.0, 0.0, 1.0)
    return unit


def crease_normals(
    positions: np.ndarray, faces: np.ndarray | None, crease_deg: float = DEFAULT_CREASE_DEG,
    ids: np.ndarray | None = None,
) -> CreaseNormals:
    """Unit normals for every corner of every face (see `CreaseNormals`).

    `faces=None` means `positions` is a triangle soup: corner i is vertex i.
    `crease_deg >= 180` gives fully smooth normals, `crease_deg <= 0` flat ones. `ids`
    are the `position_ids` of the vertices, if the caller has them already.
    """
    weighted, unit = face_normals(positions, faces)
    n_faces = len(unit)
    if crease_deg <= 0 or n_faces == 0:
        flat = _unit_rows(np.repeat(unit, 3, axis=0)).astype(np.float32)
        return CreaseNormals(np.zeros((0, 3), np.float32), np.arange(3 * n_faces), flat)

    pid = corner_ids(position_ids(positions) if ids is None else ids, faces)
    n_ids = int(pid.max()) + 1
    corner_pids = [pid[k::3].astype(np.intp) for k in range(3)]  # one face-sized column each
    sums = np.zeros((3, n_ids))

    def sum_axis(axis: int) -> None:
        weights = weighted[:, axis].astype(np.float64)
        for column in corner_pids:
            sums[axis] += np.bincount(column, weights, n_ids)

    with ThreadPoolExecutor(THREADS) as pool:
        list(pool.map(sum_axis, range(3)))
    vertex_normal = _unit_columns(sums)

    no_sharp = CreaseNormals(vertex_normal, np.zeros(0, np.int64), np.zeros((0, 3), np.float32))
    if crease_deg >= 180.0:
        return no_sharp

    limit = np.cos(np.radians(crease_deg) / 2.0) - 1e-7
    sharp_vertex = np.zeros(n_ids, dtype=bool)
    records = vertex_normal.view(_XYZ).ravel()

    def find_bent(part: slice) -> None:  # threads only ever write True: no lost updates
        face_unit = unit[part]
        has_area = np.einsum("ij,ij->i", face_unit, face_unit) > 0
        for column in corner_pids:
            corner_pid = column[part]
            normal = np.take(records, corner_pid).view(np.float32).reshape(-1, 3)
            bent = has_area & (np.einsum("ij,ij->i", normal, face_unit) < limit)
            sharp_vertex[corner_pid[bent]] = True

    each_chunk(find_bent, n_faces)
    corner_pids.clear()
    if not sharp_vertex.any():
        return no_sharp
    corners = np.flatnonzero(sharp_vertex[pid])
    sharp_normals = _pairwise(corners, pid[corners], weighted, unit, crease_deg)
    return CreaseNormals(vertex_normal, corners, sharp_normals.astype(np.float32))


def _pairwise(corners: np.ndarray, pid: np.ndarray, weighted: np.ndarray, unit: np.ndarray,
              crease_deg: float) -> np.ndarray:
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

    face = corners[order] // 3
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
