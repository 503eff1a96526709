"""Chunked passes over big arrays, on the machine's cores (and a fast per-axis bounds).

numpy lets go of the GIL inside its loops, so independent chunks of one pass (whose writes
never overlap) run on two cores at once; and a chunk that fits in cache keeps the several
operations of a pass in cache instead of streaming a big array through memory each time.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

#: Elements per chunk for passes that need not see a whole big array at once.
CHUNK = 1 << 18
#: Threads for chunked passes over big meshes.
THREADS = min(4, os.cpu_count() or 1)


def chunks(n: int, size: int = CHUNK) -> list[slice]:
    """range(n) as consecutive slices of `size`."""
    return [slice(start, min(start + size, n)) for start in range(0, n, size)]


def each_chunk(work: Callable[[slice], None], n: int, size: int = CHUNK) -> None:
    """`work(part)` for every chunk of range(n), on `THREADS` threads when there are
    several (the work of two chunks must not write to the same places)."""
    parts = chunks(n, size)
    if len(parts) < 4:
        for part in parts:
            work(part)
        return
    with ThreadPoolExecutor(THREADS) as pool:
        for _ in pool.map(work, parts):
            pass


def column_bounds(vertices: np.ndarray, fold: int = 1024) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis minimum and maximum of (n, 3) rows (NaN if any is NaN; inf if empty).

    numpy reduces rows of 3 slowly, so `fold` rows are first laid side by side.
    """
    whole = len(vertices) - len(vertices) % fold
    parts = [vertices[:whole].reshape(-1, 3 * fold), vertices[whole:]]
    lo = np.min([p.min(axis=0, initial=np.inf).reshape(-1, 3).min(axis=0) for p in parts], 0)
    hi = np.max([p.max(axis=0, initial=-np.inf).reshape(-1, 3).max(axis=0) for p in parts], 0)
    return lo, hi
