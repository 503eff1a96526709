"""The smallest helpers about files, shared by the readers and the header checks: a
file's extension, its first bytes, and an exception's first line for messages."""

from __future__ import annotations

from pathlib import Path

from orbitview.errors import LoadError

#: Bytes read from the start of a file to sniff and check its header.
HEAD_BYTES = 65536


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


def first_line(exc: BaseException) -> str:
    """The first line of an exception's text, short, with control characters escaped (a
    parser's message may quote raw bytes of a binary file)."""
    text = str(exc).strip()
    line = text.splitlines()[0][:160] if text else ""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in line)
