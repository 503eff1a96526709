"""A fast path for the plainest PLY files: vertices with x, y, z (and other scalar
properties that carry no colour or texture coordinate), and triangles, as scanners and
mesh tools write big meshes, little-endian binary or ASCII (the Stanford bunny).

numpy reads both blocks straight from the file (an ASCII body's numbers in one parse a
block), without importing trimesh (half a second) or building its mesh object.
Anything else (big-endian files, colours, texture coordinates, face properties, polygons,
other elements, indices out of range) returns None, and the file goes through trimesh as
usual, so the fast path never reads a file differently.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orbitview.io.textnumbers import parse_numbers
from orbitview.mesh.vectors import index_type

_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}
#: Vertex properties trimesh turns into colours or texture coordinates: not this path's.
_APPEARANCE = {
    "red",
    "green",
    "blue",
    "alpha",
    "r",
    "g",
    "b",
    "a",
    "diffuse_red",
    "diffuse_green",
    "diffuse_blue",
    "diffuse_alpha",
    "s",
    "t",
    "u",
    "v",
    "texture_u",
    "texture_v",
    "texture_s",
    "texture_t",
}
_MAX_HEADER = 1 << 16


_FORMATS = {"format binary_little_endian 1.0": "binary", "format ascii 1.0": "ascii"}


def _header(path: Path) -> tuple[list[tuple[str, int, list[list[str]]]], int, str] | None:
    """(elements as (name, count, property lines), header length, "binary" or "ascii") of
    a little-endian binary or an ASCII PLY, else None."""
    with open(path, "rb") as handle:
        head = handle.read(_MAX_HEADER)
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        return None
    after = head.find(b"\n", end)
    if after < 0:
        return None
    lines = head[:end].decode("ascii", errors="replace").splitlines()
    layout = next((_FORMATS[line.strip()] for line in lines if line.strip() in _FORMATS), None)
    if layout is None:
        return None
    elements: list[tuple[str, int, list[list[str]]]] = []
    for line in lines[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info", "format"):
            continue
        if words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            elements[-1][2].append(words[1:])
        else:
            return None
    return elements, after + 1, layout


def read_simple(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices (n, 3) float64, faces (m, 3) int32, int64 past 2**31 vertices) of a plain
    triangle PLY, else None."""
    parsed = _header(path)
    if parsed is None:
        return None
    elements, offset, layout = parsed
    if [name for name, _, _ in elements] != ["vertex", "face"]:
        return None
    (_, n_vertices, vertex_props), (_, n_faces, face_props) = elements
    fields = []
    for prop in vertex_props:
        if len(prop) != 2 or prop[0] not in _TYPES or prop[1] in _APPEARANCE:
            return None  # a list, an unknown type, or colours / texture coordinates
        fields.append((prop[1], "<" + _TYPES[prop[0]]))
    names = [name for name, _ in fields]
    if not {"x", "y", "z"} <= set(names) or len(set(names)) != len(names):
        return None
    if (
        len(face_props) != 1
        or len(face_props[0]) != 4
        or face_props[0][0] != "list"
        or face_props[0][3] not in ("vertex_indices", "vertex_index")
    ):
        return None
    count_type, stored_index = (_TYPES.get(t) for t in face_props[0][1:3])
    if count_type is None or stored_index is None or stored_index[0] == "f":
        return None
    if layout == "ascii":
        return _read_ascii(path, offset, n_vertices, n_faces, fields)
    vertex_type = np.dtype(fields)
    face_type = np.dtype([("n", "<" + count_type), ("i", "<" + stored_index, 3)])
    expected = offset + n_vertices * vertex_type.itemsize + n_faces * face_type.itemsize
    if n_vertices == 0 or n_faces == 0 or Path(path).stat().st_size != expected:
        return None  # polygons other than triangles (or a truncated file): trimesh
    with open(path, "rb") as handle:
        handle.seek(offset)
        vertex_block = np.fromfile(handle, vertex_type, n_vertices)
        face_block = np.fromfile(handle, face_type, n_faces)
    if len(face_block) != n_faces or not (face_block["n"] == 3).all():
        return None
    faces = face_block["i"].astype(index_type(n_vertices))
    del face_block
    if faces.min() < 0 or faces.max() >= n_vertices:
        return None  # trimesh reports (or drops) out-of-range indices
    vertices = np.empty((n_vertices, 3))
    for axis, name in enumerate("xyz"):
        vertices[:, axis] = vertex_block[name]
    return vertices, faces


def _read_ascii(
    path: Path, offset: int, n_vertices: int, n_faces: int, fields: list[tuple[str, str]]
) -> tuple[np.ndarray, np.ndarray] | None:
    """The body of an ASCII PLY: a line per vertex, then a line per face (`3 a b c`),
    each block parsed by numpy in one call; each coordinate goes through its declared
    type, as trimesh does."""
    if n_vertices == 0 or n_faces == 0:
        return None
    with open(path, "rb") as handle:
        handle.seek(offset)
        body = handle.read()
    newlines = np.flatnonzero(np.frombuffer(body, np.uint8) == ord("\n"))
    lines = len(newlines) + (not body.endswith(b"\n"))
    if lines != n_vertices + n_faces or b"\n\n" in body:
        return None  # trimesh reads a line per element: blank or split lines are its
    split = int(newlines[n_vertices - 1]) + 1
    width = len(fields)
    try:
        numbers, face_numbers = parse_numbers(body[:split]), parse_numbers(body[split:])
    except (ValueError, DeprecationWarning):
        return None
    del body
    if len(numbers) != n_vertices * width or len(face_numbers) != 4 * n_faces:
        return None  # polygons other than triangles, or a vertex line of other length
    rows = numbers.reshape(n_vertices, width)
    face_rows = face_numbers.reshape(n_faces, 4)
    indices = face_rows[:, 1:]
    if not (face_rows[:, 0] == 3).all() or not np.array_equal(indices, np.floor(indices)):
        return None
    if indices.min() < 0 or indices.max() >= n_vertices:
        return None  # trimesh reports (or drops) out-of-range indices
    faces = indices.astype(index_type(n_vertices))
    names = [name for name, _ in fields]
    vertices = np.empty((n_vertices, 3))
    for axis, name in enumerate("xyz"):
        column = names.index(name)
        vertices[:, axis] = rows[:, column].astype(fields[column][1])
    return vertices, faces
