# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False, nonecheck=False
"""Closest points on a triangle mesh's surface, compiled: a uniform grid of the triangles
(each one listed in every cell its bounding box overlaps), searched from a query point's
cell in growing shells of cells (skipping cells and triangles whose boxes are further
than the best so far, which starts at the last point's closest face) until the best
distance found is no more than the distance to the shells not yet searched; each
triangle by Ericson's closest point on a triangle (Real-Time Collision Detection, 5.1.5),
in double precision. A cell's triangles' corners are copied beside it, so that a query
reads them in one run of memory.

Typed memoryviews only (no numpy C headers), as in `_kernels.pyx`. The grid is built in
two passes (count, then fill, once `distance.py` has summed the counts); the queries
take a [start, stop) range of points and release the GIL, so Python threads run ranges
on each core. `distance_numpy.py` is the fallback and the tests' oracle.
"""

from libc.stdint cimport int32_t, int64_t
from libc.math cimport floor, sqrt, fabs, INFINITY


cdef inline int64_t _cell(double x, double lo, double inv_h, int64_t n) noexcept nogil:
    cdef double c = floor((x - lo) * inv_h)
    if c < 0:
        return 0
    if c > n - 1:
        return n - 1
    return <int64_t> c


cdef void _face_cells(
    const float[:, ::1] pos, const int32_t[:, ::1] faces, int64_t f,
    const double *lo, double inv_h, const int64_t *dims, int64_t *first, int64_t *last,
) noexcept nogil:
    """The range of cells, per axis, that face f's bounding box overlaps."""
    cdef int k, a
    cdef double x, mn, mx
    for a in range(3):
        mn = INFINITY
        mx = -INFINITY
        for k in range(3):
            x = pos[faces[f, k], a]
            if x < mn:
                mn = x
            if x > mx:
                mx = x
        first[a] = _cell(mn, lo[a], inv_h, dims[a])
        last[a] = _cell(mx, lo[a], inv_h, dims[a])


def grid_fill(
    const float[:, ::1] pos,
    const int32_t[:, ::1] faces,
    const double[::1] lo,
    double inv_h,
    const int64_t[::1] dims,
    int64_t[::1] cursor,
    int32_t[::1] items,
    float[:, ::1] corners,
    bint count_only,
) -> None:
    """Count pass (`count_only`: cursor[cell + 1] += 1 per face in that cell) or fill pass
    (cursor: each cell's next free place in `items`, from the summed counts): each place
    gets the face's number and its corners' 9 coordinates, so that a query reads a cell's
    triangles in one run of memory."""
    cdef int64_t f, i, j, k, cell, x
    cdef int64_t first[3]
    cdef int64_t last[3]
    cdef int64_t nx = dims[0], ny = dims[1]
    with nogil:
        for f in range(faces.shape[0]):
            _face_cells(pos, faces, f, &lo[0], inv_h, &dims[0], first, last)
            for k in range(first[2], last[2] + 1):
                for j in range(first[1], last[1] + 1):
                    for i in range(first[0], last[0] + 1):
                        cell = (k * ny + j) * nx + i
                        if count_only:
                            cursor[cell + 1] += 1
                        else:
                            items[cursor[cell]] = <int32_t> f
                            for x in range(9):
                                corners[cursor[cell], x] = pos[faces[f, x // 3], x % 3]
                            cursor[cell] += 1


cdef inline double _gap(double x, double lo, double hi) noexcept nogil:
    return lo - x if x < lo else (x - hi if x > hi else 0.0)


cdef inline double _box_gap2(
    const double *p, const double[::1] lo, double h, int64_t i, int64_t j, int64_t k
) noexcept nogil:
    """The squared distance from p to cell (i, j, k): a cell further than the best so far
    holds no closer triangle."""
    cdef double gx = _gap(p[0], lo[0] + i * h, lo[0] + (i + 1) * h)
    cdef double gy = _gap(p[1], lo[1] + j * h, lo[1] + (j + 1) * h)
    cdef double gz = _gap(p[2], lo[2] + k * h, lo[2] + (k + 1) * h)
    return gx * gx + gy * gy + gz * gz


cdef inline double _triangle_gap2(
    const double *p, const double *a, const double *b, const double *c
) noexcept nogil:
    """The squared distance from p to the triangle's bounding box: a lower bound, cheaper
    than the closest point."""
    cdef double g, total = 0
    cdef int x
    for x in range(3):
        g = _gap(p[x], min(a[x], min(b[x], c[x])), max(a[x], max(b[x], c[x])))
        total += g * g
    return total


cdef inline double _dot(const double *u, const double *v) noexcept nogil:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


cdef double _closest_on_segment(
    const double *p, const double *a, const double *b, double *q
) noexcept nogil:
    """The closest point of segment ab to p, into q; returns the squared distance."""
    cdef double ab[3]
    cdef double ap[3]
    cdef double t, length2, d2 = 0
    cdef int i
    for i in range(3):
        ab[i] = b[i] - a[i]
        ap[i] = p[i] - a[i]
    length2 = _dot(ab, ab)
    t = _dot(ap, ab) / length2 if length2 > 0 else 0.0
    t = 0.0 if not (t > 0) else (1.0 if t > 1 else t)
    for i in range(3):
        q[i] = a[i] + t * ab[i]
        d2 += (p[i] - q[i]) * (p[i] - q[i])
    return d2


cdef void _closest_on_sides(
    const double *p, const double *a, const double *b, const double *c, double *q
) noexcept nogil:
    cdef double other[3]
    cdef double best = _closest_on_segment(p, a, b, q), d2
    cdef int i
    d2 = _closest_on_segment(p, b, c, other)
    if d2 < best:
        best = d2
        for i in range(3):
            q[i] = other[i]
    d2 = _closest_on_segment(p, c, a, other)
    if d2 < best:
        for i in range(3):
            q[i] = other[i]


cdef void _closest_on_triangle(
    const double *p, const double *a, const double *b, const double *c, double *q
) noexcept nogil:
    """Ericson's closest point on triangle abc to p, by Voronoi regions of its features."""
    cdef double ab[3]
    cdef double ac[3]
    cdef double ap[3]
    cdef double bp[3]
    cdef double cp[3]
    cdef double d1, d2, d3, d4, d5, d6, va, vb, vc, v, w, denom
    cdef int i
    for i in range(3):
        ab[i] = b[i] - a[i]
        ac[i] = c[i] - a[i]
        ap[i] = p[i] - a[i]
        bp[i] = p[i] - b[i]
        cp[i] = p[i] - c[i]
    d1 = _dot(ab, ap)
    d2 = _dot(ac, ap)
    d3 = _dot(ab, bp)
    d4 = _dot(ac, bp)
    d5 = _dot(ab, cp)
    d6 = _dot(ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    if not (va + vb + vc > 0):  # a triangle without area: the nearest of its sides
        _closest_on_sides(p, a, b, c, q)
        return
    if d1 <= 0 and d2 <= 0:
        for i in range(3):
            q[i] = a[i]
        return
    if d3 >= 0 and d4 <= d3:
        for i in range(3):
            q[i] = b[i]
        return
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        v = d1 / (d1 - d3)
        for i in range(3):
            q[i] = a[i] + v * ab[i]
        return
    if d6 >= 0 and d5 <= d6:
        for i in range(3):
            q[i] = c[i]
        return
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        w = d2 / (d2 - d6)
        for i in range(3):
            q[i] = a[i] + w * ac[i]
        return
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        for i in range(3):
            q[i] = b[i] + w * (c[i] - b[i])
        return
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    for i in range(3):
        q[i] = a[i] + ab[i] * v + ac[i] * w


cdef struct Best:
    double d2, cos  # the squared distance, |cos| of the normal against the offset
    double q[3]
    int32_t f  # the face, -1: none yet
    int64_t m  # its place in the grid's items


cdef inline void _try(
    const double *p, const float[:, ::1] corners, const float[:, ::1] normals,
    const int32_t[::1] items, int64_t m, double tie, Best *best,
) noexcept nogil:
    """The grid's item m against the best so far (a face in several cells is tried again:
    its box is then no closer than the best)."""
    cdef double a[3]
    cdef double b[3]
    cdef double t[3]
    cdef double q[3]
    cdef double d2 = 0, off = 0, length, cos
    cdef int x
    cdef int32_t f
    for x in range(3):
        a[x] = corners[m, x]
        b[x] = corners[m, 3 + x]
        t[x] = corners[m, 6 + x]
    if _triangle_gap2(p, a, b, t) > best.d2:
        return  # its box is further than the best
    f = items[m]
    _closest_on_triangle(p, a, b, t, q)
    for x in range(3):
        d2 += (p[x] - q[x]) * (p[x] - q[x])
        off += (p[x] - q[x]) * normals[f, x]
    length = sqrt(d2)
    cos = fabs(off) / length if length > 0 else 0
    if d2 < best.d2 * (1 - tie) or (d2 <= best.d2 * (1 + tie) and cos > best.cos):
        if d2 < best.d2:
            best.d2 = d2
        best.cos = cos
        best.f = f
        best.m = m
        for x in range(3):
            best.q[x] = q[x]


def closest_points(
    const float[:, ::1] corners,
    const float[:, ::1] normals,
    const double[::1] lo,
    double h,
    const int64_t[::1] dims,
    const int64_t[::1] offsets,
    const int32_t[::1] items,
    const float[:, ::1] points,
    double tie,
    double[::1] distance,
    float[:, ::1] closest,
    int32_t[::1] face,
    int64_t start,
    int64_t stop,
) -> None:
    """For points [start, stop): the closest point on the surface, its face and the
    distance, signed by that face's normal against the offset (outward positive). Faces
    whose squared distance is within a factor (1 + `tie`) of the best (an edge or a
    corner that several share) go to the one whose normal is most along the offset."""
    cdef int64_t nx = dims[0], ny = dims[1], nz = dims[2]
    cdef int64_t n, f, m, r, i, j, k, c[3], cell, lo_i, hi_i, lo_j, hi_j, lo_k, hi_k, kstep
    cdef double p[3]
    cdef Best best
    cdef double d2, bound, side, off
    cdef int64_t previous = -1
    cdef int x
    cdef bint inner
    with nogil:
        for n in range(start, stop):
            for x in range(3):
                p[x] = points[n, x]
            c[0] = _cell(p[0], lo[0], 1.0 / h, nx)
            c[1] = _cell(p[1], lo[1], 1.0 / h, ny)
            c[2] = _cell(p[2], lo[2], 1.0 / h, nz)
            best.d2 = INFINITY
            best.cos = -1.0
            best.f = -1
            if previous >= 0:  # the last point's face: near it, so a tight first bound
                _try(p, corners, normals, items, previous, tie, &best)
            r = 0
            while True:
                lo_i = max(c[0] - r, 0)
                hi_i = min(c[0] + r, nx - 1)
                lo_j = max(c[1] - r, 0)
                hi_j = min(c[1] + r, ny - 1)
                lo_k = max(c[2] - r, 0)
                hi_k = min(c[2] + r, nz - 1)
                for i in range(lo_i, hi_i + 1):
                    for j in range(lo_j, hi_j + 1):
                        # Inside the shell's faces in x and y: only its two z layers.
                        inner = r > 0 and i != c[0] - r and i != c[0] + r
                        inner = inner and j != c[1] - r and j != c[1] + r
                        kstep = 2 * r if inner else 1
                        k = c[2] - r if inner else lo_k
                        while k <= hi_k:
                            if k >= lo_k and _box_gap2(p, lo, h, i, j, k) <= best.d2:
                                cell = (k * ny + j) * nx + i
                                for m in range(offsets[cell], offsets[cell + 1]):
                                    _try(p, corners, normals, items, m, tie, &best)
                            k += kstep
                # The distance from p to the cells not searched yet (none beyond the grid).
                bound = INFINITY
                for x in range(3):
                    if c[x] - r > 0:
                        side = p[x] - (lo[x] + (c[x] - r) * h)
                        bound = min(bound, side)
                    if c[x] + r < dims[x] - 1:
                        side = lo[x] + (c[x] + r + 1) * h - p[x]
                        bound = min(bound, side)
                if bound == INFINITY or (best.f >= 0 and best.d2 <= bound * bound):
                    break
                r += 1
            face[n] = best.f
            previous = best.m if best.f >= 0 else -1
            if best.f < 0:
                distance[n] = INFINITY
                continue
            off = 0
            d2 = 0
            for x in range(3):
                closest[n, x] = <float> best.q[x]
                off += (p[x] - best.q[x]) * normals[best.f, x]
                d2 += (p[x] - best.q[x]) * (p[x] - best.q[x])
            distance[n] = -sqrt(d2) if off < 0 else sqrt(d2)
