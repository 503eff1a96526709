"""Closest points on a triangle mesh by numpy and scipy (imported when used): the fallback
where the compiled search (`_distance.pyx`) is not built, and the tests' oracle for it.

A k-d tree of the triangles' centroids gives each point a few candidates and so an upper
bound u on its distance; any triangle with a point within u has its centroid within
u + (the largest centroid-to-corner distance), so the tree's ball query of that radius
holds the closest triangle, and exact point-triangle distances pick it.
"""

from __future__ import annotations

import numpy as np

from orbitview.errors import OrbitviewError

#: Points per block (the candidate pairs of one block are held at once).
BLOCK = 1 << 14
#: Nearest centroids tried first, for the upper bound.
FIRST_CANDIDATES = 4


def closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(n, 3) float64: the closest point of triangle (a[i], b[i], c[i]) to p[i], by
    Ericson's Voronoi regions (Real-Time Collision Detection 5.1.5), as in the kernel."""
    ab, ac, ap, bp, cp = b - a, c - a, p - a, p - b, p - c

    def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->i", u, v)

    d1, d2, d3, d4, d5, d6 = (
        dot(ab, ap),
        dot(ac, ap),
        dot(ab, bp),
        dot(ac, bp),
        dot(ab, cp),
        dot(ac, cp),
    )
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        q = a + ab * (vb * denom)[:, None] + ac * (vc * denom)[:, None]
        # The regions from the last in Ericson's order to the first: the first that holds wins.
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        regions = [
            ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), lambda: b + w[:, None] * (c - b)),
            ((vb <= 0) & (d2 >= 0) & (d6 <= 0), lambda: a + (d2 / (d2 - d6))[:, None] * ac),
            ((d6 >= 0) & (d5 <= d6), lambda: c),
            ((vc <= 0) & (d1 >= 0) & (d3 <= 0), lambda: a + (d1 / (d1 - d3))[:, None] * ab),
            ((d3 >= 0) & (d4 <= d3), lambda: b),
            ((d1 <= 0) & (d2 <= 0), lambda: a),
        ]
        for inside, point in regions:
            if inside.any():
                q = np.where(inside[:, None], point(), q)
        flat = ~(va + vb + vc > 0)  # triangles without area: the nearest of their sides,
        if flat.any():  # tested first, as in the kernel
            q[flat] = _closest_on_sides(p[flat], a[flat], b[flat], c[flat])
    return q


def _closest_on_segments(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(length2 > 0, np.einsum("ij,ij->i", p - a, ab) / length2, 0.0)
    t = np.where(t > 0, np.minimum(t, 1.0), 0.0)
    return a + t[:, None] * ab


def _closest_on_sides(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    sides = [_closest_on_segments(p, *ends) for ends in ((a, b), (b, c), (c, a))]
    d2 = np.stack([((p - q) ** 2).sum(1) for q in sides])
    nearest = np.argmin(d2, axis=0)  # the first of equals, as the kernel takes
    return np.choose(nearest[:, None], sides)


def closest_points(
    points: np.ndarray, positions: np.ndarray, faces: np.ndarray, normals: np.ndarray, tie: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distances (float64), closest points ((n, 3) float32) and faces (int32) of
    `points` on the triangles, with the kernel's rule for ties (see `distance.py`).
    scipy (not a dependency of orbitview's own) is imported here, only when it is used."""
    try:
        from scipy.spatial import cKDTree
    except ImportError:
        raise OrbitviewError(
            "distances without the compiled kernels need scipy, which is not installed",
            hint="pip install scipy, or install orbitview where a C compiler is found",
        ) from None
    corners = positions[faces].astype(np.float64)  # (m, 3, 3)
    centroids = corners.mean(axis=1)
    reach = float(np.sqrt(((corners - centroids[:, None]) ** 2).sum(-1)).max())
    tree = cKDTree(centroids)
    out_d = np.empty(len(points))
    out_q = np.empty((len(points), 3), np.float32)
    out_f = np.empty(len(points), np.int32)
    for start in range(0, len(points), BLOCK):
        p = points[start : start + BLOCK].astype(np.float64)
        k = min(FIRST_CANDIDATES, len(faces))
        first = tree.query(p, k)[1].reshape(len(p), k)
        bound = np.full(len(p), np.inf)
        for column in first.T:
            q = closest_on_triangles(p, *corners[column].transpose(1, 0, 2))
            bound = np.minimum(bound, np.sqrt(((p - q) ** 2).sum(1)))
        radius = bound * (1 + 1e-9) + reach + 1e-12
        lists = tree.query_ball_point(p, radius, workers=2)
        counts = np.fromiter(map(len, lists), np.int64, len(p))
        face = np.concatenate(lists).astype(np.int64)
        point = np.repeat(np.arange(len(p)), counts)
        q = closest_on_triangles(p[point], *corners[face].transpose(1, 0, 2))
        offset = p[point] - q
        d2 = (offset**2).sum(1)
        along = np.einsum("ij,ij->i", offset, normals[face])
        with np.errstate(divide="ignore", invalid="ignore"):
            cos = np.where(d2 > 0, np.abs(along) / np.sqrt(d2), 0.0)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        least = np.minimum.reduceat(d2, starts)[point]
        key = np.where(d2 <= least * (1 + tie), cos, -2.0)
        order = np.lexsort((key, point))
        chosen = order[np.cumsum(counts) - 1]  # the last of each point's run: the largest key
        out_f[start : start + len(p)] = face[chosen]
        out_q[start : start + len(p)] = q[chosen]
        distance = np.sqrt(d2[chosen])
        out_d[start : start + len(p)] = np.where(along[chosen] < 0, -distance, distance)
    return out_d, out_q, out_f
