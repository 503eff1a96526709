"""A fast path for the plainest OBJ files: `v x y z`, `vn x y z` and `f a b c` lines (comments,
object, group and smoothing lines allowed), as scanners and mesh tools write big meshes;
faces may name each corner's normal as `a//a` (MeshLab's per-vertex normals, as in the
bundled model), and vertices may carry colours, `v x y z r g b` (as MeshLab writes them).

numpy parses the numbers in two C calls, without importing trimesh (0.7 s on a small
file): the vertices as floats, the face indices as integers (three times faster than as
floats). The file's normals are skipped: orbitview computes its own (crease normals).
Anything else (UVs, normals indexed apart from their vertices, materials, polygons,
relative indices, vertex lines of other lengths) returns None, and the file goes through
trimesh as usual, so the fast path never reads a file differently.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from orbitview.errors import LoadError
from orbitview.io.probe import Probe, probed
from orbitview.io.textnumbers import (
    byte_offsets,
    newline_offsets,
    numbers_per_line,
    parse_numbers,
)
from orbitview.mesh.vectors import index_type

#: Comment, object, group and smoothing lines, each found by the newline before it: a
#: literal first character lets the regex engine jump from line to line (much faster).
_SKIPPED_LINE = rb"(?:#|[ogs](?=[ \t\r\n]))[^\n]*"
_SKIPPED_LINES = re.compile(rb"\n" + _SKIPPED_LINE)
#: The same kind of line as the file's first (no newline before it).
_SKIPPED_FIRST_LINE = re.compile(_SKIPPED_LINE)
_NUMBER_BYTES = b"0123456789.-+eE \t\r\n"
_SPACE = ord(" ")
_KEYWORDS = b"vf"  # and the n of vn, and the slashes of a//a, where the file has them
#: Bytes of the text looked at in one numpy pass: small temporaries.
_TEXT_CHUNK = 1 << 20


def read_simple(source: Probe | Path) -> list[np.ndarray | None] | None:
    """[vertices (n, 3) float64, faces (m, 3) int32 (int64 past 2**31 vertices), RGBA
    uint8 vertex colours or None] of a plain triangle OBJ, else None: a list, which the
    loader empties as it goes. The text is read into one buffer and edited there (a big
    file's text is bigger than its arrays: a copy of it would be the peak)."""
    text = _read_text(probed(source))
    if b"mtl" in text:
        return None
    _blank(text, _skipped_lines(text))
    others = text.translate(None, _NUMBER_BYTES + _KEYWORDS)  # a plain file: nothing left
    if others.translate(None, b"n/"):
        return None  # other keywords (vt, l, p, ...) or other characters
    n_normals = others.count(b"n")
    slashes = len(others) - n_normals
    del others
    if n_normals and text.count(b"vn") != n_normals:
        return None  # an n that does not start a vn line
    n_faces, n_vertices = text.count(b"f"), text.count(b"v") - n_normals
    first_face = text.find(b"f")
    if n_vertices == 0 or n_faces == 0 or text.rfind(b"v") > first_face:
        return None  # the fast path needs every vertex and normal before the first face
    if slashes and not _all_normal_corners(text, slashes, first_face, n_faces):
        return None  # a/t, a/t/n (UVs), or corners with and without a normal
    normal_lines = _normal_lines(text, first_face) if n_normals else None
    _to_spaces(text, _KEYWORDS + (b"n" if n_normals else b"") + (b"/" if slashes else b""))
    view = memoryview(text)  # np.fromstring reads bytes only: each block copied once
    vertex_text, face_text = bytes(view[:first_face]), bytes(view[first_face:])
    view.release()
    del text
    try:
        vertices = parse_numbers(vertex_text, np.float64)
        colors = None
        if len(vertices) == 6 * n_vertices + 3 * n_normals and n_vertices:  # x y z r g b?
            coloured = _coloured_vertices(vertex_text, vertices, normal_lines, n_vertices)
            if coloured is None:
                return None
            vertices, colors = coloured
        del vertex_text
        indices = parse_numbers(face_text, np.int64)  # 3x faster than as floats; 1.5 fails
    except (ValueError, DeprecationWarning):
        return None  # a stray sign or dot: trimesh reads (or explains) the file
    del face_text
    if colors is None and len(vertices) != 3 * (n_vertices + n_normals):
        return None  # a vertex line of other length
    if len(indices) != 3 * n_faces * (2 if slashes else 1):
        return None  # a face that is not a triangle
    if normal_lines is not None and colors is None:
        vertices = vertices.reshape(-1, 3)[~normal_lines].ravel()
    if slashes:
        corners = indices.reshape(-1, 2)
        if not np.array_equal(corners[:, 0], corners[:, 1]):
            return None  # normals indexed apart: trimesh splits such vertices
        indices = corners[:, 0]
    if indices.min() < 1 or indices.max() > n_vertices:
        return None  # relative or out-of-range indices: trimesh resolves or reports them
    faces = indices.astype(index_type(n_vertices)).reshape(-1, 3)
    faces -= 1
    return [vertices.reshape(-1, 3), faces, colors]


def _coloured_vertices(
    text: bytes, numbers: np.ndarray, normal_lines: np.ndarray | None, n_vertices: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """(positions, RGBA colours) where every vertex line holds six numbers, x y z r g b
    (as MeshLab writes colours), and every normal line three; else None. The colours are
    turned into bytes as trimesh does: non-finite ones are 0, the rest clipped to 0..1,
    times 255, rounded."""
    chars = np.frombuffer(text, np.uint8)
    newlines = newline_offsets(chars)
    counts = numbers_per_line(chars, newlines, len(newlines) + 1)
    counts = counts[counts > 0]  # the vertex and normal lines, in order
    is_normal = np.zeros(n_vertices, bool) if normal_lines is None else normal_lines
    if len(counts) != len(is_normal) or not (counts == np.where(is_normal, 3, 6)).all():
        return None  # a mix trimesh would read its own way (it looks at the first line)
    rows = numbers if normal_lines is None else numbers[np.repeat(~is_normal, counts)]
    rows = rows.reshape(-1, 6)
    values = np.nan_to_num(rows[:, 3:], nan=0.0, posinf=0.0, neginf=0.0)  # a copy
    values *= 255.0
    np.clip(values, 0.0, 255.0, out=values)
    colors = np.full((n_vertices, 4), 255, dtype=np.uint8)
    colors[:, :3] = np.round(values, out=values)
    return rows[:, :3].ravel(), colors


def _all_normal_corners(text: bytearray, slashes: int, first_face: int, n_faces: int) -> bool:
    """Whether the slashes are those of faces whose every corner is `a//n` (two of them
    per corner, none before the faces); the parse then checks that n is a."""
    return (
        slashes == 6 * n_faces and text.count(b"//") == 3 * n_faces and text.find(b"/") > first_face
    )


def _normal_lines(text: bytearray, first_face: int) -> np.ndarray:
    """Which of the lines before the first face (all v or vn lines by then) are vn lines,
    in order, found a chunk at a time (no temporaries of the text's size)."""
    chars = np.frombuffer(text, dtype=np.uint8)
    after = byte_offsets(chars[:first_face], _KEYWORDS[0]) + 1  # never past the faces
    return chars[after] == ord("n")


def _read_text(facts: Probe) -> bytearray:
    """The whole file in one buffer that can be edited in place."""
    with open(facts.path, "rb") as handle:
        text = bytearray(facts.size)
        view, filled = memoryview(text), 0
        while filled < len(text):
            count = handle.readinto(view[filled:])
            if not count:
                break
            filled += count
        view.release()
    if filled < len(text):  # the file shrank while read: no part of it is drawn
        raise LoadError("cut short while it was read", facts.path, "try again once it is complete")
    return text


def _skipped_lines(text: bytearray) -> list[tuple[int, int]]:
    """(start, end) of each comment, object, group and smoothing line."""
    first = _SKIPPED_FIRST_LINE.match(text)
    lines = [first.span()] if first else []
    return lines + [line.span() for line in _SKIPPED_LINES.finditer(text)]


def _blank(text: bytearray, spans: list[tuple[int, int]]) -> None:
    """Spaces over each span, in place: a blank line parses as nothing."""
    chars = np.frombuffer(text, dtype=np.uint8)
    for start, end in spans:
        chars[start:end] = _SPACE


def _to_spaces(text: bytearray, letters: bytes) -> None:
    """Every one of `letters` (the text holds nothing else but numbers) becomes a space, in
    place, a chunk at a time."""
    chars = np.frombuffer(text, dtype=np.uint8)
    for start in range(0, len(chars), _TEXT_CHUNK):
        part = chars[start : start + _TEXT_CHUNK]
        where = part == letters[0]
        for letter in letters[1:]:
            where |= part == letter
        np.copyto(part, _SPACE, where=where)
