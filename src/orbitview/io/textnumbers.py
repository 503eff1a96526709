"""Numbers written as text (OBJ, ASCII PLY), parsed by numpy in one C call."""

from __future__ import annotations

import warnings

import numpy as np


def parse_numbers(text: bytes, dtype: type = np.float64) -> np.ndarray:
    """The numbers of a text of numbers and whitespace, as `dtype`; ValueError (or
    DeprecationWarning, raised) where one is not a number of that type."""
    with warnings.catch_warnings():  # older numpy warns where newer raises
        warnings.simplefilter("error", DeprecationWarning)
        return np.fromstring(text, sep=" ", dtype=dtype)


#: Bytes that separate numbers: space, tab, newline, carriage return.
_SEPARATOR = np.zeros(256, dtype=bool)
_SEPARATOR[[ord(" "), ord("\t"), ord("\n"), ord("\r")]] = True
#: Bytes of text looked at in one pass: small temporaries, and fast.
_CHUNK = 1 << 22


def byte_offsets(chars: np.ndarray, byte: int, chunk: int = _CHUNK) -> np.ndarray:
    """Where `byte` is in a text (given as bytes), found a chunk at a time (no temporary
    of the text's size)."""
    found = [
        np.flatnonzero(chars[start : start + chunk] == byte) + start
        for start in range(0, len(chars), chunk)
    ]
    return np.concatenate(found) if found else np.zeros(0, dtype=np.intp)


def newline_offsets(chars: np.ndarray, chunk: int = _CHUNK) -> np.ndarray:
    """Where the newlines of a text (given as bytes) are."""
    return byte_offsets(chars, ord("\n"), chunk)


def numbers_per_line(
    chars: np.ndarray, newlines: np.ndarray, lines: int, chunk: int = _CHUNK
) -> np.ndarray:
    """How many numbers (runs of other bytes than spaces, tabs and line ends) start on
    each of the first `lines` lines of a text, given as bytes (`chars`) with the offsets
    of its newlines; a chunk of whole lines at a time."""
    starts = np.concatenate([[0], newlines + 1])[:lines]  # where each line starts
    counts = np.zeros(lines, dtype=np.int64)
    usable = int(np.searchsorted(starts, len(chars)))  # lines that hold at least a byte
    first = 0
    while first < usable:
        last = max(int(np.searchsorted(starts, starts[first] + chunk)), first + 1)
        last = min(last, usable)
        begin = int(starts[first])
        end = int(starts[last]) if last < usable else len(chars)
        separator = _SEPARATOR[chars[begin:end]]
        number_starts = ~separator
        number_starts[1:] &= separator[:-1]  # a line's first byte follows a newline
        counts[first:last] = np.add.reduceat(
            number_starts, starts[first:last] - begin, dtype=np.int64
        )
        first = last
    return counts
