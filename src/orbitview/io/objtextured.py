"""A fast path for the commonest textured OBJ files: `v x y z`, `vt u v`, optional `vn` lines
and triangles `f a/b` or `f a/b/c`, one `mtllib` whose one material (`newmtl`) is used by all
faces (one `usemtl`), with a `map_Kd` texture and/or a `Kd` colour.

Python and numpy read the text, and Pillow the texture, without importing trimesh (a second
on a small file). The reader copies trimesh's OBJ loader with orbitview's options (no
processing, faces and vertices reordered as trimesh does) step by step, so that the model
drawn is the same to the bit: each distinct (vertex, UV, normal) corner becomes a vertex,
found and ordered as trimesh's `unmerge_faces` finds and orders them (its row hashes, its
`np.unique` and its unstable sort, repeated here); UVs are kept as written (OBJ's origin
is trimesh's); the colour is `Kd` rounded as `to_rgba` rounds it (trimesh ignores `Ka`, `d`
and `Tr` for it); a missing MTL or texture gives trimesh's look and orbitview's warning.
Anything else returns None and the file goes through trimesh as usual: several materials,
polygons, negative indices, corners without a UV, points and lines, vertex colours, texture
options, CR line ends or continuations, names that escape the folder or are not regular
files, images Pillow cannot decode, anything that warns, and every malformed value: the
reader returns None for those rather than guess, and never raises.
"""

from __future__ import annotations

import io
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orbitview.mesh.model import WHITE, Appearance

#: trimesh's colour for a material without `Kd`, and its 2x2 image for a missing MTL.
TRIMESH_DEFAULT_COLOR = (102, 102, 102, 255)
TRIMESH_EMPTY_IMAGE_COLOR = (100, 100, 100, 255)
#: Keywords of the lines read; comments, smoothing, object and group lines are skipped
#: (trimesh does not split on objects or groups with orbitview's options).
_SKIPPED = ("#", "s ", "o ", "g ")
_FACE_LINE = {
    2: re.compile(r"(?:f +\d+/\d+ +\d+/\d+ +\d+/\d+[ \t]*\n)*"),
    3: re.compile(r"(?:f +\d+/\d+/\d+ +\d+/\d+/\d+ +\d+/\d+/\d+[ \t]*\n)*"),
}
#: MTL keys that would collide with `SimpleMaterial`'s own arguments.
_RESERVED_KEYS = frozenset({"image", "diffuse", "ambient", "specular", "glossiness", "name"})


class _Refused(Exception):
    """The file is outside what this reader matches trimesh on."""


@dataclass
class TexturedObj:
    """The one mesh of a textured OBJ, as trimesh's OBJ loader gives it."""

    vertices: np.ndarray  # (n, 3) float64
    faces: np.ndarray  # (m, 3) int64
    look: Appearance
    notes: list[str] = field(default_factory=list)  # the material files not found


def read_textured(path: Path) -> TexturedObj | None:
    """The mesh of a common textured OBJ file, as trimesh would give it, else None."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = _read(Path(path))
        return None if caught else mesh
    except Exception:  # _Refused, or anything a malformed file makes numpy or Pillow raise
        return None


def _read(path: Path) -> TexturedObj:
    text = path.read_bytes().decode("utf-8").strip().replace("\r\n", "\n")
    if "\r" in text or "\\" in text:
        raise _Refused("CR line ends or continuations")
    lines = text.split("\n")
    rows = {key: [line for line in lines if line.startswith(key)] for key in ("v ", "vt ", "vn ")}
    faces_text = [line for line in lines if line.startswith("f")]
    libraries = [line for line in lines if line.startswith("mtllib")]
    uses = [line for line in lines if line.startswith("usemtl")]
    skipped = sum(1 for line in lines if not line.strip() or line.startswith(_SKIPPED))
    read = sum(map(len, rows.values())) + len(faces_text) + len(libraries) + len(uses)
    if read + skipped != len(lines) or len(libraries) != 1 or len(uses) != 1:
        raise _Refused("other lines, or not one mtllib and one usemtl")
    if text.count("mtllib") != 1 or text.count("usemtl") != 1:
        raise _Refused("mtllib or usemtl elsewhere (trimesh finds them anywhere)")
    if any("#" in line for line in lines if not line.startswith("#")):
        raise _Refused("a comment after data")
    if not uses[0].startswith("usemtl ") or lines.index(uses[0]) > lines.index(faces_text[0]):
        raise _Refused("a usemtl after the first face")
    v = _numbers(rows["v "], 2, (3,))
    vt = _numbers(rows["vt "], 3, (2, 3))[:, :2]
    vn = _numbers(rows["vn "], 3, (3,)) if rows["vn "] else None
    corners = _corners(faces_text, len(v), len(vt), 0 if vn is None else len(vn))
    faces, mask_v, mask_vt = _unmerged(corners)
    folder = Path(os.path.abspath(path)).parent.resolve()
    look, notes = _look(folder, libraries[0][6:].strip(), uses[0][6:].strip(), vt[mask_vt])
    return TexturedObj(v[mask_v].copy(), faces, look, notes)


# --- the OBJ text ------------------------------------------------------------------------
def _numbers(rows: list[str], prefix: int, widths: tuple[int, ...]) -> np.ndarray:
    """(n, width) float64 of `v`/`vt`/`vn` lines, parsed as trimesh parses them (its width
    taken from the first line)."""
    if not rows:
        raise _Refused("no such lines")
    width = len(rows[0].split()) - 1
    if width not in widths:
        raise _Refused("lines of another width")
    values = np.fromstring(" ".join(row[prefix:] for row in rows), sep=" ", dtype=np.float64)
    if len(values) != width * len(rows):
        raise _Refused("lines of another length")
    return values.reshape(-1, width)


def _corners(faces_text: list[str], n_v: int, n_vt: int, n_vn: int) -> np.ndarray:
    """(m * 3, 2 or 3) int64, 0-based (vertex, UV[, normal]) of each corner, every index
    checked to be in range."""
    per_corner = faces_text[0].split()[1].count("/") + 1 if len(faces_text[0].split()) > 1 else 0
    if per_corner not in (2, 3) or (per_corner == 3) != (n_vn > 0):
        raise _Refused("corners without a UV, or normals named apart from their lines")
    block = "\n".join(faces_text) + "\n"
    if not _FACE_LINE[per_corner].fullmatch(block):
        raise _Refused("not triangles of whole indices of one form")
    indices = np.fromstring(block.replace("f", " ").replace("/", " "), sep=" ", dtype=np.int64)
    corners = indices.reshape(-1, per_corner)
    if len(corners) != 3 * len(faces_text) or corners.min() < 1:
        raise _Refused("an index of 0")
    if (corners.max(axis=0) > np.array([n_v, n_vt, n_vn][:per_corner])).any():
        raise _Refused("an index past its lines")
    return corners - 1


def _unmerged(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(faces, vertex index, UV index) of each distinct corner, as trimesh's
    `unmerge_faces` finds them (unique rows of its hashes) and orders them (an unstable
    sort by vertex index: the same sort on the same array, so the same order)."""
    rows = _hashable_rows(corners)
    unique, inverse = np.unique(rows, return_index=True, return_inverse=True)[1:]
    pairs = corners[unique]
    order = pairs[:, 0].argsort()
    pairs = pairs[order]
    remap = np.zeros(len(order), dtype=np.int64)
    remap[order] = np.arange(len(order))
    faces = remap[inverse].reshape((-1, 3))
    return faces, pairs[:, 0], pairs[:, 1]


def _hashable_rows(data: np.ndarray) -> np.ndarray:
    """trimesh.grouping.hashable_rows of (n, 2 or 3) int64: each row packed into one
    uint64 where it fits, else viewed as one opaque item."""
    precision = int(np.floor(64 / data.shape[1]))
    threshold = (2 ** (precision - 1)) - 1
    if data.max() < threshold and data.min() > -threshold:
        hashable = np.zeros(len(data), dtype=np.uint64)
        bitbang = (data.T + (threshold + 1)).astype(np.uint64)
        for offset, column in enumerate(bitbang):
            np.bitwise_xor(hashable, column << (offset * precision), out=hashable)
        return hashable
    dtype = np.dtype((np.void, data.dtype.itemsize * data.shape[1]))
    return np.ascontiguousarray(data).view(dtype).reshape(-1)


# --- the material and its texture ---------------------------------------------------------
def _look(folder: Path, library: str, used: str, uv: np.ndarray) -> tuple[Appearance, list[str]]:
    """The appearance orbitview's trimesh path gives the mesh (scene._read_visual), and the
    warnings about material files not found."""
    data = _sidecar(folder, library)
    if data is None:  # trimesh gives a 2x2 grey image
        texture = np.full((2, 2, 4), TRIMESH_EMPTY_IMAGE_COLOR, dtype=np.uint8)
        return _textured(uv, texture), [_not_found(library)]
    name, diffuse, image_name = _material(data.decode("utf-8"))
    if name != used:
        raise _Refused("usemtl names another material")
    notes = []
    if image_name is not None:
        image_data = _sidecar(folder, image_name)
        if image_data is None:
            notes.append(_not_found(image_name))
        else:
            from PIL import Image

            texture = np.asarray(Image.open(io.BytesIO(image_data)).convert("RGBA"))
            if texture.ndim != 3 or 0 in texture.shape:
                raise _Refused("an empty texture")
            return _textured(uv, texture), notes
    return Appearance(base_color=diffuse), notes


def _textured(uv: np.ndarray, texture: np.ndarray) -> Appearance:
    return Appearance(
        base_color=WHITE,
        uvs=np.nan_to_num(uv, nan=0.0, posinf=0.0, neginf=0.0),
        texture=np.ascontiguousarray(np.flipud(texture)),
    )


def _not_found(name: str) -> str:
    """orbitview's warning (files.Sidecars) for a material file trimesh did not find."""
    return f"material or texture file '{name}' not found; drawn without it"


def _material(mtl: str) -> tuple[str, tuple[int, int, int, int], str | None]:
    """(name, Kd as trimesh rounds it, map_Kd file name or None) of an MTL of one material,
    read as trimesh's `parse_mtl` reads it."""
    if mtl.startswith("\ufeff"):
        raise _Refused("a byte order mark")
    name, diffuse, image = None, TRIMESH_DEFAULT_COLOR, None
    for line in str.splitlines(mtl.strip()):
        split = line.strip().split()
        if len(split) <= 1:
            continue
        key = split[0].lower()
        if key == "newmtl":
            if name is not None:
                raise _Refused("several materials")
            name = " ".join(split[1:])
        elif name is None and not key.startswith("#"):
            raise _Refused("a material line before newmtl")
        elif key == "map_kd":
            if image is not None:
                raise _Refused("several textures")
            image = line[line.lower().index("map_kd") + 6 :].strip()
            if image.startswith("-"):
                raise _Refused("texture options")
        elif key in ("kd", "ka", "ks"):
            color = _color([float(x) for x in split[1:]])
            diffuse = color if key == "kd" else diffuse
        elif key == "ns" and len(split) != 2:
            raise _Refused("an odd Ns")
        elif key == "ns":
            float(split[1])
        elif key in _RESERVED_KEYS:
            raise _Refused("a key trimesh would take as an argument")
    if name is None:
        raise _Refused("no material")
    return name, diffuse, image


def _color(values: list[float]) -> tuple[int, int, int, int]:
    """An RGB(A) colour as `to_rgba` makes it, (4,) uint8."""
    if len(values) not in (3, 4):
        raise _Refused("a colour of another length")
    array = np.array(values, dtype=np.float64)
    array[~np.isfinite(array)] = 0.0
    array = np.clip(array * 255, 0.0, 255).round()
    if array.shape == (3,):
        array = np.append(array, 255)
    return tuple(int(c) for c in array.astype(np.uint8))  # type: ignore[return-value]


def _sidecar(folder: Path, name: str) -> bytes | None:
    """A named file's bytes as orbitview's resolver (files.py) finds them, None where none
    of its candidates exists (trimesh goes on without it, orbitview warns); names that
    escape the folder or are not regular files are refused."""
    if not name:
        raise _Refused("no name")
    found = None
    for candidate in (name.strip(), name.strip().lstrip("/"), os.path.split(name)[-1]):
        where = (folder / candidate.strip()).resolve()
        if not where.is_relative_to(folder):
            raise _Refused("a name outside the folder")
        if where.exists() and not where.is_file():
            raise _Refused("not a regular file")
        if found is None and where.exists():
            found = where
    if found is None:
        return None
    return found.read_bytes()
