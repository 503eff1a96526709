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
from functools import partial
from types import ModuleType

import numpy as np

from orbitview.mesh.chunks import column_bounds, each_chunk
from orbitview.mesh.kernels import MAX_ELEMENTS, compiled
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
    lo, hi = column_bounds(positions)
    lo, hi = lo.astype(np.float64), hi.astype(np.float64)
    framed = framing([positions], lo, hi)  # far-out vertices fall in the border cells
    lo, hi = framed.lo, framed.hi
    step = max(float((hi - lo).max()), 1e-30) / cells
    kernels = _compiled_for(positions)
    if kernels is not None:
        key = np.empty(len(positions), dtype=np.int64)
        work = partial(kernels.grid_keys, positions, *lo.tolist(), step, cells, key)
        each_chunk(lambda part: work(part.start, part.stop), len(key))
        return _dense_numbers(key)
    grid = np.floor((positions.astype(np.float64) - lo) / step).clip(0, cells).astype(np.int64)
    key = (grid[:, 0] * (cells + 1) + grid[:, 1]) * (cells + 1) + grid[:, 2]  # < 2^63
    return _dense_numbers(key)


def _compiled_for(rows: np.ndarray) -> ModuleType | None:
    """The compiled kernels where they take `rows` as they are ((n, 3) float32)."""
    kernels = compiled()
    shaped = rows.dtype == np.float32 and rows.ndim == 2 and rows.shape[1] == 3
    if kernels is None or not shaped or len(rows) > MAX_ELEMENTS:
        return None
    return kernels if rows.flags.c_contiguous else None


def _as_int32(values: np.ndarray) -> np.ndarray | None:
    """Non-negative integers as int32 (a view of uint32 or int32, else a copy), None where
    some do not fit."""
    if not len(values) or len(values) > MAX_ELEMENTS or values.max() > MAX_ELEMENTS:
        return None
    if values.dtype == np.uint32:
        return np.ascontiguousarray(values).view(np.int32)
    if values.min() < 0:
        return None
    return np.ascontiguousarray(values, dtype=np.int32)


def _dense_numbers(key: np.ndarray, limit: int = MAX_ELEMENTS) -> tuple[np.ndarray, int]:
    """(number of each key, 0, 1, 2, ... densely, and how many keys there are): in the
    keys' order by numpy (a sort), in order of first use by the compiled hash table,
    which gives up (numbers unset, count `limit`) once `limit` keys are seen."""
    kernels = compiled()
    if kernels is not None and len(key) <= MAX_ELEMENTS:
        numbers = np.empty(len(key), dtype=np.int32)
        keys = np.ascontiguousarray(key, dtype=np.int64)
        return numbers, kernels.dense_numbers(keys, numbers, min(limit, MAX_ELEMENTS))
    unique_keys, number = np.unique(key, return_inverse=True)
    return number.ravel(), len(unique_keys)


def _cell_means(cell_of: np.ndarray, n_cells: int, values: np.ndarray) -> np.ndarray:
    """(n_cells, columns) float64: the mean of `values` rows in each cell."""
    counts = np.bincount(cell_of, minlength=n_cells).astype(np.float64)
    kernels = compiled()
    exact = values.dtype in (np.float32, np.uint8)  # float32 holds each value as it is
    if kernels is not None and exact and cell_of.dtype == np.int32:
        means = np.zeros((n_cells, values.shape[1]), dtype=np.float64)
        rows = np.ascontiguousarray(values, dtype=np.float32)
        kernels.cell_sums(cell_of, rows, means)
    else:
        columns = [
            np.bincount(cell_of, values[:, c].astype(np.float64), n_cells)
            for c in range(values.shape[1])
        ]
        means = np.stack(columns, 1)
    return means / np.maximum(counts, 1)[:, None]


def _cell_triangles(cell_of: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """The triangles between cells that the input triangles (`indices`) make: those that
    do not collapse, and of the many from one cell triangle the first (its winding)."""
    kernels = compiled()
    corners = indices.reshape(-1, 3)
    as_int32 = _as_int32(indices) if kernels is not None and cell_of.dtype == np.int32 else None
    if as_int32 is not None:
        first = np.zeros(len(corners), dtype=np.uint8)
        kernels.first_of_each_triangle(as_int32.reshape(-1, 3), first, cell_of)
        return cell_of[corners[np.flatnonzero(first)]]
    faces = cell_of[corners]
    keep = (
        (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    )
    faces = faces[keep]
    return faces[unique_triangles(faces)]


def unique_triangles(faces: np.ndarray) -> np.ndarray:
    """Indices of the first of each set of triangles with the same three corners (any
    order), in their original order. Rows are compared whole: no packing to overflow."""
    kernels = compiled()
    as_int32 = None if kernels is None else _as_int32(faces.ravel())
    if as_int32 is not None:
        first = np.empty(len(faces), dtype=np.uint8)
        kernels.first_of_each_triangle(as_int32.reshape(-1, 3), first, None)
        return np.flatnonzero(first)
    canonical = np.ascontiguousarray(np.sort(faces, axis=1), dtype=np.int64)
    rows = canonical.view(np.dtype((np.void, 24))).ravel()
    _, first = np.unique(rows, return_index=True)
    return np.sort(first)


def normal_bins(normals: np.ndarray, crease_deg: float) -> np.ndarray:
    """A bin number per unit normal, bins about `crease_deg` wide: the cube-map face
    (dominant axis and sign), then a k x k grid on that face."""
    k = max(int(np.ceil(90.0 / max(crease_deg, 1.0))), 1)
    kernels = _compiled_for(normals)
    if kernels is not None:
        bins = np.empty(len(normals), dtype=np.int64)
        each_chunk(
            lambda part: kernels.normal_bins(normals, k, bins, part.start, part.stop), len(bins)
        )
        return bins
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
        bins += cell_of.astype(np.int64) * (int(bins.max()) + 1)
        limit = int(1.5 * n_cells)  # more: the normals are noise (a scan), keep the cells
        split, n_split = _dense_numbers(bins, limit)
        if n_split < limit:
            cell_of, n_cells = split, n_split
    if primitive.uvs is not None:  # keep texture seams: split cells by UV cell as well
        uv_cell = np.floor(primitive.uvs.astype(np.float64) * cells).astype(np.int64)
        uv_cell -= uv_cell.min(axis=0)
        span = int(uv_cell.max()) + 1
        cell_of, n_cells = _dense_numbers((cell_of * span + uv_cell[:, 0]) * span + uv_cell[:, 1])
    centres = _cell_means(cell_of, n_cells, primitive.positions)
    faces = _cell_triangles(cell_of, primitive.indices)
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
