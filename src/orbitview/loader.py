"""Mesh files and trimesh objects -> GPU-ready numpy arrays. No GL here.

Everything trimesh reads becomes a `Model`: a list of `Primitive`s (triangles, points
or lines) in one scene-local frame. Each scene-graph transform is applied in float64,
then the whole scene is centred on its bounding-box centre before the cast to float32,
so a part modelled 1e7 units from the origin renders as crisply as one at the origin.
`Model.offset` keeps what was subtracted.
"""

from __future__ import annotations

import io
import json
import os
import re
import struct
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.errors import LoadError
from orbitview.normals import DEFAULT_CREASE_DEG, corner_normals, position_ids

TRIANGLES = "triangles"
POINTS = "points"
LINES = "lines"

#: The colour of a surface whose file gives none (sRGB, 0-255).
DEFAULT_COLOR = (196, 200, 210, 255)
WHITE = (255, 255, 255, 255)


@dataclass
class Primitive:
    """One draw call's worth of geometry; attributes are per vertex, None when absent."""

    mode: str
    positions: np.ndarray  # (n, 3) float32, scene-local
    indices: np.ndarray | None = None  # (m,) uint32
    normals: np.ndarray | None = None  # (n, 3) float32, unit
    colors: np.ndarray | None = None  # (n, 4) uint8, sRGB
    uvs: np.ndarray | None = None  # (n, 2) float32, OpenGL convention (v up)
    texture: np.ndarray | None = None  # (h, w, 4) uint8 sRGB, first row = bottom
    base_color: tuple[int, int, int, int] = DEFAULT_COLOR

    @property
    def element_count(self) -> int:
        """Triangles, points or line segments this primitive draws."""
        n = len(self.indices) if self.indices is not None else len(self.positions)
        return {TRIANGLES: n // 3, LINES: n // 2}.get(self.mode, n)


@dataclass
class Model:
    """A whole scene ready to upload: primitives plus where they sit."""

    primitives: list[Primitive]
    bounds: np.ndarray  # (2, 3) float64, scene-local
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))  # world centre
    name: str = "model"
    warnings: list[str] = field(default_factory=list)

    @property
    def radius(self) -> float:
        """Half the bounding-box diagonal: the bounding sphere the camera frames."""
        return float(np.linalg.norm(self.bounds[1] - self.bounds[0]) / 2.0)

    def count(self, mode: str) -> int:
        return sum(p.element_count for p in self.primitives if p.mode == mode)

    @property
    def triangle_count(self) -> int:
        return self.count(TRIANGLES)

    def summary(self) -> str:
        """`12,345 triangles` or `70,051 points`, for titles and logs."""
        parts = [f"{self.count(m):,} {label}" for m, label in
                 ((TRIANGLES, "triangles"), (POINTS, "points"), (LINES, "line segments"))
                 if self.count(m)]
        return ", ".join(parts) or "empty"


# --- reading files ------------------------------------------------------------------

#: Bytes read from the start of a file to sniff and check its header.
HEAD_BYTES = 65536


def supported_formats() -> list[str]:
    """File extensions trimesh can read here (without the dot)."""
    import trimesh

    return sorted(trimesh.available_formats())


def _extension(path: Path) -> str:
    name = path.name.lower()
    for double in ("tar.gz", "tar.bz2", "tar.xz"):
        if name.endswith("." + double):
            return double
    return path.suffix.lower().lstrip(".")


def _read_head(path: Path, n: int = HEAD_BYTES) -> bytes:
    """The first `n` bytes of a file, as a `LoadError` if it cannot be read."""
    try:
        with open(path, "rb") as handle:
            return handle.read(n)
    except PermissionError:
        raise LoadError("permission denied", path, "check the file's read permissions") from None
    except OSError as exc:
        raise LoadError(f"cannot be read: {exc.strerror or exc}", path,
                        "check the disk, the network share or the file itself") from None


def check_path(path: str | os.PathLike) -> Path:
    """Fail early, with a useful line, for paths that cannot be a mesh file."""
    p = Path(path)
    if not p.exists():
        raise LoadError("no such file", p, "check the path and the spelling")
    if p.is_dir():
        raise LoadError("is a directory, not a mesh file", p, "pass a file inside it")
    if not p.is_file():  # a FIFO or a device would block or never end
        raise LoadError("is not a regular file (a pipe, socket or device)", p,
                        "save the data to a file first")
    ext = _extension(p)
    formats = supported_formats()
    if ext not in formats:
        what = f"unknown file type '.{ext}'" if ext else "no file extension"
        raise LoadError(what, p, "supported: " + ", ".join(formats))
    if not os.access(p, os.R_OK):
        raise LoadError("permission denied", p, "check the file's read permissions")
    _read_head(p, 1)  # permissions as the kernel sees them, and files whose read fails
    if p.stat().st_size == 0:
        raise LoadError("the file is empty", p, "it may not have finished downloading")
    return p


def load(source: Any, crease_deg: float = DEFAULT_CREASE_DEG, name: str | None = None) -> Model:
    """A `Model` from a path, a trimesh object, or a (vertices, faces) pair."""
    if isinstance(source, (str, os.PathLike)):
        path = check_path(source)
        notes, repaired = check_header(path)
        model = from_trimesh(read_file(path, repaired), crease_deg, name or path.name, path)
        model.warnings[:0] = notes
        return model
    if isinstance(source, tuple) and len(source) == 2:
        import trimesh

        vertices, faces = (np.asarray(a) for a in source)
        source = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    return from_trimesh(source, crease_deg, name or type(source).__name__)


def read_file(path: Path, data: bytes | None = None) -> Any:
    """trimesh.load with every failure turned into a `LoadError` naming the file.

    `data`, when given, is read instead of the file (a repaired copy of it). Meshes are
    loaded unprocessed: `from_trimesh` drops and reports what is broken, where trimesh
    would drop it silently.
    """
    import trimesh

    ext = _extension(path)
    try:
        if data is not None:
            return trimesh.load(io.BytesIO(data), file_type=ext, process=False)
        return trimesh.load(str(path), process=False)
    except MemoryError:
        raise LoadError("too large to load into memory", path,
                        "try a smaller or decimated copy") from None
    except (ImportError, ModuleNotFoundError) as exc:
        raise LoadError(f"reading .{ext} needs the Python package '{exc.name}'", path,
                        f"pip install {exc.name}") from exc
    except RecursionError:
        raise LoadError(f"could not be read as .{ext}: it is nested too deeply", path,
                        "the file is corrupt") from None
    except Exception as exc:  # trimesh raises many kinds for corrupt input
        detail, hint = _explain(exc, ext)
        raise LoadError(f"could not be read as .{ext}: {detail}", path, hint) from exc


_OUT_OF_BOUNDS = re.compile(r"index (-?\d+) is out of bounds for axis \d+ with size (\d+)")
_RECORDS = "its numbers do not add up to whole records"
#: Raw numpy / Python messages from parsing corrupt text, and what they mean.
_PARSE_ERRORS = [
    (re.compile(r"could not convert string to float: (.{0,40})"),
     lambda m: f"expected a number, found {m.group(1)}"),
    (re.compile(r"invalid literal for int\(\) with base 10: (.{0,40})"),
     lambda m: f"expected a whole number, found {m.group(1)}"),
    (re.compile(r"cannot reshape array of size (\d+) into shape"),
     lambda m: f"{_RECORDS} ({int(m.group(1)):,} values)"),
    (re.compile(r"could not be read to its end due to unmatched data|setting an array "
                r"element with a sequence|inhomogeneous shape|not enough values to unpack"),
     lambda m: _RECORDS),
    (re.compile(r"PLY is unexpected length"),
     lambda m: "the data after the PLY header does not have the length it describes"),
]


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0][:160] if text else ""


def _explain(exc: Exception, ext: str) -> tuple[str, str]:
    """What went wrong in trimesh, in words, and what to try."""
    corrupt = f"the file may be truncated, corrupt or not really .{ext}"
    match = _OUT_OF_BOUNDS.search(str(exc)) if isinstance(exc, IndexError) else None
    if match:
        index, size = int(match.group(1)), int(match.group(2))
        what = "an entity refers to a point" if ext == "dxf" else "face indices point"
        return (f"{what} past the {size:,} vertices (index {index:,}, counting from 0)",
                "the file is corrupt or was cut short")
    if isinstance(exc, UnicodeDecodeError):
        return (f"not valid text: a byte that is not UTF-8 at offset {exc.start:,}", corrupt)
    if isinstance(exc, zipfile.BadZipFile):
        return f"not a valid zip archive ({_first_line(exc)})", corrupt
    if isinstance(exc, zlib.error):
        return f"a compressed part of it is corrupt ({_first_line(exc)})", corrupt
    if isinstance(exc, json.JSONDecodeError):
        return (f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}",
                corrupt)
    if isinstance(exc, KeyError):
        key = exc.args[0] if exc.args else "?"
        return f"an entry it needs is missing ({key!r})", corrupt
    if isinstance(exc, struct.error):
        return f"it ends in the middle of a record ({_first_line(exc)})", corrupt
    detail = _first_line(exc)
    for pattern, meaning in _PARSE_ERRORS:
        found = pattern.search(detail)
        if found:
            return meaning(found), corrupt
    if "XML" in detail or "xml" in type(exc).__module__:
        detail = re.sub(r"\s*\(<string>, line \d+\)", "", detail.split("Error: ")[-1])
        return f"not valid XML: {detail}", corrupt
    if not detail or len(detail.split()) < 2:
        detail = f"{type(exc).__name__}: {detail}" if detail else type(exc).__name__
    return detail, corrupt


# --- header checks: reject what cannot be right before trimesh reads (or allocates) ---

def check_header(path: Path) -> tuple[list[str], bytes | None]:
    """Check what the start of a file promises against its size, per format.

    Returns (warnings, repaired bytes or None); raises `LoadError` for files that are
    truncated, inconsistent or plainly another format. Reads at most the header (and,
    for glTF, the JSON), so a header claiming 10^12 vertices costs nothing.
    """
    ext = _extension(path)
    size = path.stat().st_size
    head = _read_head(path)
    if ext == "stl":
        from orbitview import stl

        return stl.check(path, size, head)
    checks = {"ply": _check_ply, "glb": _check_glb, "gltf": _check_gltf,
              "zip": _check_zip, "3mf": _check_zip, "obj": _check_text,
              "off": _check_off, "dxf": _check_dxf}
    check = checks.get(ext)
    return (check(path, size, head), None) if check else ([], None)


def _check_text(path: Path, size: int, head: bytes) -> list[str]:
    """OBJ and OFF are text: a NUL byte means binary data (or a wrong extension)."""
    if b"\0" in head:
        ext = _extension(path)
        raise LoadError(f"contains binary data, but .{ext} files are text", path,
                        f"the file is corrupt or not really .{ext}")
    return []


def _check_off(path: Path, size: int, head: bytes) -> list[str]:
    """OFF: an 'OFF' keyword, then 'VERTICES FACES EDGES', which must fit in the file."""
    _check_text(path, size, head)
    corrupt = "the file is corrupt or not really .off"
    text = head.decode("utf-8", "replace")
    tokens = " ".join(line.split("#")[0] for line in text.splitlines()).split()
    if not tokens or not tokens[0].upper().endswith("OFF"):
        start = tokens[0][:20] if tokens else ""
        raise LoadError(f"not an OFF file: it does not start with 'OFF' (but {start!r})",
                        path, corrupt)
    counts = tokens[1:3] if tokens[0].upper() in ("OFF", "COFF") else None
    if counts is None or len(counts) < 2:
        return []  # variants that trimesh judges itself
    if not all(c.isdigit() for c in counts):
        raise LoadError(f"bad OFF header: the counts {' '.join(counts)!r} should be whole "
                        "numbers: VERTICES FACES EDGES", path, corrupt)
    vertices, faces = (int(c) for c in counts)
    need = vertices * 6 + faces * 2  # '0 0 0\n' per vertex, at least '0\n' per face
    if need > size:
        raise LoadError(f"truncated OFF: header says {vertices:,} vertices and {faces:,} "
                        f"faces (at least {need:,} bytes) but the file has {size:,} bytes",
                        path, "it may not have finished downloading")
    return []


def _check_dxf(path: Path, size: int, head: bytes) -> list[str]:
    """ASCII DXF is pairs of lines, a numeric group code then a value."""
    if head.find(b"AutoCAD Binary DXF", 0, 40) != -1:
        raise LoadError("binary DXF is not supported", path, "save it as ASCII DXF")
    first = head.lstrip().split(b"\n", 1)[0].strip()
    if not first.isdigit():
        start = first[:20].decode("utf-8", "replace")
        raise LoadError(f"not a DXF file: it should start with a group code like '0', not "
                        f"{start!r}", path, "the file is corrupt or not really .dxf")
    return []


# PLY ---------------------------------------------------------------------------------

_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1,
    "short": 2, "ushort": 2, "int16": 2, "uint16": 2, "float16": 2,
    "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "int64": 8, "uint64": 8, "double": 8, "float64": 8,
}
_PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")


def _plural(name: str) -> str:
    return {"vertex": "vertices", "face": "faces", "edge": "edges"}.get(name, f"'{name}'s")


def _check_ply(path: Path, size: int, head: bytes) -> list[str]:
    """Parse a PLY header and check the data it describes can fit in the file."""
    def bad(what: str) -> LoadError:
        return LoadError(f"bad PLY header: {what}", path,
                         "the file is corrupt or not really .ply")

    end = head.find(b"end_header")
    if not head.startswith(b"ply"):
        raise LoadError("not a PLY file: it does not start with 'ply'", path,
                        "the file is corrupt or not really .ply")
    if end < 0:
        where = "in its first 64 KiB" if size > len(head) else "(the file may be truncated)"
        raise bad(f"no 'end_header' line {where}")
    newline = head.find(b"\n", end)
    data_start = size if newline < 0 else newline + 1
    try:
        lines = head[:end].decode("ascii").splitlines()
    except UnicodeDecodeError as exc:
        raise bad(f"a byte that is not ASCII at offset {exc.start:,}") from None
    fmt = None
    elements: list[list] = []  # [name, count, fixed bytes, list-count bytes, n properties]
    for number, line in enumerate(lines[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) < 2 or words[1] not in _PLY_FORMATS:
                raise bad(f"line {number}: unknown format {line.strip()!r} (expected "
                          + ", ".join(_PLY_FORMATS) + ")")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise bad(f"line {number}: {line.strip()!r} should be 'element NAME COUNT' "
                          "with a whole number")
            elements.append([words[1], int(words[2]), 0, 0, 0])
        elif words[0] == "property":
            if not elements:
                raise bad(f"line {number}: a property before any element")
            element = elements[-1]
            if len(words) == 5 and words[1] == "list":
                if words[2] not in _PLY_SIZES or words[3] not in _PLY_SIZES:
                    raise bad(f"line {number}: unknown type in {line.strip()!r}")
                element[3] += _PLY_SIZES[words[2]]
            elif len(words) == 3 and words[1] in _PLY_SIZES:
                element[2] += _PLY_SIZES[words[1]]
            else:
                raise bad(f"line {number}: {line.strip()!r} should be 'property TYPE NAME' "
                          "or 'property list COUNT_TYPE TYPE NAME' with known types")
            element[4] += 1
    if fmt is None:
        raise bad("no 'format' line")
    have = size - data_start
    if fmt == "ascii":  # every value takes at least a digit and a separator
        need = sum(count * props * 2 for _, count, _, _, props in elements) - 1
    else:
        need = sum(count * (fixed + counts) for _, count, fixed, counts, _ in elements)
    if need > have:
        says = " and ".join(f"{count:,} {_plural(name)}" for name, count, *_ in elements)
        kind = "ASCII" if fmt == "ascii" else "binary"
        raise LoadError(f"truncated {kind} PLY: header says {says} (at least {need:,} bytes) "
                        f"but the file has {have:,} bytes after the header", path,
                        "it may not have finished downloading")
    return []


# glTF and GLB -------------------------------------------------------------------------

_GLB_MAGIC, _GLB_JSON, _GLB_BIN = b"glTF", 0x4E4F534A, 0x004E4942


def _check_glb(path: Path, size: int, head: bytes) -> list[str]:
    """Check a GLB container's lengths, then its JSON like a .gltf's."""
    corrupt = "the file is corrupt or not really .glb"
    if len(head) < 20 or head[:4] != _GLB_MAGIC:
        if head.lstrip()[:1] == b"{":
            raise LoadError("is a JSON glTF, not a binary GLB", path, "rename it to .gltf")
        raise LoadError("not a GLB file: it does not start with 'glTF'", path, corrupt)
    version, length = struct.unpack_from("<II", head, 4)
    if version != 2:
        raise LoadError(f"GLB version {version}: only glTF 2.0 is supported", path,
                        "re-export it as glTF 2.0")
    if length > size:
        raise LoadError(f"truncated GLB: header says {length:,} bytes but the file has "
                        f"{size:,}", path, "it may not have finished downloading")
    chunks = []
    with open(path, "rb") as handle:
        offset = 12
        while offset + 8 <= length:
            handle.seek(offset)
            chunk_length, chunk_type = struct.unpack("<II", handle.read(8))
            if offset + 8 + chunk_length > length:
                raise LoadError(f"truncated GLB: a chunk of {chunk_length:,} bytes at offset "
                                f"{offset:,} runs past its end ({length:,} bytes)", path,
                                "it may not have finished downloading")
            chunks.append((chunk_type, offset + 8, chunk_length))
            offset += 8 + chunk_length
        if not chunks or chunks[0][0] != _GLB_JSON:
            raise LoadError("GLB without the JSON chunk that must come first", path, corrupt)
        handle.seek(chunks[0][1])
        text = handle.read(chunks[0][2])
    binary = [n for kind, _, n in chunks[1:] if kind == _GLB_BIN]
    return _check_gltf_json(path, text, binary[0] if binary else None)


def _check_gltf(path: Path, size: int, head: bytes) -> list[str]:
    if head[:4] == _GLB_MAGIC:
        raise LoadError("is a binary GLB, not a JSON glTF", path, "rename it to .glb")
    with open(path, "rb") as handle:
        return _check_gltf_json(path, handle.read(), None)


def _local_file(path: Path, uri: str) -> Path | None:
    """The file a relative glTF URI names, or None if there is none."""
    from urllib.parse import unquote

    for name in (uri, unquote(uri)):
        candidate = path.parent / name
        if candidate.is_file():
            return candidate
    return None


def _check_gltf_json(path: Path, text: bytes, glb_bin: int | None) -> list[str]:
    """glTF JSON: valid, version 2, buffers present and long enough, views inside them."""
    corrupt = f"the file is corrupt or not really .{_extension(path)}"
    try:
        tree = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise LoadError(f"not a glTF file: its JSON has a byte that is not UTF-8 at offset "
                        f"{exc.start:,}", path, corrupt) from None
    except json.JSONDecodeError as exc:
        raise LoadError(f"not a glTF file: invalid JSON ({exc.msg} at line {exc.lineno} "
                        f"column {exc.colno})", path, corrupt) from None
    except RecursionError:
        raise LoadError("not a glTF file: its JSON is nested too deeply", path,
                        corrupt) from None
    if not isinstance(tree, dict):
        raise LoadError("not a glTF file: its JSON is not an object", path, corrupt)
    asset = tree.get("asset")
    version = str(asset.get("version", "2.0")) if isinstance(asset, dict) else "2.0"
    if not version.split(".")[0].strip().isdigit() or int(version.split(".")[0]) < 2:
        raise LoadError(f"glTF version {version!r}: only glTF 2.0 is supported", path,
                        "re-export it as glTF 2.0")
    buffers = tree.get("buffers") or []
    views = tree.get("bufferViews") or []
    if not isinstance(buffers, list) or not isinstance(views, list):
        raise LoadError("not a glTF file: 'buffers' and 'bufferViews' must be lists", path,
                        corrupt)
    lengths = []
    for i, buffer in enumerate(buffers):
        length = buffer.get("byteLength") if isinstance(buffer, dict) else None
        if not isinstance(length, int) or isinstance(length, bool) or length < 0:
            raise LoadError(f"glTF buffer {i} has no valid byteLength", path, corrupt)
        lengths.append(length)
        uri = buffer.get("uri")
        if uri is None:
            if glb_bin is None:
                raise LoadError(f"glTF buffer {i} has no data: no 'uri' and no GLB binary "
                                "chunk", path, corrupt)
            if glb_bin < length:
                raise LoadError(f"truncated GLB: buffer {i} needs {length:,} bytes but the "
                                f"binary chunk has {glb_bin:,}", path,
                                "it may not have finished downloading")
        elif not isinstance(uri, str):
            raise LoadError(f"glTF buffer {i} has a 'uri' that is not text", path, corrupt)
        elif not uri.startswith("data:"):
            if "://" in uri:
                raise LoadError(f"glTF buffer {i} is on the network ({uri[:80]}), which "
                                "orbitview does not fetch", path,
                                "download it next to the file first")
            found = _local_file(path, uri)
            if found is None:
                raise LoadError(f"the buffer file '{uri}' it needs is missing", path,
                                f"put {uri} next to {path.name}, or use a .glb that "
                                "embeds it")
            if found.stat().st_size < length:
                raise LoadError(f"truncated buffer file '{uri}': {length:,} bytes are "
                                f"needed but it has {found.stat().st_size:,}", path,
                                "it may not have finished downloading")
    for i, view in enumerate(views):
        if not isinstance(view, dict):
            raise LoadError(f"glTF bufferView {i} is not an object", path, corrupt)
        index, start = view.get("buffer"), view.get("byteOffset", 0)
        length = view.get("byteLength")
        if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                   for v in (index, start, length)):
            raise LoadError(f"glTF bufferView {i} has no valid buffer, byteOffset or "
                            "byteLength", path, corrupt)
        if index >= len(lengths):
            raise LoadError(f"glTF bufferView {i} refers to buffer {index}, but there are "
                            f"{len(lengths)}", path, corrupt)
        if start + length > lengths[index]:
            raise LoadError(f"glTF bufferView {i} reaches past the end of buffer {index} "
                            f"({start + length:,} > {lengths[index]:,} bytes)", path, corrupt)
    warnings = []
    for image in tree.get("images") or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if isinstance(uri, str) and not uri.startswith("data:") and (
                "://" in uri or _local_file(path, uri) is None):
            warnings.append(f"texture image '{uri}' not found; drawn without it")
    return warnings


# zip and 3MF --------------------------------------------------------------------------

def _memory_bytes() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 36


def _check_zip(path: Path, size: int, head: bytes) -> list[str]:
    """A zip archive (3MF is one) must open, and must not unpack to more than memory."""
    ext = _extension(path)
    what = "a .3mf file is a zip archive, and " if ext == "3mf" else ""
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, ValueError, EOFError, OSError) as exc:
        raise LoadError(f"not a valid zip archive ({_first_line(exc) or type(exc).__name__})",
                        path, f"{what}it may be truncated, corrupt or not really .{ext}"
                        ) from None
    if not members:
        raise LoadError("the zip archive is empty", path, "it holds no files to show")
    unpacked = sum(m.file_size for m in members)
    limit = _memory_bytes() // 2
    if unpacked > limit:
        raise LoadError(f"unpacks to {unpacked:,} bytes, more than half this machine's "
                        f"memory ({limit * 2:,} bytes)", path,
                        "unpack it and open the mesh inside, or use a smaller copy")
    return []

# --- trimesh objects -> primitives ----------------------------------------------------

def _geometries(obj: Any) -> list[tuple[np.ndarray, Any]]:
    """(world transform, geometry) for every instance in a scene or a lone geometry."""
    import trimesh

    if isinstance(obj, trimesh.Scene):
        out = []
        for node in obj.graph.nodes_geometry:
            transform, geom_name = obj.graph[node]
            geom = obj.geometry.get(geom_name)
            if geom is not None:
                out.append((np.asarray(transform, dtype=np.float64), geom))
        return out
    return [(np.eye(4), obj)]


def _xyz(vertices: Any) -> np.ndarray:
    """Vertices as (n, 3) float64; a `LoadError` (named by the caller) if they are not."""
    array = np.asarray(vertices, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 3:
        width = array.shape[1] if array.ndim == 2 else "?"
        raise LoadError(f"its vertices have {width} coordinates each, not 3",
                        hint="the file is corrupt")
    return array


def _transform(points: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if np.allclose(matrix, np.eye(4)):
        return points
    return points @ matrix[:3, :3].T + matrix[:3, 3]


_NO_GEOMETRY_HINTS = {
    "obj": "an OBJ file needs 'v' and 'f' lines; is it really .obj?",
    "stl": "an ASCII STL needs 'facet' blocks; is it really .stl?",
    "zip": "the archive holds no mesh file orbitview reads",
}


def from_trimesh(obj: Any, crease_deg: float = DEFAULT_CREASE_DEG, name: str = "model",
                 path: Path | None = None) -> Model:
    """Turn anything trimesh returns into a centred `Model`; raise `LoadError` if empty.

    Geometry that cannot be converted (a corrupt file can give trimesh objects with odd
    shapes) is a `LoadError` naming the file, never another exception.
    """
    where = path if path is not None else name
    try:
        return _from_trimesh(obj, crease_deg, name, path, where)
    except LoadError as error:
        if error.path is None:
            error.path = str(where)
        raise
    except MemoryError:
        raise LoadError("too large to convert in memory", where,
                        "try a smaller or decimated copy") from None
    except Exception as exc:
        detail = _first_line(exc) or type(exc).__name__
        raise LoadError(f"its geometry could not be converted ({type(exc).__name__}: "
                        f"{detail})", where, "the file is corrupt; --debug shows the details"
                        ) from exc


def _from_trimesh(obj: Any, crease_deg: float, name: str, path: Path | None,
                  where: Any) -> Model:
    import trimesh

    if isinstance(obj, trimesh.path.path.Path2D) and not isinstance(obj, trimesh.Scene):
        obj = obj.to_3D()
    parts = []
    warnings: list[str] = []
    for matrix, geom in _geometries(obj):
        if not np.isfinite(matrix).all():
            warnings.append("a part with a NaN or infinite transform skipped")
            continue
        part = _raw_part(geom, matrix, warnings)
        if part is not None:
            parts.append(part)
    finite = [p["positions"] for p in parts if len(p["positions"])]
    if not finite and any("non-finite" in w for w in warnings):
        raise LoadError("all vertices are NaN or infinite", where, "the file is corrupt")
    if not finite:
        ext = _extension(path) if path is not None else ""
        raise LoadError("contains no geometry to draw", where, _NO_GEOMETRY_HINTS.get(
            ext, "the file is empty or holds only materials, cameras or metadata"))
    lo = np.min([p.min(axis=0) for p in finite], axis=0)
    hi = np.max([p.max(axis=0) for p in finite], axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        extent = hi - lo
    if not np.isfinite(extent).all() or extent.max() > 1e37:
        raise LoadError(f"the geometry spans {float(extent.max()):.3g} units, more than "
                        "32-bit floats can draw", where, "check the file's units")
    if np.all(extent <= np.maximum(np.abs(lo), np.abs(hi)) * 1e-12):
        raise LoadError("all geometry is at a single point, there is nothing to frame", where,
                        "check the file's units and contents")
    offset = lo / 2.0 + hi / 2.0
    primitives = [_primitive(part, offset, crease_deg) for part in parts]
    bounds = np.array([lo - offset, hi - offset])
    return Model([p for p in primitives if p is not None], bounds, offset, name, warnings)


def _raw_part(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    """World-space float64 arrays of one geometry, with non-finite parts dropped."""
    import trimesh

    if isinstance(geom, trimesh.Trimesh):
        return _raw_triangles(geom, matrix, warnings)
    if isinstance(geom, trimesh.PointCloud):
        positions = _transform(_xyz(geom.vertices), matrix)
        good = np.isfinite(positions).all(axis=1)
        colors = _point_colors(geom, len(positions))
        if not good.all():
            warnings.append(f"{int((~good).sum())} points with non-finite coordinates skipped")
            positions = positions[good]
            colors = None if colors is None else colors[good]
        return {"mode": POINTS, "positions": positions, "colors": colors}
    if isinstance(geom, trimesh.path.path.Path):
        return _raw_lines(geom, matrix, warnings)
    return None


def _rgba_array(colors: Any, n: int) -> np.ndarray | None:
    """(n, 4) uint8 colours from what trimesh gives, or None if they do not fit."""
    if colors is None:
        return None
    colors = np.asarray(colors)
    if colors.ndim != 2 or len(colors) != n or colors.shape[1] not in (3, 4):
        return None
    if colors.dtype.kind == "f":
        colors = np.nan_to_num(colors, nan=1.0)
        colors = colors * 255.0 if colors.max(initial=0.0) <= 1.0 else colors
    colors = np.clip(colors, 0, 255).astype(np.uint8)
    if colors.shape[1] == 3:
        colors = np.column_stack([colors, np.full(n, 255, dtype=np.uint8)])
    return np.ascontiguousarray(colors)


def _rgba(color: Any, default: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    """One sRGB 0-255 colour, or `default` if `color` is not one."""
    try:
        array = _rgba_array(np.reshape(np.asarray(color), (1, -1)), 1)
    except (TypeError, ValueError):
        return default
    return default if array is None else tuple(int(c) for c in array[0])  # type: ignore


def _point_colors(geom: Any, n: int) -> np.ndarray | None:
    return _rgba_array(getattr(geom, "colors", None), n)


def _raw_lines(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    segments = []
    for polyline in geom.discrete:
        pts = np.asarray(polyline, dtype=np.float64).reshape(len(polyline), -1)
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        if len(pts) >= 2:
            segments.append(np.stack([pts[:-1], pts[1:]], axis=1).reshape(-1, 3))
    if not segments:
        return None
    positions = _transform(np.concatenate(segments), matrix)
    good = np.isfinite(positions).reshape(-1, 2, 3).all(axis=(1, 2))
    if not good.all():
        warnings.append(f"{int((~good).sum())} line segments with non-finite coordinates "
                        "skipped")
    positions = positions.reshape(-1, 2, 3)[good].reshape(-1, 3)
    return {"mode": LINES, "positions": positions}


def _raw_triangles(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    vertices = _transform(_xyz(geom.vertices), matrix)
    faces = np.asarray(geom.faces, dtype=np.int64).reshape(-1, 3)
    visual = _visual(geom, len(vertices), len(faces), warnings)
    in_range = ((faces >= 0) & (faces < len(vertices))).all(axis=1)
    if not in_range.all():
        warnings.append(f"{int((~in_range).sum())} faces with out-of-range vertex indices "
                        "skipped")
    finite_vertex = np.isfinite(vertices).all(axis=1)
    good = in_range.copy()
    good[in_range] = finite_vertex[faces[in_range]].all(axis=1)
    if (in_range & ~good).any():
        warnings.append(f"{int((in_range & ~good).sum())} faces with non-finite vertices "
                        "skipped")
    if not good.all():
        faces = faces[good]
        if visual.get("face_colors") is not None:
            visual["face_colors"] = visual["face_colors"][good]
    if np.linalg.det(matrix[:3, :3]) < 0:
        faces = faces[:, ::-1]  # a mirroring transform flips the winding
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    if not used.any():
        return None
    return {"mode": TRIANGLES, "positions": vertices[used], "vertices": vertices,
            "faces": faces, **visual}


def _visual(geom: Any, n_vertices: int, n_faces: int, warnings: list[str]) -> dict:
    """Colours, UVs and texture of a mesh; the default colour, with a warning, if broken."""
    try:
        return _read_visual(geom, n_vertices, n_faces)
    except Exception as exc:
        detail = _first_line(exc) or type(exc).__name__
        warnings.append(f"colours or texture could not be read ({detail[:80]}); drawn in the "
                        "default colour")
        return {"base_color": DEFAULT_COLOR}


def _read_visual(geom: Any, n_vertices: int, n_faces: int) -> dict:
    """Colours, UVs and texture of a mesh, in the shapes the renderer wants."""
    visual = geom.visual
    kind = getattr(visual, "kind", None)
    out: dict = {"base_color": DEFAULT_COLOR}
    if kind == "vertex":
        colors = _rgba_array(visual.vertex_colors, n_vertices)
        if colors is not None:
            out["vertex_colors"] = colors
    elif kind == "face":
        colors = _rgba_array(visual.face_colors, n_faces)
        if colors is not None:
            out["face_colors"] = colors
    elif kind == "texture":
        material = visual.material
        image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        factor = getattr(material, "baseColorFactor", None)
        uv = getattr(visual, "uv", None)
        uv = None if uv is None else np.asarray(uv, dtype=np.float64)
        if (image is not None and uv is not None and uv.shape == (n_vertices, 2)
                and hasattr(image, "convert")):
            out["uvs"] = np.nan_to_num(uv, nan=0.0, posinf=0.0, neginf=0.0)
            texture = np.asarray(image.convert("RGBA"))
            if texture.ndim != 3 or 0 in texture.shape:
                raise ValueError(f"texture image of shape {texture.shape}")
            out["texture"] = np.ascontiguousarray(np.flipud(texture))
            out["base_color"] = WHITE if factor is None else _rgba(factor, WHITE)
        else:
            out["base_color"] = _rgba(getattr(material, "main_color", DEFAULT_COLOR),
                                      DEFAULT_COLOR)
    return out


def _primitive(part: dict, offset: np.ndarray, crease_deg: float) -> Primitive | None:
    if part["mode"] != TRIANGLES:
        positions = (part["positions"] - offset).astype(np.float32)
        colors = part.get("colors")
        return Primitive(part["mode"], positions, colors=colors,
                         base_color=DEFAULT_COLOR if colors is None else WHITE)
    vertices = part["vertices"] - offset
    faces = part["faces"]
    ids = position_ids(vertices)
    normals = corner_normals(vertices, faces, crease_deg, ids)
    corner_vertex = faces.ravel()
    # Vertices without attributes of their own are shared by position: this welds the
    # triangle soup of STL files. With UVs or colours, seams must stay split.
    has_own_attributes = part.get("uvs") is not None or part.get("vertex_colors") is not None
    weld = corner_vertex if has_own_attributes else ids[corner_vertex]
    columns = [weld.astype(np.uint32)[:, None], normals.view(np.uint32)]
    face_colors = part.get("face_colors")
    if face_colors is not None:
        packed = np.repeat(face_colors.view(np.uint32).reshape(-1), 3)
        columns.append(packed[:, None])
    key = np.ascontiguousarray(np.hstack(columns))
    rows = key.view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    source = corner_vertex[first]
    colors = None
    if part.get("vertex_colors") is not None:
        colors = part["vertex_colors"][source]
    elif face_colors is not None:
        colors = np.repeat(face_colors, 3, axis=0)[first]
    uvs = part.get("uvs")
    return Primitive(
        TRIANGLES,
        positions=vertices[source].astype(np.float32),
        indices=inverse.ravel().astype(np.uint32),
        normals=normals[first],
        colors=colors,
        uvs=None if uvs is None else uvs[source].astype(np.float32),
        texture=part.get("texture"),
        base_color=part["base_color"] if colors is None else WHITE,
    )
