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
