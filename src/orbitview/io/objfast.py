"""A fast path for the plainest OBJ files: only `v x y z` and `f a b c` lines (comments,
object, group and smoothing lines allowed), as scanners and mesh tools write big meshes.

numpy parses all the numbers in one C call, without importing trimesh. Anything else (UVs,
normals, materials, polygons, relative indices, vertex colours) returns None, and the file
goes through trimesh as usual, so the fast path never reads a file differently.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

#: Comment, object, group and smoothing lines, each found by the newline before it: a
#: literal first character lets the regex engine jump from line to line (much faster).
_SKIPPED_LINES = re.compile(rb"\n(?:#|[ogs](?=[ \t\r\n]))[^\n]*")
_NUMBER_BYTES = b"0123456789.-+eE \t\r\n"
_KEYWORDS_TO_SPACES = bytes.maketrans(b"vf", b"  ")


def read_simple(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices (n, 3) float64, faces (m, 3) int32, int64 past 2**31 vertices) of a plain
    triangle OBJ, else None. Each copy of the text is let go as soon as the next is made
    (a big file's text is bigger than its arrays)."""
    data = Path(path).read_bytes()
    if b"/" in data or b"mtl" in data:
        return None
    data = b"\n" + data
    body = _SKIPPED_LINES.sub(b"\n", data)
    del data
    if body.translate(None, _NUMBER_BYTES + b"vf"):
        return None  # other keywords (vt, vn, l, p, ...) or other characters
    n_vertices, n_faces = body.count(b"v"), body.count(b"f")
    if n_vertices == 0 or n_faces == 0 or body.rfind(b"v") > body.find(b"f"):
        return None  # the fast path needs every vertex before the first face
    try:
        with warnings.catch_warnings():  # older numpy warns where newer raises
            warnings.simplefilter("error", DeprecationWarning)
            body = body.translate(_KEYWORDS_TO_SPACES)
            numbers = np.fromstring(body, sep=" ")
        del body
    except (ValueError, DeprecationWarning):
        return None  # a stray sign or dot: trimesh reads (or explains) the file
    if len(numbers) != 3 * (n_vertices + n_faces):
        return None  # a vertex with colours, or a face that is not a triangle
    vertices = numbers[: 3 * n_vertices].reshape(-1, 3)
    indices = numbers[3 * n_vertices :]
    if (
        indices.min() < 1
        or indices.max() > n_vertices
        or not np.array_equal(indices, np.floor(indices))
    ):
        return None  # relative or out-of-range indices: trimesh resolves or reports them
    faces = indices.astype(np.int32 if n_vertices < 2**31 else np.int64).reshape(-1, 3)
    faces -= 1
    return vertices, faces
