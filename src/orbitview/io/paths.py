"""The smallest helpers the readers, the header checks and the GL context share: an
exception's first line for messages, and a file's SHA-256. A file's own facts (its
extension, its first bytes) are the probe's (`probe.py`)."""

from __future__ import annotations

import hashlib
import os


def first_line(exc: BaseException) -> str:
    """The first line of an exception's text, short, with control characters escaped (a
    parser's message may quote raw bytes of a binary file)."""
    text = str(exc).strip()
    line = text.splitlines()[0][:160] if text else ""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in line)


def file_sha256(path: str | os.PathLike) -> str:
    """The hex SHA-256 of the file's bytes, read a megabyte at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for chunk in iter(lambda: file.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()
