"""Vertices far outside the rest of a model: one flipped bit in a file can put a vertex at
7e20, and framing the bounding box would then shrink the real geometry to nothing.

The bulk of a model is where the middle 99% of a sample of its vertices lie (per axis).
A vertex is far out when it lies more than `FAR` times that box's size beyond it: a model
whose parts really span that much (a bolt on a 100 km plate) is rare, a corrupt vertex
usually lies many orders of magnitude out. The view then frames the rest, and the loader
warns. The cost for a model without such vertices is one percentile of a small sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orbitview.mesh.chunks import chunks, column_bounds

#: How many times the size of the bulk's box a vertex must lie beyond it to be far out.
FAR = 100.0
#: Vertices sampled (evenly through the array) to find the bulk.
SAMPLE = 1 << 16


@dataclass
class Framing:
    """The box to frame (`lo`, `hi`), and how many vertices were left out of it."""

    lo: np.ndarray
    hi: np.ndarray
    far_out: int = 0
    farthest: float = 0.0  # the largest distance of a far-out vertex's coordinate from the box

    @property
    def warning(self) -> str | None:
        if not self.far_out:
            return None
        many = "1 vertex lies" if self.far_out == 1 else f"{self.far_out:,} vertices lie"
        return (
            f"{many} far outside the rest (up to {self.farthest:.3g} units away; a corrupt "
            "file?); the view frames the rest"
        )


def bulk_box(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis 0.5th and 99.5th percentiles of an even sample of all the (n, 3) rows."""
    total = sum(len(a) for a in arrays)
    step = max(total // SAMPLE, 1)
    sample = np.concatenate([a[::step] for a in arrays]).astype(np.float64)
    sample = sample[np.isfinite(sample).all(axis=1)]
    if not len(sample):
        return np.full(3, np.inf), np.full(3, -np.inf)
    lo, hi = np.percentile(sample, [0.5, 99.5], axis=0)
    return lo, hi


def framing(arrays: list[np.ndarray], lo: np.ndarray, hi: np.ndarray) -> Framing:
    """The box to frame for vertex arrays whose full per-axis bounds are `lo`, `hi`."""
    core_lo, core_hi = bulk_box(arrays)
    size = float(np.max(core_hi - core_lo, initial=0.0))
    if not np.isfinite(size) or size <= 0.0:  # a point or nothing: nothing to tell apart
        return Framing(lo, hi)
    near_lo, near_hi = core_lo - FAR * size, core_hi + FAR * size
    if np.all(lo >= near_lo) and np.all(hi <= near_hi):
        return Framing(lo, hi)  # the usual case
    kept_lo, kept_hi = np.full(3, np.inf), np.full(3, -np.inf)
    far_out, farthest = 0, 0.0
    for array in arrays:
        for part in chunks(len(array), 1 << 20):
            rows = array[part]
            with np.errstate(invalid="ignore"):
                near = np.all((rows >= near_lo) & (rows <= near_hi), axis=1)
            if not near.all():
                out = rows[~near].astype(np.float64)
                out = out[np.isfinite(out).all(axis=1)]
                far_out += len(out)
                if len(out):
                    beyond = np.maximum(core_lo - out, out - core_hi).max()
                    farthest = max(farthest, float(beyond))
                rows = rows[near]
            if len(rows):
                part_lo, part_hi = column_bounds(rows)
                kept_lo, kept_hi = np.minimum(kept_lo, part_lo), np.maximum(kept_hi, part_hi)
    return Framing(kept_lo, kept_hi, far_out, farthest)


def typical_extent(positions: np.ndarray) -> float:
    """The largest absolute coordinate of the bulk of `positions` (see `bulk_box`)."""
    lo, hi = bulk_box([positions.reshape(-1, 3)])
    return float(np.max(np.abs(np.concatenate([lo, hi])), initial=0.0))
