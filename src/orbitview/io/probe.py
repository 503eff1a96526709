"""What a file is, found once: `probe(path)` stats it, reads its first bytes and parses the
header of its format, and every later stage of a load (the header checks, the readers,
the up axis) reads that value instead of asking the file again.

`probe` also rejects the paths that cannot be a mesh (missing, a folder, a pipe,
unreadable, of an unknown type, empty), each with a line that says why.
"""

from __future__ import annotations

import codecs
import errno
import operator
import os
import re
import stat
import struct
from dataclasses import dataclass
from pathlib import Path

from orbitview.errors import LoadError
from orbitview.io import plyheader

#: Bytes read from the start of a file to sniff and check its header.
HEAD_BYTES = 65536

#: Formats trimesh reads with orbitview's dependencies installed. Checking a name against
#: this list costs nothing; asking trimesh costs its import (half a second), so that is
#: only done for names not on it.
COMMON_FORMATS = frozenset(
    {
        "3dxml",
        "3mf",
        "dae",
        "dxf",
        "glb",
        "gltf",
        "obj",
        "off",
        "ply",
        "stl",
        "xaml",
        "xyz",
        "zae",
        "zip",
        "tar.gz",
        "tar.bz2",
        "bz2",
    }
)
#: Formats that are text (STL may be either), which may start with a byte-order mark.
TEXT_FORMATS = ("obj", "off", "stl", "gltf", "dxf")

#: A binary STL is an 80-byte header, a little-endian uint32 triangle count and 50 bytes a
#: triangle, so its size is known from its first 84 bytes.
STL_HEADER_BYTES = 84
STL_RECORD_BYTES = 50
#: Bytes sniffed to tell ASCII from binary STL.
STL_SNIFF_BYTES = 1024
#: What of a file's stat changes when it is written, truncated or replaced (its read time
#: does not): a file read while it changes is found by comparing the stamp before and after.
stamp = operator.attrgetter("st_size", "st_mtime_ns", "st_ctime_ns", "st_ino", "st_dev")


@dataclass(frozen=True)
class StlHeader:
    """What the first bytes of an STL say: the triangle count of a binary header (None in a
    file shorter than one), whether the file's size is that of so many triangles, and
    whether the start reads as ASCII text (ASCII STL allows nothing else)."""

    count: int | None
    sized: bool
    text: bool

    @property
    def binary(self) -> bool:
        """Read as binary: its size agrees with its header, or it is not text."""
        return self.sized or not self.text


@dataclass(frozen=True)
class Probe:
    """A file's facts. `ext` is what its name says, `content` what its first bytes say
    where they say something: (what it is, its usual extensions). `encoding` is a text
    format's byte-order mark (UTF-8, or UTF-16 as Windows tools write text), which readers
    expect without one; None for plain text and binary. `header_fault` says why the header
    of the format could not be parsed, where it could not."""

    path: Path
    ext: str
    size: int
    head: bytes
    content: tuple[str, tuple[str, ...]] | None
    encoding: str | None
    up: str  # "y" or "z": what the format's rule, or the file's own first lines, say
    stl: StlHeader | None = None
    ply: plyheader.PlyHeader | None = None
    header_fault: str | None = None
    stamp: tuple[int, ...] = ()  # `stamp` of its stat, taken before its first byte was read


def probe(path: str | os.PathLike) -> Probe:
    """The facts of a file that can be a mesh, else a `LoadError` saying why it cannot."""
    p = Path(path)
    try:
        status = p.stat()
    except PermissionError:  # a folder on the way that cannot be entered
        raise LoadError(
            "permission denied (a folder on its path cannot be entered)",
            p,
            "check the permissions of the folders above it",
        ) from None
    except (OSError, ValueError) as exc:  # what Path.exists takes for "not there"
        if isinstance(exc, OSError) and exc.errno not in _NOT_THERE:
            raise
        raise LoadError("no such file", p, "check the path and the spelling") from None
    if stat.S_ISDIR(status.st_mode):
        raise LoadError("is a directory, not a mesh file", p, "pass a file inside it")
    if not stat.S_ISREG(status.st_mode):  # a FIFO or a device would block or never end
        raise LoadError(
            "is not a regular file (a pipe, socket or device)", p, "save the data to a file first"
        )
    ext, size = extension(p), status.st_size
    head = read_head(p)  # permissions as the kernel sees them, and files whose read fails
    # the triangle count of a binary STL header, whatever the file's name says it is
    count = struct.unpack_from("<I", head, 80)[0] if len(head) >= STL_HEADER_BYTES else None
    stl_sized = count is not None and size == stl_size(count)
    content = _content(head, stl_sized)
    if ext not in COMMON_FORMATS and ext not in supported_formats():
        what = f"unknown file type '.{ext}'" if ext else "no file extension"
        if content is not None:
            raise LoadError(
                f"{what}, but its first bytes say it is {content[0]}", p, rename_hint(content[1])
            )
        raise LoadError(what, p, "supported: " + ", ".join(supported_formats()))
    if size == 0:
        raise LoadError("the file is empty", p, "it may not have finished downloading")
    stl = ply = fault = None
    if ext == "stl":
        stl = StlHeader(count, stl_sized, _looks_like_text(head))
    elif ext == "ply":
        try:
            ply = plyheader.parse(head, size)
        except plyheader.PlyHeaderError as error:
            fault = str(error)
    encoding = None if stl is not None and stl.sized else _encoding(ext, head)
    up = _up_axis(ext, head)
    return Probe(p, ext, size, head, content, encoding, up, stl, ply, fault, stamp(status))


def probed(source: Probe | str | os.PathLike) -> Probe:
    """`source` itself if it is a probe, else the probe of the path (for the readers that a
    caller may hand a bare path)."""
    return source if isinstance(source, Probe) else probe(source)


#: The errors of a stat that Path.exists takes for a path that is not there.
_NOT_THERE = (errno.ENOENT, errno.ENOTDIR, errno.EBADF, errno.ELOOP)


def extension(path: Path) -> str:
    name = path.name.lower()
    for double in ("tar.gz", "tar.bz2", "tar.xz"):
        if name.endswith("." + double):
            return double
    return path.suffix.lower().lstrip(".")


def read_head(path: Path, n: int = HEAD_BYTES) -> bytes:
    """The first `n` bytes of a file, as a `LoadError` if it cannot be read."""
    try:
        with open(path, "rb") as handle:
            return handle.read(n)
    except PermissionError:
        raise LoadError("permission denied", path, "check the file's read permissions") from None
    except OSError as exc:
        raise LoadError(
            f"cannot be read: {exc.strerror or exc}",
            path,
            "check the disk, the network share or the file itself",
        ) from None


def supported_formats() -> list[str]:
    """File extensions trimesh can read here (without the dot)."""
    import trimesh

    return sorted(f for f in trimesh.available_formats() if "_" not in f)  # not 'stl_ascii'


def stl_size(count: int) -> int:
    """Bytes of a binary STL holding `count` triangles."""
    return STL_HEADER_BYTES + STL_RECORD_BYTES * count


_TEXT_BYTES = frozenset(range(32, 127)) | {9, 10, 12, 13}


def _looks_like_text(head: bytes) -> bool:
    """True if `head` is plain ASCII text."""
    if not head:
        return False
    sample = head[:STL_SNIFF_BYTES]
    return sum(b in _TEXT_BYTES for b in sample) >= 0.99 * len(sample)


# --- what the first bytes say ---------------------------------------------------------
#: Signatures at the start of a file: (bytes, what the file is, its usual extensions).
_SIGNATURES = (
    (b"glTF", "a binary glTF file", ("glb",)),
    (b"ply\n", "a PLY file", ("ply",)),
    (b"ply\r\n", "a PLY file", ("ply",)),
    (b"PK\x03\x04", "a zip archive", ("zip", "3mf", "zae", "3dxml")),
    (b"\x89PNG", "a PNG image", ()),
    (b"\xff\xd8\xff", "a JPEG image", ()),
)


def _content(head: bytes, stl_sized: bool) -> tuple[str, tuple[str, ...]] | None:
    """What the first bytes say a file is: (description, its extensions), or None.
    `stl_sized`: the file's size is what its first 84 bytes would give a binary STL."""
    for signature, what, extensions in _SIGNATURES:
        if head.startswith(signature):
            return what, extensions
    return ("a binary STL file", ("stl",)) if stl_sized else None


def rename_hint(extensions: tuple[str, ...]) -> str:
    """What to do with a file whose first bytes say it is of another format."""
    if not extensions:
        return "that is not a mesh: open the mesh file instead"
    return "rename it to " + " or ".join(f".{ext}" for ext in extensions[:2])


_BOMS = (
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)


def _encoding(ext: str, head: bytes) -> str | None:
    """The encoding a text format's byte-order mark names, else None."""
    if ext not in TEXT_FORMATS:
        return None
    return next((name for bom, name in _BOMS if head.startswith(bom)), None)


# --- which way is up --------------------------------------------------------------------
# A model drawn on its side is the first thing a user notices. glTF is y-up by its spec and
# 3MF z-up by its; STL is z-up by the convention of the 3D-printing and CAD tools that write
# it; COLLADA names its up axis in the file. OBJ and PLY have no rule, but the tool that
# wrote them often signs the first lines, and some tools write z-up coordinates. `--up`
# overrides all of this.

#: Formats whose up axis is fixed by their spec or by the convention of every tool.
FORMAT_UP = {"stl": "z", "3mf": "z", "gltf": "y", "glb": "y"}
#: Exporters (as their names appear in the first lines of an OBJ or PLY) that write z-up.
Z_UP_EXPORTERS = re.compile(rb"FreeCAD|OpenSCAD", re.I)
#: Blender's PLY export keeps Blender's z-up (its OBJ export turns it y-up).
_BLENDER = re.compile(rb"Blender", re.I)
_COLLADA_UP = re.compile(rb"<up_axis>\s*([XYZ])_UP\s*</up_axis>", re.I)
#: Bytes of the first lines looked at for an exporter's name.
_UP_BYTES = 4096


def _up_axis(ext: str, head: bytes) -> str:
    """ "y" or "z": the up axis that the format, or the file's own first lines, say."""
    if ext in FORMAT_UP:
        return FORMAT_UP[ext]
    if ext not in ("obj", "ply", "dae", "off"):
        return "y"
    head = head[:_UP_BYTES]
    if ext == "dae":
        found = _COLLADA_UP.search(head)
        return "z" if found and found.group(1).upper() == b"Z" else "y"
    comments = b"\n".join(
        line for line in head.splitlines() if line.lstrip().startswith((b"#", b"comment"))
    )
    if Z_UP_EXPORTERS.search(comments) or (ext == "ply" and _BLENDER.search(comments)):
        return "z"
    return "y"
