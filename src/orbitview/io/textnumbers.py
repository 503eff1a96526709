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


def numbers_per_line(chars: np.ndarray, newlines: np.ndarray, lines: int) -> np.ndarray:
    """How many numbers (runs of other bytes than spaces, tabs and line ends) start on
    each line of a text, given as bytes (`chars`) with the offsets of its newlines."""
    space = (chars == ord(" ")) | (chars == ord("\t")) | (chars == ord("\n")) | (chars == ord("\r"))
    starts = np.flatnonzero(space[:-1] & ~space[1:]) + 1
    if len(chars) and not space[0]:
        starts = np.concatenate([[0], starts])
    return np.bincount(np.searchsorted(newlines, starts), minlength=lines)
