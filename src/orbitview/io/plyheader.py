"""PLY headers: the one parser and its one type table. The probe parses a PLY's header
once (`Probe.ply`); the header check (`headers.check_ply`) compares the sizes it promises
with the file's, and the fast reader (`plyfast`) takes its record types from it.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Each PLY type, by its old and new names, as a numpy type code (its digit is its size).
PLY_TYPES = {
    "char": "i1",
    "uchar": "u1",
    "int8": "i1",
    "uint8": "u1",
    "short": "i2",
    "ushort": "u2",
    "int16": "i2",
    "uint16": "u2",
    "float16": "f2",
    "int": "i4",
    "uint": "u4",
    "int32": "i4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "int64": "i8",
    "uint64": "u8",
    "double": "f8",
    "float64": "f8",
}
FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")


class PlyHeaderError(ValueError):
    """A header that cannot be parsed; its text is the whole message."""


@dataclass(frozen=True)
class PlyProperty:
    """One property: a scalar of `type`, or a list (`count_type` given) of `type` items;
    both numpy type codes."""

    name: str
    type: str
    count_type: str | None = None


@dataclass(frozen=True)
class PlyElement:
    name: str
    count: int
    properties: tuple[PlyProperty, ...]

    def fixed_bytes(self) -> int:
        """Bytes of a binary record's scalars and of its lists' counts: the least it takes."""
        return sum(int((p.count_type or p.type)[1:]) for p in self.properties)


@dataclass(frozen=True)
class PlyHeader:
    """A parsed header. `plain`: no line but comments, format, elements and properties
    (the fast reader reads only such headers)."""

    format: str  # one of FORMATS
    version: str
    elements: tuple[PlyElement, ...]
    data_start: int  # the first byte after the header (the file's size if none follows)
    plain: bool


def parse(head: bytes, size: int) -> PlyHeader:
    """The header at the start of a PLY file (`head`, of a file of `size` bytes), else a
    `PlyHeaderError` saying what is wrong with it."""

    def bad(what: str) -> PlyHeaderError:
        return PlyHeaderError(f"bad PLY header: {what}")

    end = head.find(b"end_header")
    if not head.startswith(b"ply"):
        raise PlyHeaderError("not a PLY file: it does not start with 'ply'")
    if end < 0:
        where = "in its first 64 KiB" if size > len(head) else "(the file may be truncated)"
        raise bad(f"no 'end_header' line {where}")
    newline = head.find(b"\n", end)
    try:
        lines = head[:end].decode("ascii").splitlines()
    except UnicodeDecodeError as exc:
        raise bad(f"a byte that is not ASCII at offset {exc.start:,}") from None
    fmt, version, plain = None, "", True
    elements: list[tuple[str, int, list[PlyProperty]]] = []
    for number, line in enumerate(lines[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) < 2 or words[1] not in FORMATS:
                raise bad(
                    f"line {number}: unknown format {line.strip()!r} (expected "
                    + ", ".join(FORMATS)
                    + ")"
                )
            fmt, version = words[1], " ".join(words[2:])
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise bad(
                    f"line {number}: {line.strip()!r} should be 'element NAME COUNT' "
                    "with a whole number"
                )
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise bad(f"line {number}: a property before any element")
            if len(words) == 5 and words[1] == "list":
                if words[2] not in PLY_TYPES or words[3] not in PLY_TYPES:
                    raise bad(f"line {number}: unknown type in {line.strip()!r}")
                prop = PlyProperty(words[4], PLY_TYPES[words[3]], PLY_TYPES[words[2]])
            elif len(words) == 3 and words[1] in PLY_TYPES:
                prop = PlyProperty(words[2], PLY_TYPES[words[1]])
            else:
                raise bad(
                    f"line {number}: {line.strip()!r} should be 'property TYPE NAME' "
                    "or 'property list COUNT_TYPE TYPE NAME' with known types"
                )
            elements[-1][2].append(prop)
        else:
            plain = False
    if fmt is None:
        raise bad("no 'format' line")
    return PlyHeader(
        fmt,
        version,
        tuple(PlyElement(name, count, tuple(props)) for name, count, props in elements),
        size if newline < 0 else newline + 1,
        plain,
    )
