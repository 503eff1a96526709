"""A reduced level of detail for big meshes and point clouds, drawn while the camera moves.

Software OpenGL draws about 4 million triangles a second, so a 1M-triangle model turns at
4 frames a second. While the user drags, orbitview draws a copy simplified by vertex
clustering (Rossignac-Borrel): snap vertices to a grid, merge each cell's vertices into
their mean, drop the triangles that collapse. It is one pass of numpy, fast enough to run
in the background right after the first full-detail frame.

The copy looks like the model in motion: vertices are merged only with vertices of about
the same normal, and the copy's normals use the model's crease angle (a CAD part's edges
stay sharp, not bevelled), textured vertices are merged only with vertices of nearby UVs
(so the texture stays on). Point clouds are thinned to every k-th point.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from orbitview.mesh.model import POINTS, TRIANGLES, Appearance, Model, Primitive
from orbitview.mesh.normals import DEFAULT_CREASE_DEG
from orbitview.mesh.outliers import framing
from orbitview.mesh.surface import surface

#: Meshes with fewer triangles than this are drawn in full detail all the time.
LOD_THRESHOLD = 150_000
#: About how many triangles the reduced model keeps.
LOD_TARGET = 30_000
#: Grids tried again, at most, when the first gives a count far from the target.
LOD_CORRECTIONS = 2
#: Point clouds with more points than this get a thinned copy (points are cheaper).
POINT_THRESHOLD = 1_000_000
#: About how many points the thinned copy keeps.
POINT_TARGET = 300_000


def needs_lod(model: Model) -> bool:
    return model.count(TRIANGLES) > LOD_THRESHOLD or model.count(POINTS) > POINT_THRESHOLD


def grid_cells(positions: np.ndarray, cells: int) -> tuple[np.ndarray, int]:
    """(cell of each position, number of occupied cells) on a grid of `cells` along the
    longest side of the bounds; cells are numbered 0, 1, 2, ... densely."""
    positions = positions.astype(np.float64)
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    framed = framing([positions], lo, hi)  # far-out vertices fall in the border cells
    lo, hi = framed.lo, framed.hi
    step = max(float((hi - lo).max()), 1e-30) / cells
    grid = np.floor((positions - lo) / step).clip(0, cells).astype(np.int64)
    key = (grid[:, 0] * (cells + 1) + grid[:, 1]) * (cells + 1) + grid[:, 2]  # < 2^63
    return _dense_numbers(key)


def _dense_numbers(key: np.ndarray) -> tuple[np.ndarray, int]:
    unique_keys, number = np.unique(key, return_inverse=True)
    return number.ravel(), len(unique_keys)


def _cell_means(cell_of: np.ndarray, n_cells: int, values: np.ndarray) -> np.ndarray:
    """(n_cells, columns) float64: the mean of `values` rows in each cell."""
    counts = np.bincount(cell_of, minlength=n_cells).astype(np.float64)
    means = np.stack(
        [
            np.bincount(cell_of, values[:, c].astype(np.float64), n_cells)
            for c in range(values.shape[1])
        ],
        1,
    )
    return means / np.maximum(counts, 1)[:, None]


def unique_triangles(faces: np.ndarray) -> np.ndarray:
    """Indices of the first of each set of triangles with the same three corners (any
    order), in their original order. Rows are compared whole: no packing to overflow."""
    canonical = np.ascontiguousarray(np.sort(faces, axis=1), dtype=np.int64)
    rows = canonical.view(np.dtype((np.void, 24))).ravel()
    _, first = np.unique(rows, return_index=True)
    return np.sort(first)


def normal_bins(normals: np.ndarray, crease_deg: float) -> np.ndarray:
    """A bin number per unit normal, bins about `crease_deg` wide: the cube-map face
    (dominant axis and sign), then a k x k grid on that face."""
    k = max(int(np.ceil(90.0 / max(crease_deg, 1.0))), 1)
    n = normals.astype(np.float64)
    axis = np.abs(n).argmax(axis=1)
    rows = np.arange(len(n))
    major = n[rows, axis]
    face = axis * 2 + (major < 0)
    u = n[rows, (axis + 1) % 3] / np.where(major == 0, 1, np.abs(major))
    v = n[rows, (axis + 2) % 3] / np.where(major == 0, 1, np.abs(major))
    # u and v run from -1 to 1 on a face; their angles are bins of equal width.
    iu = np.clip(((np.arctan(u) / (np.pi / 2) + 0.5) * k).astype(np.int64), 0, k - 1)
    iv = np.clip(((np.arctan(v) / (np.pi / 2) + 0.5) * k).astype(np.int64), 0, k - 1)
    return (face * k + iu) * k + iv


def cluster(
    primitive: Primitive, cells: int, crease_deg: float = DEFAULT_CREASE_DEG, by_normal: bool = True
) -> Primitive:
    """Vertex clustering of a triangle primitive on a grid of `cells` along the longest
    side of its bounds; `by_normal` merges only vertices of about the same normal,
    unless that splits most cells (noisy normals, where it would keep every vertex)."""
    cell_of, n_cells = grid_cells(primitive.positions, cells)
    if by_normal and primitive.normals is not None and crease_deg < 180:
        bins = normal_bins(primitive.normals, crease_deg)
        split, n_split = _dense_numbers(cell_of * (int(bins.max()) + 1) + bins)
        if n_split < 1.5 * n_cells:  # else the normals are noise (a scan): keep the cells
            cell_of, n_cells = split, n_split
    if primitive.uvs is not None:  # keep texture seams: split cells by UV cell as well
        uv_cell = np.floor(primitive.uvs.astype(np.float64) * cells).astype(np.int64)
        uv_cell -= uv_cell.min(axis=0)
        span = int(uv_cell.max()) + 1
        cell_of, n_cells = _dense_numbers((cell_of * span + uv_cell[:, 0]) * span + uv_cell[:, 1])
    centres = _cell_means(cell_of, n_cells, primitive.positions)
    faces = cell_of[primitive.indices.reshape(-1, 3)]
    keep = (
        (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    )
    faces = faces[keep]
    # The same cell triangle can come from many input triangles: keep one of each, with
    # the winding of the first.
    faces = faces[unique_triangles(faces)]
    look = Appearance(
        primitive.base_color,
        texture=primitive.texture,
        uvs=None
        if primitive.uvs is None
        else _cell_means(cell_of, n_cells, primitive.uvs).astype(np.float32),
        vertex_colors=None
        if primitive.colors is None
        else np.clip(np.rint(_cell_means(cell_of, n_cells, primitive.colors)), 0, 255).astype(
            np.uint8
        ),
    )
    vertices = centres.astype(np.float32) + np.float32(0.0)  # no -0.0, as surface() wants
    return surface(vertices, faces, look, crease_deg)


def thin_points(primitive: Primitive, target: int) -> Primitive:
    """Every k-th point (with its colour and normal), about `target` in all: a cloud's
    points come in scan order, so a stride keeps them spread over the whole cloud, and it
    costs nothing next to clustering ten million points."""
    stride = max(int(np.ceil(primitive.element_count / max(target, 1))), 1)
    pick = slice(None, None, stride)
    return replace(
        primitive,
        positions=primitive.positions[pick],
        colors=None if primitive.colors is None else primitive.colors[pick],
        normals=None if primitive.normals is None else primitive.normals[pick],
        indices=None,
    )


def _reduced(primitive: Primitive, share: float, crease_deg: float) -> Primitive:
    """`primitive` reduced to about `share` elements (one guess of the grid, then up to
    `LOD_CORRECTIONS` corrections while the count is far off: a CAD soup's cells split by
    normal, so its count jumps between grids, 6k then 79k triangles for a 30k target)."""
    if primitive.mode == POINTS:
        return thin_points(primitive, int(share))
    # A closed surface on an n-cell grid keeps roughly 4 n^2 triangles.
    cells = max(int(np.sqrt(share / 4.0)), 8)
    reduced = cluster(primitive, cells, crease_deg)
    for _ in range(LOD_CORRECTIONS):
        count = max(reduced.element_count, 1)
        if share / 2 < count < 1.5 * share:
            break  # rougher, flatter or sparser than guessed: a finer or coarser grid
        cells = max(int(cells * min(np.sqrt(share / count), 2.0)), 8)
        reduced = cluster(primitive, cells, crease_deg)
    return reduced


def reduce_model(
    model: Model,
    target: int = LOD_TARGET,
    crease_deg: float = DEFAULT_CREASE_DEG,
    point_target: int = POINT_TARGET,
) -> Model:
    """A copy of `model` with its big triangle meshes clustered to about `target`
    triangles in all, and its big point clouds thinned to about `point_target` points."""
    budgets = {
        TRIANGLES: (max(model.count(TRIANGLES), 1), target, LOD_THRESHOLD // 4),
        POINTS: (max(model.count(POINTS), 1), point_target, POINT_THRESHOLD // 4),
    }
    primitives = []
    for primitive in model.primitives:
        total, wanted, small = budgets.get(primitive.mode, (1, 0, np.inf))
        count = primitive.element_count
        if count <= small or (primitive.mode == TRIANGLES and primitive.indices is None):
            primitives.append(primitive)
            continue
        primitives.append(_reduced(primitive, wanted * count / total, crease_deg))
    return replace(model, primitives=primitives, warnings=[])
