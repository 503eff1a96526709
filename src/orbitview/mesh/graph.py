"""Connected components of big graphs in a few numpy passes (no graph library)."""

from __future__ import annotations

import numpy as np


def connected_components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A label per node of the graph with `n` nodes and edges (a, b): the smallest node
    of its component.

    Each round, every root hooks onto the smallest root it has an edge to, then every
    node jumps to its root. A component joined to another either hooks or is hooked
    onto, so each round at least halves their number: O(log n) rounds of O(n + edges).
    At the start of a round every node points at a root, so the jump needs only the
    roots just hooked to be followed to the end of their chains (pointer doubling over
    them alone), then one pass over all the nodes.
    """
    parent = np.arange(n, dtype=a.dtype if n < 2**31 else np.int64)
    ra, rb = a, b  # at the start every node is its own root
    while len(a):
        differ = ra != rb
        if not differ.all():
            if not differ.any():
                break
            a, b, ra, rb = a[differ], b[differ], ra[differ], rb[differ]
        del differ
        hooked = np.maximum(ra, rb)
        np.minimum.at(parent, hooked, np.minimum(ra, rb))
        del ra, rb
        while len(hooked):  # the hooked roots: to the ends of their chains
            up = parent[hooked]
            further = parent[up]
            moving = further != up
            hooked, further = hooked[moving], further[moving]
            parent[hooked] = further
        parent = parent[parent]
        ra, rb = parent[a], parent[b]
    return parent
