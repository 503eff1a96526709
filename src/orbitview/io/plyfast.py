"""A fast path for the plain PLY files that scanners, MeshLab and Open3D write: vertices
with x, y, z (and other scalar properties), 8-bit colours per vertex or per face, and
triangles or none (a point cloud, whose normals are kept), little-endian binary or ASCII
(the Stanford bunny).

numpy reads both blocks straight from the file (an ASCII body's numbers in one parse a
block), without importing trimesh (half a second) or building its mesh object.
Anything else (big-endian files, colours other than 8-bit red, green, blue and alpha,
texture coordinates, other face properties, polygons, other elements, indices out of
range) returns None, and the file goes through trimesh as usual, so the fast path never
reads a file differently: the tests compare what both paths draw.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orbitview.errors import LoadError
from orbitview.io.plyheader import PlyProperty
from orbitview.io.probe import Probe, probed
from orbitview.io.textnumbers import newline_offsets, numbers_per_line, parse_numbers
from orbitview.mesh.vectors import index_type

#: The record types this path reads (of `plyheader.PLY_TYPES`): no float16 or 64-bit
#: integers, which trimesh reads its own way.
_READ_TYPES = frozenset({"i1", "u1", "i2", "u2", "i4", "u4", "f4", "f8"})
#: Vertex properties trimesh turns into colours or texture coordinates (and the diffuse_*
#: colours, which orbitview reads for points). Of these, this path reads only 8-bit colours.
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
#: What an ASCII body may hold here: numbers (nan and inf too), spaces, tabs and line
#: ends. trimesh splits the text with Python's splitlines, which also breaks lines at a
#: lone \r, \v, \f and others: files with those are trimesh's.
_ASCII_BODY_BYTES = b"0123456789+-.eE \t\r\n" + b"nNaAiIfFtTyY"
#: The layouts this path reads, as the header's format line names them (version 1.0).
_LAYOUTS = {"binary_little_endian": "binary", "ascii": "ascii"}
#: The colour channels trimesh reads, in its order; red, green and blue must be there.
_CHANNELS = ("red", "green", "blue", "alpha")
#: MeshLab's and PCL's names, which trimesh leaves unread and orbitview reads for points.
_DIFFUSE = ("diffuse_red", "diffuse_green", "diffuse_blue", "diffuse_alpha")


@dataclass
class PlyContents:
    """What the fast path read: float64 vertices (n, 3), triangles (m, 3) or None for a
    point cloud, and what trimesh would keep of the rest: RGBA uint8 colours per vertex,
    else per face (trimesh prefers the vertex ones), and a point cloud's normals (n, 3)."""

    vertices: np.ndarray | None  # None once the loader has taken it
    faces: np.ndarray | None
    vertex_colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None
    point_normals: np.ndarray | None = None


@dataclass
class _Layout:
    """The properties of the vertex and face records, as numpy fields."""

    vertex_fields: list[tuple[str, str]]
    vertex_channels: list[str]  # the colour channels among the vertex fields, or []
    point_channels: list[str]  # the diffuse_* ones, which only a point cloud shows
    count_type: str
    index_type: str
    face_fields: list[str]  # the face's colour channels, in the file's order
    face_channels: list[str]  # the same, in trimesh's order (red, green, blue, alpha)


def read_simple(source: Probe | Path) -> PlyContents | None:
    """The contents of a plain triangle or point PLY, else None (read it with trimesh)."""
    try:
        facts = probed(source)
    except LoadError:
        return None
    header = facts.ply
    if header is None or not header.plain or header.version != "1.0":
        return None
    form, elements = _LAYOUTS.get(header.format), header.elements
    names = [element.name for element in elements]
    if form is None or names not in (["vertex"], ["vertex", "face"]) or not elements[0].count:
        return None
    vertex, face = elements[0], elements[1] if len(elements) == 2 else None
    n_vertices, n_faces = vertex.count, face.count if face else 0
    layout = _layout(vertex.properties, face.properties if face else None)
    if layout is None:
        return None
    path, offset = facts.path, header.data_start
    if form == "ascii":
        records = _read_ascii(path, offset, n_vertices, n_faces, layout)
    else:
        records = _read_binary(facts, offset, n_vertices, n_faces, layout)
    if records is None:
        return None
    vertex_block, indices, face_block = records
    del records
    faces = None
    if indices is not None:
        if indices.min() < 0 or indices.max() >= n_vertices:
            return None  # trimesh reports (or drops) out-of-range indices
        faces = indices.astype(index_type(n_vertices))
        del indices  # a view of the whole face block: let it go before the vertices
    face_colors = None
    if face_block is not None and not layout.vertex_channels:  # trimesh prefers vertex ones
        face_colors = _rgba(face_block, layout.face_channels)
    del face_block
    vertices = np.empty((n_vertices, 3))
    for axis, name in enumerate("xyz"):
        vertices[:, axis] = vertex_block[name]
    # A point cloud's colours may be MeshLab's diffuse_* ones (which orbitview reads for points).
    channels = layout.vertex_channels or (layout.point_channels if faces is None else [])
    contents = PlyContents(vertices, faces, _rgba(vertex_block, channels), face_colors)
    if faces is None and {"nx", "ny", "nz"} <= set(vertex_block.dtype.names):
        normals = [vertex_block[name] for name in ("nx", "ny", "nz")]
        contents.point_normals = np.column_stack(normals)
    return contents


def _layout(
    vertex_props: tuple[PlyProperty, ...], face_props: tuple[PlyProperty, ...] | None
) -> _Layout | None:
    """The record fields of a vertex and a face, if this path reads them; else None."""
    fields = []
    for prop in vertex_props:
        if prop.count_type is not None or prop.type not in _READ_TYPES:
            return None  # a list, or a type read otherwise
        colour = prop.name in _CHANNELS + _DIFFUSE and prop.type == "u1"
        if prop.name in _APPEARANCE and not colour:
            return None  # texture coordinates, or colours trimesh would convert
        fields.append((prop.name, "<" + prop.type))
    names = [name for name, _ in fields]
    if not {"x", "y", "z"} <= set(names) or len(set(names)) != len(names):
        return None
    vertex_channels, point_channels = _channels(names, _CHANNELS), _channels(names, _DIFFUSE)
    if vertex_channels is None or point_channels is None:
        return None
    if face_props is None:
        return _Layout(fields, vertex_channels, point_channels, "u1", "i4", [], [])
    if not face_props:
        return None
    indices, *others = face_props
    if (
        indices.count_type not in _READ_TYPES
        or indices.type not in _READ_TYPES
        or indices.type[0] == "f"
        or indices.name not in ("vertex_indices", "vertex_index")
    ):
        return None  # not a list of whole numbers first (None is not among the types)
    if any(prop.count_type is not None or prop.type != "u1" for prop in others):
        return None  # other face properties than 8-bit colours
    face_fields = [prop.name for prop in others]
    face_channels = _channels(face_fields, _CHANNELS)
    if face_channels is None or len(face_channels) != len(others):
        return None
    return _Layout(
        fields,
        vertex_channels,
        point_channels,
        indices.count_type,
        indices.type,
        face_fields,
        face_channels,
    )


def _channels(names: list[str], channels: tuple[str, ...]) -> list[str] | None:
    """The `channels` among property names, in their order: [] without any, the first
    three (red, green, blue) and maybe the fourth (alpha), else None (a channel missing,
    or a name twice)."""
    present = [name for name in channels if name in names]
    if not present:
        return []
    if present[:3] != list(channels[:3]) or len(set(names)) != len(names):
        return None
    return present


def _rgba(block: np.ndarray, channels: list[str]) -> np.ndarray | None:
    """RGBA uint8 colours from a record block's channels (alpha 255 where it has none)."""
    if not channels:
        return None
    rgba = np.full((len(block), 4), 255, dtype=np.uint8)
    for column, name in enumerate(channels):
        rgba[:, column] = block[name]
    return rgba


def _read_binary(
    facts: Probe, offset: int, n_vertices: int, n_faces: int, layout: _Layout
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None] | None:
    """(vertex records, triangles or None, face records or None) of a binary body."""
    vertex_type = np.dtype(layout.vertex_fields)
    face_type = np.dtype(
        [("n", "<" + layout.count_type), ("i", "<" + layout.index_type, 3)]
        + [(name, "u1") for name in layout.face_fields]
    )
    expected = offset + n_vertices * vertex_type.itemsize + n_faces * face_type.itemsize
    if facts.size != expected:
        return None  # polygons other than triangles (or a truncated file): trimesh
    with open(facts.path, "rb") as handle:
        handle.seek(offset)
        vertex_block = np.fromfile(handle, vertex_type, n_vertices)
        face_block = np.fromfile(handle, face_type, n_faces) if n_faces else None
    faces_read = n_faces if face_block is None else len(face_block)
    if len(vertex_block) < n_vertices or faces_read < n_faces:  # the file shrank while read
        raise LoadError("cut short while it was read", facts.path, "try again once it is complete")
    if face_block is None:
        return vertex_block, None, None
    if len(face_block) != n_faces or not (face_block["n"] == 3).all():
        return None
    return vertex_block, face_block["i"], face_block if layout.face_fields else None


def _read_ascii(
    path: Path, offset: int, n_vertices: int, n_faces: int, layout: _Layout
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None] | None:
    """The body of an ASCII PLY: a line per vertex, then a line per face (`3 a b c`, then
    its colour), each block parsed by numpy in one call; each value goes through its
    declared type, as trimesh does."""
    with open(path, "rb") as handle:
        handle.seek(offset)
        body = handle.read()
    if body.translate(None, _ASCII_BODY_BYTES) or body.count(b"\r") != body.count(b"\r\n"):
        return None  # bytes at which trimesh (Python's splitlines) would break a line
    chars = np.frombuffer(body, np.uint8)
    newlines = newline_offsets(chars)
    lines = len(newlines) + (not body.endswith(b"\n"))
    if lines != n_vertices + n_faces:
        return None  # trimesh reads a line per element
    width, face_width = len(layout.vertex_fields), 4 + len(layout.face_fields)
    per_line = numbers_per_line(chars, newlines, lines)
    if (per_line[:n_vertices] != width).any() or (per_line[n_vertices:] != face_width).any():
        return None  # a blank or split line, polygons other than triangles
    del chars
    split = int(newlines[n_vertices - 1]) + 1 if n_faces else len(body)
    try:
        numbers, face_numbers = parse_numbers(body[:split]), parse_numbers(body[split:])
    except (ValueError, DeprecationWarning):
        return None
    del body
    if len(numbers) != n_vertices * width or len(face_numbers) != face_width * n_faces:
        return None  # a word numpy parses as more or fewer numbers than it counted
    rows = numbers.reshape(n_vertices, width)
    used = {"x", "y", "z", "nx", "ny", "nz", *layout.vertex_channels, *layout.point_channels}
    fields = [(column, name, kind) for column, (name, kind) in enumerate(layout.vertex_fields)]
    fields = [field for field in fields if field[1] in used]  # the others are not drawn
    vertex_block = np.empty(n_vertices, [(name, kind) for _, name, kind in fields])
    for column, name, kind in fields:
        if not _fits(rows[:, column], kind):
            return None
        vertex_block[name] = rows[:, column].astype(kind)
    if not n_faces:
        return vertex_block, None, None
    face_rows = face_numbers.reshape(n_faces, face_width)
    if not (face_rows[:, 0] == 3).all() or not _whole(face_rows[:, 1:]):
        return None
    face_block = None
    if layout.face_fields:
        face_block = np.empty(n_faces, [(name, "u1") for name in layout.face_fields])
        for column, name in enumerate(layout.face_fields, start=4):
            if not _fits(face_rows[:, column], "u1"):
                return None
            face_block[name] = face_rows[:, column]
    return vertex_block, face_rows[:, 1:4], face_block


def _whole(values: np.ndarray) -> bool:
    return bool(np.array_equal(values, np.floor(values)))


def _fits(values: np.ndarray, kind: str) -> bool:
    """Whether text values go into their declared type as written: numbers within a
    float's range (inf and nan too), only whole numbers in range into an integer
    (trimesh's cast would wrap them, or overflow to inf, with a warning)."""
    kind = np.dtype(kind)
    if len(values) == 0:
        return True
    if kind.kind == "f":
        with np.errstate(invalid="ignore"):
            beyond = np.abs(values) > np.finfo(kind).max
        return not (beyond & np.isfinite(values)).any()
    limits = np.iinfo(kind)
    return _whole(values) and values.min() >= limits.min and values.max() <= limits.max
