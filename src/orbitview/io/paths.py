"""An exception's first line, for messages: the smallest helper the readers, the header
checks and the GL context share. A file's own facts (its extension, its first bytes)
are the probe's (`probe.py`)."""

from __future__ import annotations


def first_line(exc: BaseException) -> str:
    """The first line of an exception's text, short, with control characters escaped (a
    parser's message may quote raw bytes of a binary file)."""
    text = str(exc).strip()
    line = text.splitlines()[0][:160] if text else ""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in line)
