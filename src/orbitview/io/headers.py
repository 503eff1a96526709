"""Header checks: reject what cannot be right before trimesh reads (or allocates) it.

Each format's check compares what the start of the file promises (counts, lengths,
buffers) with the file's real size, so a header claiming 10^12 vertices fails at once
with a clear message instead of a memory error or a hang.
"""

from __future__ import annotations

import codecs
import json
import os
import re
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

from orbitview.errors import LoadError, counted
from orbitview.io.paths import extension, first_line, read_head

#: How a warning that a text file looks cut short begins (the loader looks for it).
TRUNCATED = "looks truncated"
CHUNK_BYTES = 1 << 24
_WORD = re.compile(rb"[^\s#]+")

#: Signatures at the start of a file: (bytes, what the file is, its usual extensions).
_SIGNATURES = (
    (b"glTF", "a binary glTF file", ("glb",)),
    (b"ply\n", "a PLY file", ("ply",)),
    (b"ply\r\n", "a PLY file", ("ply",)),
    (b"PK\x03\x04", "a zip archive", ("zip", "3mf", "zae", "3dxml")),
    (b"\x89PNG", "a PNG image", ()),
    (b"\xff\xd8\xff", "a JPEG image", ()),
)


def sniff_format(head: bytes, size: int) -> tuple[str, tuple[str, ...]] | None:
    """What the first bytes say a file is: (description, its extensions), or None."""
    for signature, what, extensions in _SIGNATURES:
        if head.startswith(signature):
            return what, extensions
    from orbitview.io import stl

    if len(head) >= stl.HEADER_BYTES and size == stl.expected_size(
        struct.unpack_from("<I", head, stl.HEADER_BYTES - 4)[0]
    ):
        return "a binary STL file", ("stl",)
    return None


def rename_hint(extensions: tuple[str, ...]) -> str:
    """What to do with a file whose first bytes say it is of another format."""
    if not extensions:
        return "that is not a mesh: open the mesh file instead"
    return "rename it to " + " or ".join(f".{ext}" for ext in extensions[:2])


#: The most bytes a zip archive (3MF is one) may unpack to unless the caller allows more
#: (`--max-unpacked`): a 1.5 MB zip bomb unpacks to gigabytes.
MAX_UNPACKED_BYTES = 2 << 30


def check_header(
    path: Path, max_unpacked: int | None = MAX_UNPACKED_BYTES
) -> tuple[list[str], bytes | None]:
    """Check what the start of a file promises against its size, per format.

    Returns (warnings, repaired bytes or None); raises `LoadError` for files that are
    truncated, inconsistent or plainly another format (naming that format when the first
    bytes say). Reads at most the header (and, for glTF, the JSON), so a header claiming
    10^12 vertices costs nothing. `max_unpacked`: bytes a zip archive may unpack to (None:
    no limit but the machine's memory).
    """
    ext = extension(path)
    size = path.stat().st_size
    head = read_head(path)
    if ext in TEXT_FORMATS:
        transcoded = _utf8_copy(path, ext, head)
        if transcoded is not None:  # trimesh reads the UTF-8 copy, and judges it itself
            return [], transcoded
    try:
        if ext == "stl":
            from orbitview.io import stl

            return stl.check(path, size, head)
        checks = {
            "ply": _check_ply,
            "glb": _check_glb,
            "gltf": _check_gltf,
            "zip": lambda p, s, h: _check_zip(p, h, max_unpacked),
            "3mf": lambda p, s, h: _check_zip(p, h, max_unpacked),
            "obj": _check_text,
            "off": _check_off,
            "dxf": _check_dxf,
        }
        check = checks.get(ext)
        return (check(path, size, head), None) if check else ([], None)
    except LoadError:
        sniffed = sniff_format(head, size)
        if sniffed is not None and ext not in sniffed[1]:
            what, extensions = sniffed
            raise LoadError(
                f"is really {what}, not .{ext}", path, rename_hint(extensions)
            ) from None
        raise


#: Formats that are text (STL may be either), which may start with a byte-order mark.
TEXT_FORMATS = ("obj", "off", "stl", "gltf", "dxf")
_BOMS = (
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)


def _utf8_copy(path: Path, ext: str, head: bytes) -> bytes | None:
    """The file as plain UTF-8 if it starts with a byte-order mark (UTF-8, or UTF-16 as
    Windows tools write text), else None: readers expect UTF-8 without one."""
    encoding = next((name for bom, name in _BOMS if head.startswith(bom)), None)
    if encoding is None:
        return None
    from orbitview.io import stl

    if ext == "stl" and stl.is_binary(path, None):  # a binary header may start so
        return None
    try:
        return path.read_bytes().decode(encoding).encode("utf-8")
    except UnicodeDecodeError as exc:
        what = "UTF-8" if encoding == "utf-8-sig" else "UTF-16"
        raise LoadError(
            f"starts as {what} text but is not: a bad byte at offset {exc.start:,}",
            path,
            f"the file is corrupt or not really .{ext}",
        ) from None


def _check_text(path: Path, size: int, head: bytes) -> list[str]:
    """OBJ and OFF are text: a NUL byte means binary data (or a wrong extension)."""
    if b"\0" in head:
        ext = extension(path)
        raise LoadError(
            f"contains binary data, but .{ext} files are text",
            path,
            f"the file is corrupt or not really .{ext}",
        )
    return []


def _check_off(path: Path, size: int, head: bytes) -> list[str]:
    """OFF: an 'OFF' keyword, then 'VERTICES FACES EDGES', which must fit in the file."""
    _check_text(path, size, head)
    corrupt = "the file is corrupt or not really .off"
    text = head.decode("utf-8", "replace")
    tokens = " ".join(line.split("#")[0] for line in text.splitlines()).split()
    if not tokens or not tokens[0].upper().endswith("OFF"):
        start = tokens[0][:20] if tokens else ""
        raise LoadError(
            f"not an OFF file: it does not start with 'OFF' (but {start!r})", path, corrupt
        )
    counts = tokens[1:3] if tokens[0].upper() in ("OFF", "COFF") else None
    if counts is None or len(counts) < 2:
        return []  # variants that trimesh judges itself
    if not all(c.isdigit() for c in counts):
        raise LoadError(
            f"bad OFF header: the counts {' '.join(counts)!r} should be whole "
            "numbers: VERTICES FACES EDGES",
            path,
            corrupt,
        )
    vertices, faces = (int(c) for c in counts)
    need = vertices * 6 + faces * 2  # '0 0 0\n' per vertex, at least '0\n' per face
    says = f"header says {vertices:,} vertices and {faces:,} faces"
    if need > size:
        raise LoadError(
            f"truncated OFF: {says} (at least {need:,} bytes) but the file has {size:,} bytes",
            path,
            "it may not have finished downloading",
        )
    # 3 coordinates a vertex; a face is its corner count and at least 3 corners
    return _fewer_words_than(path, _after_tokens(head, 3), 3 * vertices + 4 * faces, says)


def _after_tokens(head: bytes, tokens: int) -> int:
    """The offset of the line after the one holding the `tokens`-th word (comments, from
    '#', not counted): where an OFF file's data starts, after 'OFF' and the counts."""
    seen = offset = 0
    for line in head.splitlines(keepends=True):
        offset += len(line)
        seen += len(line.split(b"#")[0].split())
        if seen >= tokens:
            break
    return offset


def _check_dxf(path: Path, size: int, head: bytes) -> list[str]:
    """ASCII DXF is pairs of lines, a numeric group code then a value."""
    if head.find(b"AutoCAD Binary DXF", 0, 40) != -1:
        raise LoadError("binary DXF is not supported", path, "save it as ASCII DXF")
    first = head.removeprefix(b"\xef\xbb\xbf").lstrip().split(b"\n", 1)[0].strip()
    if not first.isdigit():
        start = first[:20].decode("utf-8", "replace")
        raise LoadError(
            f"not a DXF file: it should start with a group code like '0', not {start!r}",
            path,
            "the file is corrupt or not really .dxf",
        )
    return []


# PLY ---------------------------------------------------------------------------------

_PLY_SIZES = {
    "char": 1,
    "uchar": 1,
    "int8": 1,
    "uint8": 1,
    "short": 2,
    "ushort": 2,
    "int16": 2,
    "uint16": 2,
    "float16": 2,
    "int": 4,
    "uint": 4,
    "int32": 4,
    "uint32": 4,
    "float": 4,
    "float32": 4,
    "int64": 8,
    "uint64": 8,
    "double": 8,
    "float64": 8,
}
_PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")


def _plural(name: str) -> str:
    return {"vertex": "vertices", "face": "faces", "edge": "edges"}.get(name, f"'{name}'s")


def _check_ply(path: Path, size: int, head: bytes) -> list[str]:
    """Parse a PLY header and check the data it describes can fit in the file."""

    def bad(what: str) -> LoadError:
        return LoadError(f"bad PLY header: {what}", path, "the file is corrupt or not really .ply")

    end = head.find(b"end_header")
    if not head.startswith(b"ply"):
        raise LoadError(
            "not a PLY file: it does not start with 'ply'",
            path,
            "the file is corrupt or not really .ply",
        )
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
                raise bad(
                    f"line {number}: unknown format {line.strip()!r} (expected "
                    + ", ".join(_PLY_FORMATS)
                    + ")"
                )
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise bad(
                    f"line {number}: {line.strip()!r} should be 'element NAME COUNT' "
                    "with a whole number"
                )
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
                raise bad(
                    f"line {number}: {line.strip()!r} should be 'property TYPE NAME' "
                    "or 'property list COUNT_TYPE TYPE NAME' with known types"
                )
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
        raise LoadError(
            f"truncated {kind} PLY: header says {says} (at least {need:,} bytes) "
            f"but the file has {have:,} bytes after the header",
            path,
            "it may not have finished downloading",
        )
    if fmt == "ascii":
        says = " and ".join(f"{count:,} {_plural(name)}" for name, count, *_ in elements)
        return _fewer_lines_than(
            path, data_start, sum(count for _, count, *_ in elements), f"header says {says}"
        )
    return []


def _fewer_lines_than(path: Path, start: int, lines: int, says: str) -> list[str]:
    """A warning if fewer than `lines` lines follow byte `start`: ASCII PLY writes an
    element a line, so a shorter file was cut off (trimesh may still read a part, or
    nothing). Line ends are LF, CRLF or CR; the last line may lack one."""
    found = _count_after(
        path, start, lines - 1, lambda chunk: max(chunk.count(b"\n"), chunk.count(b"\r"))
    )
    if found >= lines - 1:
        return []
    return [
        f"{TRUNCATED}: {says}, a line each, but only {counted(found + 1, 'line')} "
        "follow; it may not have finished downloading"
    ]


def _fewer_words_than(path: Path, start: int, words: int, says: str) -> list[str]:
    """A warning if fewer than `words` numbers follow byte `start` (OFF may put them on
    lines as it likes). A number split across two chunks counts twice: at most one extra a
    chunk, so the warning never comes too early."""
    found = _count_after(path, start, words, lambda chunk: len(_WORD.findall(chunk)))
    if found >= words:
        return []
    return [
        f"{TRUNCATED}: {says}, at least {words:,} numbers, but only {found:,} follow; "
        "it may not have finished downloading"
    ]


def _count_after(path: Path, start: int, enough: int, count: Callable[[bytes], int]) -> int:
    """`count` summed over the file's chunks from byte `start`, read once at disk speed,
    stopping as soon as the total reaches `enough`."""
    found = 0
    with open(path, "rb") as handle:
        handle.seek(start)
        while found < enough and (chunk := handle.read(CHUNK_BYTES)):
            found += count(chunk)
    return found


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
        raise LoadError(
            f"GLB version {version}: only glTF 2.0 is supported", path, "re-export it as glTF 2.0"
        )
    if length > size:
        raise LoadError(
            f"truncated GLB: header says {length:,} bytes but the file has {size:,}",
            path,
            "it may not have finished downloading",
        )
    chunks = []
    with open(path, "rb") as handle:
        offset = 12
        while offset + 8 <= length:
            handle.seek(offset)
            chunk_length, chunk_type = struct.unpack("<II", handle.read(8))
            if offset + 8 + chunk_length > length:
                raise LoadError(
                    f"truncated GLB: a chunk of {chunk_length:,} bytes at offset "
                    f"{offset:,} runs past its end ({length:,} bytes)",
                    path,
                    "it may not have finished downloading",
                )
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
    corrupt = f"the file is corrupt or not really .{extension(path)}"
    try:
        tree = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise LoadError(
            f"not a glTF file: its JSON has a byte that is not UTF-8 at offset {exc.start:,}",
            path,
            corrupt,
        ) from None
    except json.JSONDecodeError as exc:
        raise LoadError(
            f"not a glTF file: invalid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})",
            path,
            corrupt,
        ) from None
    except RecursionError:
        raise LoadError("not a glTF file: its JSON is nested too deeply", path, corrupt) from None
    if not isinstance(tree, dict):
        raise LoadError("not a glTF file: its JSON is not an object", path, corrupt)
    asset = tree.get("asset")
    version = str(asset.get("version", "2.0")) if isinstance(asset, dict) else "2.0"
    if not version.split(".")[0].strip().isdigit() or int(version.split(".")[0]) < 2:
        raise LoadError(
            f"glTF version {version!r}: only glTF 2.0 is supported",
            path,
            "re-export it as glTF 2.0",
        )
    buffers = tree.get("buffers") or []
    views = tree.get("bufferViews") or []
    if not isinstance(buffers, list) or not isinstance(views, list):
        raise LoadError("not a glTF file: 'buffers' and 'bufferViews' must be lists", path, corrupt)
    lengths = []
    for i, buffer in enumerate(buffers):
        length = buffer.get("byteLength") if isinstance(buffer, dict) else None
        if not isinstance(length, int) or isinstance(length, bool) or length < 0:
            raise LoadError(f"glTF buffer {i} has no valid byteLength", path, corrupt)
        lengths.append(length)
        uri = buffer.get("uri")
        if uri is None:
            if glb_bin is None:
                raise LoadError(
                    f"glTF buffer {i} has no data: no 'uri' and no GLB binary chunk", path, corrupt
                )
            if glb_bin < length:
                raise LoadError(
                    f"truncated GLB: buffer {i} needs {length:,} bytes but the "
                    f"binary chunk has {glb_bin:,}",
                    path,
                    "it may not have finished downloading",
                )
        elif not isinstance(uri, str):
            raise LoadError(f"glTF buffer {i} has a 'uri' that is not text", path, corrupt)
        elif not uri.startswith("data:"):
            if "://" in uri:
                raise LoadError(
                    f"glTF buffer {i} is on the network ({uri[:80]}), which "
                    "orbitview does not fetch",
                    path,
                    "download it next to the file first",
                )
            found = _local_file(path, uri)
            if found is None:
                raise LoadError(
                    f"the buffer file '{uri}' it needs is missing",
                    path,
                    f"put {uri} next to {path.name}, or use a .glb that embeds it",
                )
            if found.stat().st_size < length:
                raise LoadError(
                    f"truncated buffer file '{uri}': {length:,} bytes are "
                    f"needed but it has {found.stat().st_size:,}",
                    path,
                    "it may not have finished downloading",
                )
    for i, view in enumerate(views):
        if not isinstance(view, dict):
            raise LoadError(f"glTF bufferView {i} is not an object", path, corrupt)
        index, start = view.get("buffer"), view.get("byteOffset", 0)
        length = view.get("byteLength")
        if not all(
            isinstance(v, int) and not isinstance(v, bool) and v >= 0
            for v in (index, start, length)
        ):
            raise LoadError(
                f"glTF bufferView {i} has no valid buffer, byteOffset or byteLength", path, corrupt
            )
        if index >= len(lengths):
            raise LoadError(
                f"glTF bufferView {i} refers to buffer {index}, but there are {len(lengths)}",
                path,
                corrupt,
            )
        if start + length > lengths[index]:
            raise LoadError(
                f"glTF bufferView {i} reaches past the end of buffer {index} "
                f"({start + length:,} > {lengths[index]:,} bytes)",
                path,
                corrupt,
            )
    warnings = []
    for image in tree.get("images") or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if (
            isinstance(uri, str)
            and not uri.startswith("data:")
            and ("://" in uri or _local_file(path, uri) is None)
        ):
            warnings.append(f"texture image '{uri}' not found; drawn without it")
    return warnings


# zip and 3MF --------------------------------------------------------------------------


def _memory_bytes() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 36


def _check_zip(path: Path, head: bytes, max_unpacked: int | None) -> list[str]:
    """A zip archive (3MF is one) must open, and must not unpack to more than
    `max_unpacked` bytes or half the memory. The sizes come from the archive's directory,
    read before anything is inflated; Python's zipfile never inflates a member past the
    size the directory gives it, so a forged small size cannot let more through."""
    ext = extension(path)
    what = "a .3mf file is a zip archive, and " if ext == "3mf" else ""
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except (
        zipfile.BadZipFile,
        zipfile.LargeZipFile,
        NotImplementedError,  # a version or method this zipfile cannot read
        ValueError,
        EOFError,
        OSError,
    ) as exc:
        raise LoadError(
            f"not a valid zip archive ({first_line(exc) or type(exc).__name__})",
            path,
            f"{what}it may be truncated, corrupt or not really .{ext}",
        ) from None
    if not members:
        raise LoadError("the zip archive is empty", path, "it holds no files to show")
    unpacked = sum(m.file_size for m in members)
    memory = _memory_bytes() // 2
    if unpacked > memory:
        raise LoadError(
            f"unpacks to {unpacked:,} bytes, more than half this machine's "
            f"memory ({memory * 2:,} bytes)",
            path,
            "unpack it and open the mesh inside, or use a smaller copy",
        )
    if max_unpacked is not None and unpacked > max_unpacked:
        compressed = max(path.stat().st_size, 1)
        raise LoadError(
            f"unpacks to {unpacked:,} bytes ({unpacked / compressed:,.0f} times its size), "
            f"more than the limit of {max_unpacked:,}",
            path,
            "a zip bomb? if the archive is genuine, raise the limit with --max-unpacked SIZE, "
            "e.g. 8G",
        )
    return []
