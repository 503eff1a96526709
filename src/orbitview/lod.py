"""A reduced level of detail for big meshes, drawn while the camera moves.

Software OpenGL draws about 4 million triangles a second, so a 1M-triangle model turns at
4 frames a second. While the user drags, orbitview draws a copy simplified by vertex
clustering (Rossignac-Borrel): snap vertices to a grid, merge each cell's vertices into
their mean, drop the triangles that collapse. It is one pass of numpy, fast enough to run
in the background right after the first full-detail frame.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from orbitview.model import TRIANGLES, Model, Primitive
from orbitview.normals import crease_normals

#: Meshes with fewer triangles than this are drawn in full detail all the time.
LOD_THRESHOLD = 150_000
#: About how many triangles the reduced model keeps.
LOD_TARGET = 30_000


def needs_lod(model: Model) -> bool:
    return model.count(TRIANGLES) > LOD_THRESHOLD


def cluster(primitive: Primitive, cells: int) -> Primitive:
    """Vertex clustering on a grid of `cells` along the longest side of the bounds."""
    positions = primitive.positions.astype(np.float64)
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    step = max(float((hi - lo).max()), 1e-30) / cells
    grid = np.floor((positions - lo) / step).astype(np.int64).clip(0, cells)
    key = (grid[:, 0] * (cells + 1) + grid[:, 1]) * (cells + 1) + grid[:, 2]
    unique_keys, cell_of = np.unique(key, return_inverse=True)
    cell_of = cell_of.ravel()
    n_cells = len(unique_keys)
    counts = np.bincount(cell_of, minlength=n_cells).astype(np.float64)[:, None]
    centres = np.stack([np.bincount(cell_of, positions[:, a], n_cells) for a in range(3)], 1)
    centres /= counts

    faces = cell_of[primitive.indices.reshape(-1, 3)]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] !=
                                                                         faces[:, 2])
    faces = faces[keep]
    # The same cell triangle can come from many input triangles: keep one of each,
    # with the winding of the first.
    canonical = np.sort(faces, axis=1)
    packed = (canonical[:, 0] * n_cells + canonical[:, 1]) * n_cells + canonical[:, 2]
    _, first = np.unique(packed, return_index=True)
    faces = faces[np.sort(first)]

    normals = np.tile(np.float32([0.0, 0.0, 1.0]), (n_cells, 1))  # for cells left faceless
    smooth = crease_normals(centres, faces, 180.0, ids=np.arange(n_cells)).vertex
    normals[:len(smooth)] = smooth

    colors = None
    if primitive.colors is not None:
        sums = np.stack([np.bincount(cell_of, primitive.colors[:, c].astype(np.float64),
                                     n_cells) for c in range(4)], 1)
        colors = np.clip(np.rint(sums / counts), 0, 255).astype(np.uint8)
    return replace(primitive, solid=None, positions=centres.astype(np.float32),
                   indices=faces.astype(np.uint32).ravel(), normals=normals,
                   colors=colors, uvs=None, texture=None)


def reduce_model(model: Model, target: int = LOD_TARGET) -> Model:
    """A copy of `model` with its big triangle meshes clustered to about `target` in all."""
    total = max(model.count(TRIANGLES), 1)
    primitives = []
    for primitive in model.primitives:
        count = primitive.element_count
        if primitive.mode != TRIANGLES or count <= LOD_THRESHOLD // 4 \
                or primitive.texture is not None:
            primitives.append(primitive)
            continue
        share = target * count / total
        # A closed surface on an n-cell grid keeps roughly 4 n^2 triangles.
        cells = max(int(np.sqrt(share / 4.0)), 8)
        reduced = cluster(primitive, cells)
        if reduced.element_count > 1.5 * share:  # flatter or rougher than guessed: once more
            cells = max(int(cells * np.sqrt(share / reduced.element_count)), 8)
            reduced = cluster(primitive, cells)
        primitives.append(reduced)
    return replace(model, primitives=primitives, warnings=[])
