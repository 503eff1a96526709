"""Smoothing groups: the corners around each vertex joined across smooth edges.

The crease normals' general case (`normals.crease_normals` sends here the corners it
cannot settle cheaply): a corner's normal is the area-weighted normal of its group,
the faces around its vertex reachable from its own face by crossing edges whose two
faces are within the crease angle. Found with one sort of the edges, a dihedral test
per edge and connected components (`graph.py`): O(F log F) time and a fixed number of
bytes per face (`BYTES_PER_FACE`), whatever the noise or the valence.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any

import numpy as np

from orbitview.mesh.chunks import chunks, each_chunk
from orbitview.mesh.graph import connected_components
from orbitview.mesh.vectors import XYZ, accumulate, index_type, unit_columns, unit_rows

_U64 = np.uint64


def smoothing_groups(
    pid: np.ndarray | list[np.ndarray],
    bent: np.ndarray | None,
    weighted: np.ndarray,
    unit: np.ndarray | list[np.ndarray],
    crease_deg: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(corners, group of each, group normals) for every corner at a vertex where
    `bent[pid]` is set (`bent=None`: every corner).

    A smoothing group is the set of corners around one vertex whose faces are reachable
    from each other by crossing edges whose two faces are within `crease_deg`; its normal
    is the area-weighted sum of its faces. Cost: one sort of the edges, O(F log F), and at
    most `BYTES_PER_FACE` bytes of arrays per face.

    `pid` (position id of every corner) and `unit` (unit face normals) may each be handed
    over in a one-element list, which is emptied: the array is then let go here once used
    (pid after the edges, unit after the joins), off the peak of a big mesh.

    The graph's nodes are the corners of the faces that have a bent corner, numbered
    3 * (the face's place among them) + (the corner's place in the face).
    """
    pid = pid.pop() if isinstance(pid, list) else pid
    unit = unit.pop() if isinstance(unit, list) else unit
    n_corners = len(pid)
    if bent is None:  # every corner: their numbers are made last, off the peak
        n_ids = int(pid.max(initial=-1)) + 1
        corners = None
        has_bent = None
    else:
        n_ids = len(bent)
        bent_corner = bent[pid]
        corners = flatnonzero_small(bent_corner)
        has_bent = bent_corner.reshape(-1, 3).any(axis=1)
        del bent_corner
    if not n_corners or (corners is not None and not len(corners)):
        none = np.zeros(0, np.int32)
        return none, none, np.zeros((0, 3), np.float32)
    tri, faces = pid.reshape(-1, 3), None
    del pid
    if has_bent is not None and not has_bent.all():  # a CAD part: the faces along its edges
        faces = flatnonzero_small(has_bent)
        tri = tri[faces]
    n_nodes = 3 * len(tri)
    packed, index_bits, high = _sorted_edges(tri, n_ids)
    del tri
    a, b = _smooth_joins(packed, index_bits, high, unit, faces, np.cos(np.radians(crease_deg)))
    del packed, high, unit
    root = connected_components(n_nodes, a, b)
    del a, b
    every_corner = corners is None or len(corners) == n_corners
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
        corners = np.arange(n_corners, dtype=index_type(n_corners))
    if len(zero):  # only faces without area: the first corner's own face, or +z
        first_corner = np.empty(groups, np.int64)
        first_corner[group[::-1]] = corners[::-1]
        own_face = weighted[:, first_corner[zero] // 3].T  # its unit normal, or 0
        normals[zero] = unit_rows(own_face.astype(np.float64))
    return corners, group, normals


def _group_sums(
    group: np.ndarray, groups: int, weighted: np.ndarray, face: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """((groups, 3) float32 unit normals, the groups whose sum is 0): the sum of the weighted
    normals of the faces of each group's corners (`face` of each, None when the corners
    are all of them, in order), normalised. Summed in place (`np.add.at` keeps the GIL:
    threads would only take turns)."""
    sums = np.zeros((3, groups), dtype=np.float32)
    if face is not None:
        for axis in range(3):
            accumulate(sums[axis], group, weighted[axis][face])
    else:
        for k in range(3):  # a corner's column at a time, made contiguous once
            column = np.ascontiguousarray(group[k::3])
            for axis in range(3):
                accumulate(sums[axis], column, weighted[axis])
    zero = np.flatnonzero((sums[0] == 0) & (sums[1] == 0) & (sums[2] == 0))
    return unit_columns(sums), zero


def flatnonzero_small(mask: np.ndarray) -> np.ndarray:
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


def _has_edge_of_three(found: dict[int, tuple[tuple[int, int, bool], Any, Any]]) -> bool:
    """Whether step 1 of `_smooth_joins` matched two neighbouring entries (i, i + 1) and
    (i + 1, i + 2): three entries of one key, an edge of three faces or more. `found` has
    each chunk's (first match, last match, whether two of its matches are neighbours)."""
    runs = [found[start][0] for start in sorted(found)]
    if any(neighbours for _, _, neighbours in runs):
        return True
    return any(last + 1 == first for (_, last, _), (first, _, _) in pairwise(runs))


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
    node_type = index_type(n)
    index_mask, low_limit = _U64((1 << index_bits) - 1), _U64(1 << index_bits)
    records = np.ascontiguousarray(unit, dtype=np.float32).view(XYZ).ravel()
    limit = np.float32(cos_limit - 1e-6)
    found: dict[int, tuple[tuple[int, int, bool], np.ndarray, np.ndarray]] = {}
    any_without_area = not bool((np.einsum("ij,ij->i", unit, unit) > 0).all())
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
            # where matches lie: neighbouring ones are an edge of 3 or more faces
            runs = (int(same[0]), int(same[-1]), bool((np.diff(same) == 1).any()))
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
            if any_without_area:
                smooth |= np.einsum("ij,ij->i", na, na) == 0
                smooth |= np.einsum("ij,ij->i", nb, nb) == 0
            base_a = face_a[smooth] * node_type(3)
            base_b = face_b[smooth] * node_type(3)
            found[part.start] = (
                runs,
                np.concatenate([base_a + lo_a[smooth], base_a + hi_a[smooth]]),
                np.concatenate([base_b + lo_b[smooth], base_b + hi_b[smooth]]),
            )

        each_chunk(joins_in, n - step, 1 << 18)
        if not found:
            break
        for start in sorted(found):
            parts_a.append(found[start][1])
            parts_b.append(found[start][2])
        if step == 1 and not _has_edge_of_three(found):
            break  # a 2-manifold: no edge has a third face, no later step finds any
    if not parts_a:
        return np.zeros(0, node_type), np.zeros(0, node_type)
    return np.concatenate(parts_a), np.concatenate(parts_b)
