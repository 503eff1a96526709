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

from orbitview.mesh.chunks import THREADS, chunks, each_chunk
from orbitview.mesh.graph import connected_components
from orbitview.mesh.outliers import typical_extent
from orbitview.mesh.weld import position_ids

#: Edges sharper than this (degrees between face normals) stay sharp.
DEFAULT_CREASE_DEG = 35.0
#: A crease angle that keeps no edge sharp: smooth vertex normals, the cheap path.
SMOOTH_DEG = 180.0

#: A normal's three coordinates as one record, for fast gathers (`np.take`).
_XYZ = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4")])


@dataclass
class CreaseNormals:
    """Normals for every corner of a mesh, stored the compact way.

    A corner takes its vertex's smooth normal, `vertex[pid[corner]]`, unless it is one of
    the `sharp` corners. Those are split into smoothing groups: the sharp corner `sharp[i]`
    is in group `sharp_group[i]`, whose normal is `group_normals[sharp_group[i]]`. Corners
    of one group share a vertex position and a normal, so they can share a GPU vertex.
    """

    vertex: np.ndarray  # (number of position ids, 3) float32
    sharp: np.ndarray  # (k,) int64 corner indices, increasing
    sharp_group: np.ndarray  # (k,) int64, dense: 0 to len(group_normals) - 1
    group_normals: np.ndarray  # (groups, 3) float32

    @property
    def sharp_normals(self) -> np.ndarray:
        """(k, 3) float32: the normal of each sharp corner."""
        return self.group_normals[self.sharp_group]

    def per_corner(self, pid: np.ndarray) -> np.ndarray:
        """(corners, 3) float32: every corner's normal spelled out (for small meshes)."""
        if len(self.sharp) == len(pid):  # flat: every corner has its own
            return self.sharp_normals
        normals = self.vertex[pid]
        normals[self.sharp] = self.sharp_normals
        return normals


def corner_ids(ids: np.ndarray, faces: np.ndarray | None) -> np.ndarray:
    """Position id of every corner; `faces=None` means the vertices are a triangle soup."""
    return ids if faces is None else ids[faces.ravel()]


def face_normals(
    positions: np.ndarray,
    faces: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted face normals (cross products, float32) and their unit versions.

    The coordinates are first scaled by a power of two (exact) so that parts measured in
    light years or in nanometres keep their cross products inside float32's range.
    """
    n_faces = len(positions) // 3 if faces is None else len(faces)
    extent = max(float(np.max(positions, initial=0.0)), -float(np.min(positions, initial=0.0)))
    if not np.isfinite(extent):  # unused non-finite vertices (their faces were dropped)
        extent = float(np.abs(positions[np.isfinite(positions)]).max(initial=0.0))
    # A few far-out vertices (a corrupt file) must not scale the rest down to nothing:
    # scale for the bulk, and their own faces' products, if they overflow, count as 0.
    typical = typical_extent(positions) if len(positions) else extent
    outlying = extent > 1e6 * typical
    if outlying:
        extent = typical
    scale = np.float32(2.0 ** -np.ceil(np.log2(2.0 * extent))) if 0 < extent < np.inf else 1
    weighted = np.empty((n_faces, 3), dtype=np.float32)
    unit = np.empty((n_faces, 3), dtype=np.float32)
    soup = positions.reshape(-1, 3, 3) if faces is None else None

    def normals_of(part: slice) -> None:
        tri = soup[part] if soup is not None else positions[faces[part]]
        # (corner, axis, face): each coordinate a contiguous row, for fast arithmetic
        tri = np.ascontiguousarray(tri.transpose(1, 2, 0), dtype=np.float32)
        tri *= scale
        with np.errstate(over="ignore", invalid="ignore"):
            cross = cross_rows(tri[1] - tri[0], tri[2] - tri[0])
            length = np.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])
        if outlying:
            overflowed = ~np.isfinite(length)
            cross[:, overflowed] = 0.0
            length[overflowed] = 0.0
        weighted[part] = cross.T
        length[length == 0] = 1.0  # a degenerate face's cross product is 0: its unit too
        unit[part] = (cross / length).T

    each_chunk(normals_of, n_faces, 1 << 16)
    return weighted, unit


def cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross products of vectors laid out as (3, n) rows, one per axis: contiguous rows
    make the arithmetic fast (np.cross on (n, 3) rows is much slower)."""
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
    positions: np.ndarray,
    faces: np.ndarray | None,
    crease_deg: float = DEFAULT_CREASE_DEG,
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
        flat = _unit_rows(unit.astype(np.float64)).astype(np.float32)
        corners = np.arange(3 * n_faces)
        return CreaseNormals(np.zeros((0, 3), np.float32), corners, corners, np.repeat(flat, 3, 0))

    pid = corner_ids(position_ids(positions) if ids is None else ids, faces)
    n_ids = int(pid.max()) + 1
    corner_pids = [np.ascontiguousarray(pid[k::3]) for k in range(3)]  # a column a corner
    sums = np.zeros((3, n_ids))

    def sum_axis(axis: int) -> None:
        weights = weighted[:, axis].astype(np.float64)
        for column in corner_pids:
            sums[axis] += np.bincount(column, weights, n_ids)

    with ThreadPoolExecutor(THREADS) as pool:
        list(pool.map(sum_axis, range(3)))
    vertex_normal = _unit_columns(sums)

    none = np.zeros(0, np.int64)
    no_sharp = CreaseNormals(vertex_normal, none, none, np.zeros((0, 3), np.float32))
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
    return CreaseNormals(
        vertex_normal, *smoothing_groups(pid, sharp_vertex, weighted, unit, crease_deg)
    )


def smoothing_groups(
    pid: np.ndarray,
    bent: np.ndarray,
    weighted: np.ndarray,
    unit: np.ndarray,
    crease_deg: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(corners, group of each, group normals) for every corner at a vertex where
    `bent[pid]` is set.

    A smoothing group is the set of corners around one vertex whose faces are reachable
    from each other by crossing edges whose two faces are within `crease_deg`; its normal
    is the area-weighted sum of its faces. Cost: one sort of the edges, O(F log F), and at
    most `BYTES_PER_FACE` bytes of arrays per face.

    The graph's nodes are the corners of the faces that have a bent corner, numbered
    3 * (the face's place among them) + (the corner's place in the face).
    """
    bent_corner = bent[pid]
    corners = _flatnonzero_small(bent_corner)
    if not len(corners):
        return corners, corners, np.zeros((0, 3), np.float32)
    has_bent = bent_corner.reshape(-1, 3).any(axis=1)
    del bent_corner
    tri, faces = pid.reshape(-1, 3), None
    if not has_bent.all():  # a CAD part: only the faces along its edges
        faces = np.flatnonzero(has_bent)
        tri = tri[faces]
    n_nodes = 3 * len(tri)
    lo_node, hi_node, key = _edges_at(tri, bent)
    first, second = _edge_pairs(key)
    del key, tri
    face_unit = unit if faces is None else unit[faces]
    joined = _smooth_across(
        lo_node[first] // 3, lo_node[second] // 3, face_unit, np.cos(np.radians(crease_deg))
    )
    first, second = first[joined], second[joined]
    del joined, face_unit
    a = np.concatenate([lo_node[first], hi_node[first]])
    b = np.concatenate([lo_node[second], hi_node[second]])
    del lo_node, hi_node, first, second
    root = connected_components(n_nodes, a, b)
    del a, b
    every_corner = len(corners) == 3 * len(weighted)
    face = None if every_corner else corners // 3
    if faces is None:
        group = root if every_corner else root[corners]
    else:
        place = np.cumsum(has_bent, dtype=root.dtype) - 1  # a face's place among them
        group = root[place[face] * 3 + (corners % 3).astype(root.dtype)]
        del place
    del root
    groups, group = _dense(group)
    sums = np.zeros((3, groups))

    def sum_axis(axis: int) -> None:
        weights = np.repeat(weighted[:, axis], 3) if face is None else weighted[face, axis]
        sums[axis] = np.bincount(group, weights, groups)

    with ThreadPoolExecutor(THREADS) as pool:
        list(pool.map(sum_axis, range(3)))
    normals = _unit_columns(sums)
    zero = np.flatnonzero(~(np.einsum("ij,ij->j", sums, sums) > 0))
    if len(zero):  # only faces without area: the first corner's own face, or +z
        first_corner = np.empty(groups, np.int64)
        first_corner[group[::-1]] = corners[::-1]
        normals[zero] = _unit_rows(unit[first_corner[zero] // 3].astype(np.float64))
    return corners, group, normals


def _flatnonzero_small(mask: np.ndarray) -> np.ndarray:
    """np.flatnonzero as int32 where the indices fit (half the memory), a chunk at a time."""
    if len(mask) >= 2**31:
        return np.flatnonzero(mask)
    parts = [
        np.flatnonzero(mask[part]).astype(np.int32) + np.int32(part.start)
        for part in chunks(len(mask), 1 << 22)
    ]
    return np.concatenate(parts) if parts else np.zeros(0, np.int32)


def _dense(labels: np.ndarray) -> tuple[int, np.ndarray]:
    """(count, labels renumbered 0 to count - 1, in the order of the old labels)."""
    used = np.zeros(int(labels.max()) + 1, dtype=bool)
    used[labels] = True
    number = np.cumsum(used, dtype=labels.dtype)
    number -= 1
    return int(number[-1]) + 1, number[labels]


#: Bytes of arrays per face at the peak of `smoothing_groups`, its result included (the
#: 3 edges of each face with two 4-byte nodes and an 8-byte key, the sort's keys, the
#: pairs, the labels; measured on a noisy scan, where every corner is bent: 203).
#: tests/test_normals.py measures it.
BYTES_PER_FACE = 224


def _edges_at(tri: np.ndarray, bent: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edges of the triangles `tri` (position ids) that touch a bent vertex: for
    each, the nodes (3 * triangle + corner) at its lower and its higher position id, and
    a key (lower id * ids + higher id) equal for equal edges."""
    n_ids = np.int64(len(bent))
    node_type = np.int32 if 3 * len(tri) < 2**31 else np.int64
    every_vertex_bent = bool(bent.all())
    uses = []
    for k in range(3):
        a, b = tri[:, k], tri[:, (k + 1) % 3]
        use = a != b
        if not every_vertex_bent:
            use &= bent[a] | bent[b]
        uses.append(None if use.all() else use)
    counts = [len(tri) if use is None else int(np.count_nonzero(use)) for use in uses]
    total = sum(counts)
    lo_node = np.empty(total, node_type)
    hi_node = np.empty(total, node_type)
    key = np.empty(total, np.int64)
    node = np.arange(0, 3 * len(tri), 3, dtype=node_type)

    def fill(k: int, start: int) -> None:
        use, part = uses[k], slice(start, start + counts[k])
        a, b = tri[:, k], tri[:, (k + 1) % 3]
        na = node
        if use is not None:
            a, b, na = a[use], b[use], node[use]
        swap = a > b
        k0, k1 = node_type(k), node_type((k + 1) % 3)
        np.add(na, np.where(swap, k1, k0), out=lo_node[part])
        np.add(na, np.where(swap, k0, k1), out=hi_node[part])
        np.minimum(a, b, out=key[part], casting="unsafe")
        key[part] *= n_ids
        key[part] += np.maximum(a, b)

    starts = np.cumsum([0, *counts[:2]])
    with ThreadPoolExecutor(THREADS) as pool:
        list(pool.map(fill, range(3), starts))
    return lo_node, hi_node, key


#: Faces on one edge compared with each other: all pairs up to this many (an edge of a
#: 2-manifold has 2); on an edge with more, each face with the next MAX_EDGE_FACES - 1.
MAX_EDGE_FACES = 8


def _edge_pairs(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) of entries with equal keys: every pair on an edge of up to
    `MAX_EDGE_FACES` faces, and a bounded window on bigger ones. Uses up `key`.

    The sort is of plain integers, in place: the key's low bits with the entry's index
    below them (several times faster than an argsort). The key's top bits, which fall
    off, are kept aside (in as few bytes as they need) to tell apart two keys that share
    the low bits. Pairs are found a chunk at a time: no temporaries of the full size.
    """
    n = len(key)
    index_bits = max((n - 1).bit_length(), 1)
    index_type = np.int32 if n < 2**31 else np.int64
    packed = key.view(np.uint64)
    top_bits = int(key.max(initial=0)).bit_length() - (64 - index_bits)
    high = None
    if top_bits > 0:
        high_type = np.uint8 if top_bits <= 8 else np.uint16 if top_bits <= 16 else np.uint32
        high = (packed >> np.uint64(64 - index_bits)).astype(high_type)
    for part in chunks(n, 1 << 20):
        packed[part] <<= np.uint64(index_bits)
        packed[part] |= np.arange(part.start, part.stop, dtype=np.uint64)
    packed.sort()
    index_mask, low_limit = np.uint64((1 << index_bits) - 1), np.uint64(1 << index_bits)
    firsts, seconds = [], []
    for step in range(1, MAX_EDGE_FACES):
        found = 0
        for part in chunks(n - step, 1 << 20):
            here = packed[part.start : part.stop]
            there = packed[part.start + step : part.stop + step]
            same = np.flatnonzero((here ^ there) < low_limit)
            if not len(same):
                continue
            a = (here[same] & index_mask).astype(index_type)
            b = (there[same] & index_mask).astype(index_type)
            if high is not None:
                exact = high[a] == high[b]
                a, b = a[exact], b[exact]
            firsts.append(a)
            seconds.append(b)
            found += len(same)
        if not found:
            break
    if not firsts:
        return np.zeros(0, index_type), np.zeros(0, index_type)
    return np.concatenate(firsts), np.concatenate(seconds)


def _smooth_across(
    face_a: np.ndarray, face_b: np.ndarray, unit: np.ndarray, cos_limit: float
) -> np.ndarray:
    """True where the edge between faces a and b is smooth: their normals are within the
    crease angle, or one has no area (it then takes its neighbours' normal)."""
    na, nb = unit[face_a], unit[face_b]
    dot = np.einsum("ij,ij->i", na, nb)
    no_area = (np.einsum("ij,ij->i", na, na) == 0) | (np.einsum("ij,ij->i", nb, nb) == 0)
    return (dot >= cos_limit - 1e-6) | no_area
