"""io/textnumbers.py: counting the numbers on each line, against a plain oracle."""

from __future__ import annotations

import random

import numpy as np
import pytest

from orbitview.io.textnumbers import newline_offsets, numbers_per_line


def numbers_on_each_line(text: bytes, lines: int) -> list[int]:
    """The oracle: split at newlines, then at spaces, tabs and carriage returns."""
    counts = [
        len(line.replace(b"\t", b" ").replace(b"\r", b" ").split()) for line in text.split(b"\n")
    ]
    return (counts + [0] * lines)[:lines]


@pytest.mark.parametrize("chunk", [1, 3, 7, 1 << 22])
def test_numbers_per_line_agrees_with_splitting_the_text(chunk):
    """Random texts of numbers, separators and other bytes, cut into chunks of whole lines
    of every size (a chunk of 1 byte still holds one whole line)."""
    rng = random.Random(1)
    for _ in range(2000):
        text = bytes(rng.choice(b"12 \n\t\rx") for _ in range(rng.randint(0, 60)))
        chars = np.frombuffer(text, np.uint8)
        newlines = newline_offsets(chars, chunk=max(chunk, 1))
        np.testing.assert_array_equal(newlines, np.flatnonzero(chars == ord("\n")))
        for lines in {len(newlines) + 1, len(newlines) + (not text.endswith(b"\n"))}:
            got = numbers_per_line(chars, newlines, lines, chunk=chunk)
            assert got.tolist() == numbers_on_each_line(text, lines), (text, lines)


def test_a_text_of_no_lines_has_no_numbers():
    empty = np.zeros(0, np.uint8)
    assert numbers_per_line(empty, newline_offsets(empty), 0).tolist() == []
    assert numbers_per_line(empty, newline_offsets(empty), 1).tolist() == [0]
