"""Connected components of big graphs in a few numpy passes (no graph library)."""

from __future__ import annotations

import numpy as np


def connected_components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A label per node of the graph with `n` nodes and edges (a, b): the smallest node
    of its component.

    Each round, every root hooks onto the smallest root it has an edge to, then every
    node jumps to its root. A component joined to another either hooks or is hooked
    onto, so each round at least halves their number: O(log n) rounds of O(n + edges).
    """
    parent = np.arange(n, dtype=a.dtype if n < 2**31 else np.int64)
    while len(a):
        ra, rb = parent[a], parent[b]
        differ = np.flatnonzero(ra != rb)
        if not len(differ):
            break
        a, b, ra, rb = a[differ], b[differ], ra[differ], rb[differ]
        np.minimum.at(parent, np.maximum(ra, rb), np.minimum(ra, rb))
        while True:  # jump to the roots
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    return parent
