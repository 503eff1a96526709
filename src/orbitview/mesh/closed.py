"""Is a surface the boundary of a solid, and which way does it face?

A closed surface seen from outside hides its own back faces, so skipping them (back-face
culling) changes no visible pixel and, on software OpenGL, saves 40% of a big mesh's
frame. Which meshes that holds for must be known exactly: an open mesh, or a shell wound
the other way round from its neighbours, would show holes where the back faces were.
(One self-intersecting surface that turns itself inside out somewhere, with a positive
volume overall, is not caught; such surfaces bound no solid.)
"""

from __future__ import annotations

import numpy as np

from orbitview.mesh.chunks import CHUNK, column_bounds, each_chunk
from orbitview.mesh.graph import connected_components
from orbitview.mesh.kernels import MAX_ELEMENTS, compiled
from orbitview.mesh.model import INWARD, NOT_SOLID, OUTWARD, TRIANGLES, Model
from orbitview.mesh.vectors import cross_rows
from orbitview.mesh.weld import position_ids

#: A piece whose volume is below this times its area^1.5 counts as flat (a two-sided
#: sheet): its orientation says nothing, so it is not culled. A sphere has 0.094; a plate
#: a thousand times wider than thick, 3.5e-4.
_FLAT = 1e-6


def solid_orientation(
    corner_ids: np.ndarray, vertices: np.ndarray, faces: np.ndarray | None
) -> int:
    """OUTWARD when every connected piece is closed and wound counter-clockwise seen from
    outside, INWARD when all are wound the other way, else NOT_SOLID.

    `corner_ids` are the position ids of the triangle corners (3 per face, vertices at the
    same place sharing an id); `vertices[faces]` are the corners (`faces=None`: a soup).
    Closed means every directed edge a->b has exactly one partner b->a, so each edge joins
    two faces that agree on their winding; degenerate triangles, which draw nothing, are
    left out. Pieces are faces joined across edges (shells that only touch at a corner
    are two pieces); each must face the same way, found from the sign of its volume.
    """
    corners = np.asarray(corner_ids).reshape(-1, 3)
    proper = (
        (corners[:, 0] != corners[:, 1])
        & (corners[:, 1] != corners[:, 2])
        & (corners[:, 2] != corners[:, 0])
    )
    all_proper = bool(proper.all())
    if not all_proper:
        corners = corners[proper]
    piece = _pieces(corners) if len(corners) else None
    if piece is None:
        return NOT_SOLID
    low, high = column_bounds(vertices)
    volumes, areas = _volumes_and_areas(vertices, faces, (low + high) / 2)
    if not all_proper:
        volumes, areas = volumes[proper], areas[proper]
    pieces = np.unique(piece)
    piece_volume = np.bincount(piece, weights=volumes)[pieces] / 6.0
    flat = _FLAT * (np.bincount(piece, weights=areas)[pieces] / 2.0) ** 1.5
    if (piece_volume > flat).all():
        return OUTWARD
    if (piece_volume < -flat).all():
        return INWARD
    return NOT_SOLID


def find_solids(model: Model) -> None:
    """Set `solid` on each surface of `model` that has not been looked at yet.

    Slow for big meshes (a weld and an edge sort), so callers run it where it
    pays: after the first picture, before the next ones.
    """
    for primitive in model.primitives:
        if primitive.mode == TRIANGLES and primitive.solid is None:
            primitive.solid = primitive_orientation(primitive.positions, primitive.indices)


def primitive_orientation(positions: np.ndarray, indices: np.ndarray | None) -> int:
    """`solid_orientation` of a triangles primitive's buffers (welding them first)."""
    corner_count = len(positions) if indices is None else len(indices)
    if corner_count == 0 or corner_count % 3:
        return NOT_SOLID  # nothing, or not whole triangles
    ids = position_ids(positions)
    if indices is None:
        return solid_orientation(ids, positions, None)
    faces = np.asarray(indices).reshape(-1, 3)
    return solid_orientation(ids[faces], positions, faces)


def _pieces(corners: np.ndarray) -> np.ndarray | None:
    """The piece of each face (its smallest face joined to it across edges), None unless
    every directed edge has exactly one partner (`_edge_partners`)."""
    kernels = compiled()
    if kernels is not None and corners.size <= MAX_ELEMENTS and corners.max() <= MAX_ELEMENTS:
        piece = np.empty(len(corners), dtype=np.int32)
        ids = np.ascontiguousarray(corners, dtype=np.int32)
        return piece if kernels.closed_pieces(ids, int(corners.max()) + 1, piece) else None
    partners = _edge_partners(corners)
    if partners is None:
        return None
    links = partners // 3
    return connected_components(len(corners), links[:, 0], links[:, 1])


def _edge_partners(corners: np.ndarray) -> np.ndarray | None:
    """(edges / 2, 2): the directed edges (3 per face: corner k -> k+1, numbered face by
    face) in pairs a->b, b->a; None unless every edge has exactly one such partner.

    Sorts a 64-bit key per directed edge: its smaller id in the high half, the larger one
    and a bit for its direction in the low half. A paired edge sorts into two neighbouring
    keys, direction bit 0 then 1.
    """
    if corners.size % 2:
        return None  # edges come in pairs
    start = corners.ravel()
    end = corners[:, [1, 2, 0]].ravel()
    halves = np.empty((len(start), 2), dtype=np.uint32)  # little-endian: (low, high)
    np.minimum(start, end, out=halves[:, 1], casting="unsafe")
    np.maximum(start, end, out=halves[:, 0], casting="unsafe")
    halves[:, 0] <<= np.uint32(1)
    halves[:, 0] |= start > end
    key = halves.view(np.uint64).ravel()
    order = np.argsort(key)
    pairs = key[order].reshape(-1, 2)
    if (pairs[:, 0] & 1).any() or not (pairs[:, 1] & 1).all():
        return None
    edge = pairs >> np.uint64(1)
    if not ((edge[:, 0] == edge[:, 1]).all() and (edge[1:, 0] != edge[:-1, 1]).all()):
        return None
    return order.reshape(-1, 2)


def _volumes_and_areas(
    vertices: np.ndarray, faces: np.ndarray | None, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle's signed volume with `centre` and its area, both times 6 and 2:
    v0 . (v1 x v2) and |(v1 - v0) x (v2 - v0)|. A closed piece's volume is the same about
    any point, and near it the terms cancel least; float64 keeps the sign of a small piece
    far from the centre. A chunk of triangles at a time, so that the corners are never all
    gathered at once."""
    count = len(vertices) // 3 if faces is None else len(faces)
    volumes = np.empty(count, dtype=np.float64)
    areas = np.empty(count, dtype=np.float64)

    def measure(part: slice) -> None:
        points = vertices.reshape(-1, 3, 3)[part] if faces is None else vertices[faces[part]]
        # (corner, axis, face): each coordinate a contiguous row, as normals.face_normals
        v0, v1, v2 = np.ascontiguousarray(points.transpose(1, 2, 0), dtype=np.float64) - about
        volumes[part] = (v0 * cross_rows(v1, v2)).sum(axis=0)
        areas[part] = np.sqrt(np.square(cross_rows(v1 - v0, v2 - v0)).sum(axis=0))

    about = np.asarray(centre, dtype=np.float64)[:, None]
    each_chunk(measure, count, CHUNK // 4)  # 64k triangles: the float64 temporaries fit
    return volumes, areas
