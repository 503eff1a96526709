"""Small vector passes over big arrays, shared by the normals and the smoothing groups:
rows of 3 as records, cross products and unit vectors laid out for speed, in-place sums.
"""

from __future__ import annotations

import numpy as np

from orbitview.mesh.chunks import each_chunk

#: A normal's three coordinates as one record, for fast gathers (`np.take`).
XYZ = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4")])


def index_type(n: int) -> type:
    """The integer type for indices below `n`: int32 where they fit (half the memory)."""
    return np.int32 if n < 2**31 else np.int64


def cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross products of vectors laid out as (3, n) rows, one per axis: contiguous rows
    make the arithmetic fast (np.cross on (n, 3) rows is much slower)."""
    cross = np.empty_like(u)
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        np.multiply(u[a], v[b], out=cross[axis])
        cross[axis] -= u[b] * v[a]
    return cross


def unit_rows(vectors: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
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


def unit_columns(sums: np.ndarray) -> np.ndarray:
    """(3, n) sums of normals -> (n, 3) float32 unit rows (+z where a sum is 0), written
    straight into the result a cache-sized chunk at a time, on the cores: no full-size
    temporaries for a big mesh, and each sum read once."""
    unit = np.empty((len(sums[0]), 3), dtype=np.float32)

    def normalise(part: slice) -> None:
        length = np.square(sums[0][part])
        for axis in (1, 2):
            length += np.square(sums[axis][part])
        np.sqrt(length, out=length)
        bad = np.flatnonzero(~(length > 1e-30))
        length[bad] = 1.0
        for axis in range(3):
            np.divide(sums[axis][part], length, out=unit[part, axis], casting="same_kind")
        if len(bad):
            unit[bad + part.start] = (0.0, 0.0, 1.0)

    each_chunk(normalise, len(unit), 1 << 16)
    return unit


#: np.add.at got its fast loops in NumPy 1.25; before, bincount is many times faster.
_FAST_ADD_AT = tuple(int(part) for part in np.__version__.split(".")[:2]) >= (1, 25)


def accumulate(total: np.ndarray, index: np.ndarray, weights: np.ndarray) -> None:
    """total[index] += weights in place, where an index repeats too (float32 sums: the
    few faces around a vertex or in a group need no more, and no temporaries)."""
    if _FAST_ADD_AT:
        np.add.at(total, index, weights)
    else:
        total += np.bincount(index, weights, len(total))
