"""Header checks of the formats without a reader of their own here: the text ones (OBJ,
OFF, DXF, and the copy of a text file that starts with a byte-order mark), PLY (its header
parsed by the probe) and zip archives (3MF is one). STL's check is in `stl`, glTF's in
`gltfcheck`; the loader picks each file's.

Each check compares what the start of the file promises (counts, lengths, sizes) with the
file's real size, so a header claiming 10^12 vertices fails at once with a clear message
instead of a memory error or a hang.
"""

from __future__ import annotations

import itertools
import os
import re
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

import numpy as np

from orbitview.errors import LoadError, counted
from orbitview.io.paths import first_line
from orbitview.io.plyheader import PlyElement
from orbitview.io.probe import Probe

#: How a warning that a text file looks cut short begins (the loader looks for it).
TRUNCATED = "looks truncated"
#: The most bytes a zip archive (3MF is one) may unpack to unless the caller allows more
#: (`--max-unpacked`): a 1.5 MB zip bomb unpacks to gigabytes.
MAX_UNPACKED_BYTES = 2 << 30
CHUNK_BYTES = 1 << 24
_WORD = re.compile(rb"[^\s#]+")


def utf8_copy(facts: Probe) -> bytes:
    """The file as plain UTF-8, for one that starts with a byte-order mark
    (`facts.encoding`): readers expect UTF-8 without one."""
    try:
        return facts.path.read_bytes().decode(facts.encoding).encode("utf-8")
    except UnicodeDecodeError as exc:
        what = "UTF-8" if facts.encoding == "utf-8-sig" else "UTF-16"
        raise LoadError(
            f"starts as {what} text but is not: a bad byte at offset {exc.start:,}",
            facts.path,
            f"the file is corrupt or not really .{facts.ext}",
        ) from None


def check_text(facts: Probe) -> list[str]:
    """OBJ and OFF are text: a NUL byte means binary data (or a wrong extension)."""
    if b"\0" in facts.head:
        raise LoadError(
            f"contains binary data, but .{facts.ext} files are text",
            facts.path,
            f"the file is corrupt or not really .{facts.ext}",
        )
    return []


def check_off(facts: Probe) -> list[str]:
    """OFF: an 'OFF' keyword, then 'VERTICES FACES EDGES', which must fit in the file."""
    check_text(facts)
    path, size, head = facts.path, facts.size, facts.head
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


#: An XML entity declaration, as UTF-8 (or any ASCII-based encoding) and UTF-16 write it.
_ENTITY_DECLARATIONS = (b"<!ENTITY", "<!ENTITY".encode("utf-16-le"), "<!ENTITY".encode("utf-16-be"))


def check_xml(facts: Probe) -> list[str]:
    """COLLADA is XML, which pycollada parses with entity expansion on and no size limit
    (lxml's `huge_tree`): a 1.6 KB file of nested entities ("billion laughs") expands to
    gigabytes, and an external one reads another file. COLLADA has no use for entities, so
    a file that declares one is refused before it is parsed, as trimesh's own XML readers
    (3MF) never expand them."""
    with open(facts.path, "rb") as handle:
        _refuse_entities(handle, facts.path)
    return []


def _refuse_entities(stream: BinaryIO, path: Path, name: str = "") -> None:
    """A `LoadError` if the XML read from `stream` declares an entity (`<!ENTITY`), looked
    for a chunk at a time, each overlapping the last by a declaration's length."""
    tail = b""
    while chunk := stream.read(CHUNK_BYTES):
        text, tail = tail + chunk, chunk[-16:]
        if any(declaration in text for declaration in _ENTITY_DECLARATIONS):
            raise LoadError(
                f"{name or 'the XML'} declares entities (<!ENTITY ...>), which orbitview "
                "does not expand",
                path,
                "a few nested entities expand a small file to gigabytes, and COLLADA needs "
                "none: remove the DOCTYPE's declarations, or re-export the file",
            )


#: The most corners one OBJ face may have: trimesh triangulates a polygon as a fan in
#: Python lists, and a face of millions of corners takes gigabytes (or crashes the GPU
#: driver) for one polygon. A corner is a number and a space: at least 2 bytes.
MAX_FACE_CORNERS = 100_000
_LONG_FACE = rb"[ \t]*f[ \t]([^\n]{%d,})" % (2 * MAX_FACE_CORNERS - 1)
#: Such a line after a newline (a literal first byte: the engine jumps from line to line),
#: and as the first line.
_LONG_FACES, _LONG_FIRST_FACE = re.compile(b"\n" + _LONG_FACE), re.compile(_LONG_FACE)


def check_faces(facts: Probe, data: bytes | None = None) -> None:
    """A `LoadError` for an OBJ with a face of more than `MAX_FACE_CORNERS` corners (in
    `data` where given, else the file), before trimesh triangulates it."""
    text = facts.path.read_bytes() if data is None else data
    first = _LONG_FIRST_FACE.match(text)
    for found in itertools.chain([first] if first else [], _LONG_FACES.finditer(text)):
        chars = np.frombuffer(found.group(1), np.uint8)
        blank = (chars == ord(" ")) | (chars == ord("\t")) | (chars == ord("\r"))
        corners = int(np.count_nonzero(blank[:-1] & ~blank[1:])) + int(not blank[0])
        if corners > MAX_FACE_CORNERS:
            raise LoadError(
                f"a face has {corners:,} corners, more than the {MAX_FACE_CORNERS:,} "
                "orbitview triangulates",
                facts.path,
                "split it into smaller faces, or triangulate the model where it was made",
            )


def check_dxf(facts: Probe) -> list[str]:
    """ASCII DXF is pairs of lines, a numeric group code then a value."""
    path, head = facts.path, facts.head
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


def _says(elements: tuple[PlyElement, ...]) -> str:
    """What a header promises, in words: '8 vertices and 12 faces'."""
    plural = {"vertex": "vertices", "face": "faces", "edge": "edges"}
    named = [(e.count, plural.get(e.name, "'" + e.name + "'s")) for e in elements]
    return " and ".join(f"{count:,} {name}" for count, name in named)


def check_ply(facts: Probe) -> list[str]:
    """The PLY header the probe parsed must describe data that can fit in the file; an
    ASCII body with fewer lines than elements was cut short (a warning)."""
    path, header = facts.path, facts.ply
    if header is None:
        raise LoadError(facts.header_fault, path, "the file is corrupt or not really .ply")
    have = facts.size - header.data_start
    elements = header.elements
    if header.format == "ascii":  # every value takes at least a digit and a separator
        need = sum(e.count * len(e.properties) * 2 for e in elements) - 1
    else:
        need = sum(e.count * e.fixed_bytes() for e in elements)
    if need > have:
        kind = "ASCII" if header.format == "ascii" else "binary"
        raise LoadError(
            f"truncated {kind} PLY: header says {_says(elements)} (at least {need:,} bytes) "
            f"but the file has {have:,} bytes after the header",
            path,
            "it may not have finished downloading",
        )
    if header.format == "ascii":
        lines = sum(e.count for e in elements)
        says = f"header says {_says(elements)}"
        return _fewer_lines_than(path, header.data_start, lines, says)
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


# zip and 3MF --------------------------------------------------------------------------


def _memory_bytes() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 36


def check_zip(facts: Probe, max_unpacked: int | None = MAX_UNPACKED_BYTES) -> list[str]:
    """A zip archive (3MF is one) must open, and must not unpack to more than
    `max_unpacked` bytes (None: no limit) or half the memory. The sizes come from the
    archive's directory, read before anything is inflated; Python's zipfile never inflates
    a member past the size the directory gives it, so a forged small size cannot let more
    through."""
    path, ext = facts.path, facts.ext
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
        compressed = max(facts.size, 1)
        raise LoadError(
            f"unpacks to {unpacked:,} bytes ({unpacked / compressed:,.0f} times its size), "
            f"more than the limit of {max_unpacked:,}",
            path,
            "a zip bomb? if the archive is genuine, raise the limit with --max-unpacked SIZE, "
            "e.g. 8G",
        )
    try:  # the COLLADA files inside are read as .dae files are
        with zipfile.ZipFile(path) as archive:
            for member in members:
                if member.filename.lower().endswith(".dae"):
                    with archive.open(member) as stream:
                        _refuse_entities(stream, path, member.filename)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, RuntimeError, ValueError):
        pass  # a corrupt or encrypted member: trimesh's reading says so
    return []
