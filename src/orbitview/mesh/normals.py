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

_U64 = np.uint64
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
    """Area-weighted face normals (cross products, float32, as (3, faces) rows: one per
    axis, for fast sums) and the unit normals ((faces, 3) float32).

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
    weighted = np.empty((3, n_faces), dtype=np.float32)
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
        weighted[:, part] = cross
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


def _unit_columns(sums: np.ndarray | list[np.ndarray]) -> np.ndarray:
    """(3, n) sums of normals -> (n, 3) float32 unit rows (+z where a sum is 0), written
    straight into the result: no full-size temporaries for a big mesh. Given as a list of
    three rows, each row is let go once written (one row fewer at the peak)."""
    length = np.square(sums[0])
    for axis in (1, 2):
        length += np.square(sums[axis])
    np.sqrt(length, out=length)
    bad = np.flatnonzero(~(length > 1e-30))
    length[bad] = 1.0
    unit = np.empty((len(sums[0]), 3), dtype=np.float32)
    for axis in range(3):
        np.divide(sums[axis], length, out=unit[:, axis], casting="same_kind")
        if isinstance(sums, list):
            sums[axis] = None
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
    limit = np.cos(np.radians(crease_deg) / 2.0) - 1e-7
    if crease_deg < 180.0 and _mostly_bent(corner_pids, weighted, unit, limit):
        corner_pids.clear()  # a scan or a CAD soup: every corner goes to the graph
        no_vertex = np.zeros((0, 3), np.float32)
        return CreaseNormals(no_vertex, *smoothing_groups(pid, None, weighted, unit, crease_deg))
    vertex_normal = _vertex_normals(corner_pids, weighted, n_ids)

    none = np.zeros(0, np.int64)
    no_sharp = CreaseNormals(vertex_normal, none, none, np.zeros((0, 3), np.float32))
    if crease_deg >= 180.0:
        return no_sharp

    sharp_vertex = np.zeros(n_ids, dtype=bool)
    records = vertex_normal.view(_XYZ).ravel()

    def find_bent(part: slice) -> None:  # threads only ever write True: no lost updates
        face_unit = unit[part]
        for column in corner_pids:
            corner_pid = column[part]
            normal = np.take(records, corner_pid).view(np.float32).reshape(-1, 3)
            sharp_vertex[corner_pid[_bent(normal, face_unit, limit)]] = True

    each_chunk(find_bent, n_faces)
    corner_pids.clear()
    if not sharp_vertex.any():
        return no_sharp
    return CreaseNormals(
        vertex_normal, *smoothing_groups(pid, sharp_vertex, weighted, unit, crease_deg)
    )


#: Fewer sampled vertices than this (a small mesh): no sample, the filter is cheap.
MIN_SAMPLED = 2000
#: One position id in SAMPLE_EVERY (a power of 2) is sampled by `_mostly_bent`.
SAMPLE_EVERY = 64
#: With more than this share of the sampled vertices bent, the filter is skipped.
MOSTLY_BENT = 0.75


def _mostly_bent(
    corner_pids: list[np.ndarray], weighted: np.ndarray, unit: np.ndarray, limit: float
) -> bool:
    """Whether nearly every vertex would be bent (a scan, a CAD soup), judged on a sample.

    The filter (vertex normals, then a test of every corner) pays for itself when it
    spares most vertices the graph of `smoothing_groups`; when it spares almost none,
    it is a third of the work for nothing. Every face around a sampled position id is
    summed, so the sampled vertices' normals and bends are exact.
    """
    sampled_faces = [np.flatnonzero((column & (SAMPLE_EVERY - 1)) == 0) for column in corner_pids]
    count = sum(len(faces) for faces in sampled_faces)
    if count < MIN_SAMPLED:
        return False
    pairs = zip(corner_pids, sampled_faces, strict=True)
    sample = [column[faces] // SAMPLE_EVERY for column, faces in pairs]
    size = max(int(ids.max(initial=0)) for ids in sample) + 1
    sums = np.zeros((3, size))
    for ids, faces in zip(sample, sampled_faces, strict=True):
        for axis in range(3):
            _accumulate(sums[axis], ids, weighted[axis][faces])
    normal = _unit_columns(sums)
    used = np.zeros(size, dtype=bool)
    bent = np.zeros(size, dtype=bool)
    for ids, faces in zip(sample, sampled_faces, strict=True):
        bent[ids[_bent(normal[ids], unit[faces], limit)]] = True
        used[ids] = True
    return np.count_nonzero(bent) > MOSTLY_BENT * np.count_nonzero(used)


def _bent(vertex_normal: np.ndarray, face_unit: np.ndarray, limit: float) -> np.ndarray:
    """Which corners are bent: their face (one with area) is more than half the crease
    angle (`limit`, its cosine) off their vertex's normal."""
    has_area = np.einsum("ij,ij->i", face_unit, face_unit) > 0
    return has_area & (np.einsum("ij,ij->i", vertex_normal, face_unit) < limit)


#: np.add.at got its fast loops in NumPy 1.25; before, bincount is many times faster.
_FAST_ADD_AT = tuple(int(part) for part in np.__version__.split(".")[:2]) >= (1, 25)


def _accumulate(total: np.ndarray, index: np.ndarray, weights: np.ndarray) -> None:
    """total[index] += weights in place, where an index repeats too (float32 sums: the
    few faces around a vertex or in a group need no more, and no temporaries)."""
    if _FAST_ADD_AT:
        np.add.at(total, index, weights)
    else:
        total += np.bincount(index, weights, len(total))


def _vertex_normals(corner_pids: list[np.ndarray], weighted: np.ndarray, n_ids: int) -> np.ndarray:
    """(n_ids, 3) float32: each position's unit sum of the weighted normals around it."""
    sums = np.zeros((3, n_ids), np.float32)

    def sum_axis(axis: int) -> None:
        for column in corner_pids:
            _accumulate(sums[axis], column, weighted[axis])

    with ThreadPoolExecutor(THREADS) as pool:
        list(pool.map(sum_axis, range(3)))
    return _unit_columns(sums)


def smoothing_groups(
    pid: np.ndarray,
    bent: np.ndarray | None,
    weighted: np.ndarray,
    unit: np.ndarray,
    crease_deg: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(corners, group of each, group normals) for every corner at a vertex where
    `bent[pid]` is set (`bent=None`: every corner).

    A smoothing group is the set of corners around one vertex whose faces are reachable
    from each other by crossing edges whose two faces are within `crease_deg`; its normal
    is the area-weighted sum of its faces. Cost: one sort of the edges, O(F log F), and at
    most `BYTES_PER_FACE` bytes of arrays per face.

    The graph's nodes are the corners of the faces that have a bent corner, numbered
    3 * (the face's place among them) + (the corner's place in the face).
    """
    if bent is None:  # every corner: their numbers are made last, off the peak
        n_ids = int(pid.max(initial=-1)) + 1
        corners = None
        has_bent = None
    else:
        n_ids = len(bent)
        bent_corner = bent[pid]
        corners = _flatnonzero_small(bent_corner)
        has_bent = bent_corner.reshape(-1, 3).any(axis=1)
        del bent_corner
    if not len(pid) or (corners is not None and not len(corners)):
        none = np.zeros(0, np.int32)
        return none, none, np.zeros((0, 3), np.float32)
    tri, faces = pid.reshape(-1, 3), None
    if has_bent is not None and not has_bent.all():  # a CAD part: the faces along its edges
        faces = _flatnonzero_small(has_bent)
        tri = tri[faces]
    n_nodes = 3 * len(tri)
    packed, index_bits, high = _sorted_edges(tri, n_ids)
    del tri
    a, b = _smooth_joins(packed, index_bits, high, unit, faces, np.cos(np.radians(crease_deg)))
    del packed, high
    root = connected_components(n_nodes, a, b)
    del a, b
    every_corner = corners is None or len(corners) == len(pid)
    face = None if every_corner else corners // 3
    if faces is None:
        group = root if every_corner else root[corners]
    else:
        place = np.cumsum(has_bent, dtype=root.dtype) - 1  # a face's place among them
        group = root[place[face] * 3 + (corners % 3).astype(root.dtype)]
        del place
    del root
    groups, group = _dense(group)
    normals, zero = _group_sums(group, groups, weighted, face)
    if corners is None:
        corners = np.arange(len(pid), dtype=np.int32 if len(pid) < 2**31 else np.int64)
    if len(zero):  # only faces without area: the first corner's own face, or +z
        first_corner = np.empty(groups, np.int64)
        first_corner[group[::-1]] = corners[::-1]
        normals[zero] = _unit_rows(unit[first_corner[zero] // 3].astype(np.float64))
    return corners, group, normals


def _group_sums(
    group: np.ndarray, groups: int, weighted: np.ndarray, face: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """((groups, 3) float32 unit normals, the groups whose sum is 0): the sum of the weighted
    normals of the faces of each group's corners (`face` of each, None when the corners
    are all of them, in order), normalised. Summed in place, an axis to a thread."""
    sums = [np.zeros(groups, dtype=np.float32) for _ in range(3)]
    columns = [group] if face is not None else [group[k::3] for k in range(3)]

    def sum_axis(axis: int, column: np.ndarray) -> None:
        weights = weighted[axis] if face is None else weighted[axis][face]
        _accumulate(sums[axis], column, weights)

    for column in columns:  # a corner's column at a time, made contiguous once
        column = np.ascontiguousarray(column)
        with ThreadPoolExecutor(THREADS) as pool:
            list(pool.map(sum_axis, range(3), [column] * 3))
    zero = np.flatnonzero((sums[0] == 0) & (sums[1] == 0) & (sums[2] == 0))
    return _unit_columns(sums), zero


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
#: 3 edges of each face as one sorted 8-byte integer each, the joins of smooth edges,
#: the labels, the group sums in float32; measured on a noisy scan, where every corner is
#: bent: 108 through the filter, 95 when a sample skips it). tests/test_normals.py
#: measures both.
BYTES_PER_FACE = 120

#: Faces on one edge compared with each other: all pairs up to this many (an edge of a
#: 2-manifold has 2); on an edge with more, each face with the next MAX_EDGE_FACES - 1.
MAX_EDGE_FACES = 8


def _sorted_edges(tri: np.ndarray, n_ids: int) -> tuple[np.ndarray, int, np.ndarray | None]:
    """The 3 edges of each triangle of `tri` (position ids) as sorted plain integers.

    Edge k of triangle j is entry i = k * len(tri) + j. Its integer holds the edge's key
    (lower id * `n_ids` + higher id, equal for equal edges) above `index_bits` low bits:
    4 * i + 2 * (the edge has one id twice) + (its corner k has the higher id). A plain
    integer sort, in place, is several times faster than an argsort, and the nodes of the
    edge's two corners follow from the low bits (no arrays of them). The key's top bits
    that fall off are kept aside in `high` (as few bytes as they need, by entry), to tell
    apart two keys that share the low bits. Returns (sorted, index_bits, high or None).
    """
    t = len(tri)
    n = 3 * t
    index_bits = max((4 * n - 1).bit_length(), 1)
    key_bits = max((n_ids * n_ids - 1).bit_length(), 1)
    top_bits = key_bits - (64 - index_bits)
    high = None
    if top_bits > 0:
        high_type = np.uint8 if top_bits <= 8 else np.uint16 if top_bits <= 16 else np.uint32
        high = np.empty(n, high_type)
    packed = np.empty(n, np.uint64)
    ids, shift, down = _U64(n_ids), _U64(index_bits), _U64(64 - index_bits)
    count = np.arange(min(t, 1 << 16), dtype=np.uint64)

    def fill(part: slice) -> None:
        rows, m = tri[part], part.stop - part.start
        entry, scratch = np.empty(m, np.uint64), np.empty(m, np.uint64)
        for k in range(3):
            a, b = rows[:, k], rows[:, (k + 1) % 3]
            at = slice(k * t + part.start, k * t + part.stop)
            out = packed[at]
            np.minimum(a, b, out=out, casting="unsafe")
            out *= ids
            np.maximum(a, b, out=scratch, casting="unsafe")
            out += scratch
            if high is not None:
                np.right_shift(out, down, out=scratch)
                high[at] = scratch
            out <<= shift
            np.add(count[:m], _U64(at.start), out=entry)
            entry <<= _U64(2)
            flags = np.greater(a, b).view(np.uint8) | (np.equal(a, b).view(np.uint8) << 1)
            entry |= flags
            out |= entry

    each_chunk(fill, t, 1 << 16)
    packed.sort()
    return packed, index_bits, high


def _smooth_joins(
    packed: np.ndarray,
    index_bits: int,
    high: np.ndarray | None,
    unit: np.ndarray,
    faces: np.ndarray | None,
    cos_limit: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The graph edges (a, b) between corner nodes that a smooth edge joins: for each
    pair of faces on an edge (every pair on an edge of up to `MAX_EDGE_FACES` faces, a
    bounded window on bigger ones) whose normals are within the crease angle, or one of
    which has no area, the two corners at its lower id and the two at its higher id.

    `packed` is `_sorted_edges`'s; a triangle j there is face `faces[j]` of `unit`
    (all faces when None). Found a chunk at a time: no temporaries of the full size.
    """
    n = len(packed)
    t = n // 3
    node_type = np.int32 if n < 2**31 else np.int64
    index_mask, low_limit = _U64((1 << index_bits) - 1), _U64(1 << index_bits)
    records = np.ascontiguousarray(unit, dtype=np.float32).view(_XYZ).ravel()
    limit = np.float32(cos_limit - 1e-6)
    found: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
    parts_a: list[np.ndarray] = []
    parts_b: list[np.ndarray] = []

    def decode(entry: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(triangle, node offset at the lower id, at the higher id) of entries."""
        i = (entry >> _U64(2)).astype(node_type)
        k = (i >= t).view(np.int8) + (i >= 2 * t).view(np.int8)
        triangle = i - k.astype(node_type) * node_type(t)  # int8 * t overflows on NumPy 1
        after = k + 1
        after[after == 3] = 0
        swapped = (entry & _U64(1)).astype(bool)
        lo = np.where(swapped, after, k)
        return triangle, lo.astype(node_type), (k + after - lo).astype(node_type)

    def normals_of(triangle: np.ndarray) -> np.ndarray:
        face = triangle if faces is None else faces[triangle]
        return np.take(records, face).view(np.float32).reshape(-1, 3)

    for step in range(1, MAX_EDGE_FACES):
        found.clear()

        def joins_in(part: slice, step: int = step) -> None:
            here = packed[part.start : part.stop]
            there = packed[part.start + step : part.stop + step]
            same = np.flatnonzero((here ^ there) < low_limit)
            if not len(same):
                return
            count = len(same)
            first, second = here[same] & index_mask, there[same] & index_mask
            keep = (first & _U64(2)) == 0  # an edge from a vertex to itself joins nothing
            if high is not None:
                keep &= high[first >> _U64(2)] == high[second >> _U64(2)]
            if not keep.all():
                first, second = first[keep], second[keep]
            face_a, lo_a, hi_a = decode(first)
            face_b, lo_b, hi_b = decode(second)
            na, nb = normals_of(face_a), normals_of(face_b)
            dot = np.einsum("ij,ij->i", na, nb)
            smooth = dot >= limit
            smooth |= np.einsum("ij,ij->i", na, na) == 0
            smooth |= np.einsum("ij,ij->i", nb, nb) == 0
            base_a = face_a[smooth] * node_type(3)
            base_b = face_b[smooth] * node_type(3)
            found[part.start] = (
                count,
                np.concatenate([base_a + lo_a[smooth], base_a + hi_a[smooth]]),
                np.concatenate([base_b + lo_b[smooth], base_b + hi_b[smooth]]),
            )

        each_chunk(joins_in, n - step, 1 << 18)
        if not found:
            break
        for start in sorted(found):
            parts_a.append(found[start][1])
            parts_b.append(found[start][2])
    if not parts_a:
        return np.zeros(0, node_type), np.zeros(0, node_type)
    return np.concatenate(parts_a), np.concatenate(parts_b)
