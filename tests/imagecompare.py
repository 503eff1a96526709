"""Image comparison for the baseline tests: one metric, one default threshold.

Metric: the fraction of pixels whose largest channel difference exceeds
`PIXEL_TOLERANCE` (24 of 255, a difference a person starts to notice). A test passes
when that fraction is at most its threshold, `DEFAULT_THRESHOLD` (1% of the pixels)
unless the test says otherwise and why.

A missing baseline fails and writes the rendered image into tests/output/ for review;
a failing comparison saves the actual image and a difference image in tests/output/.
Refresh all baselines after an intended change of the picture with

    ORBITVIEW_UPDATE_BASELINES=1 python -m pytest tests/test_baselines.py

then look at every changed PNG before committing it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image

BASELINES = Path(__file__).parent / "baselines"
OUTPUT = Path(__file__).parent / "output"
PIXEL_TOLERANCE = 24
DEFAULT_THRESHOLD = 0.01


def difference_fraction(actual: np.ndarray, expected: np.ndarray) -> float:
    """The metric: share of pixels that differ visibly (0 = identical, 1 = all)."""
    if actual.shape != expected.shape:
        return 1.0
    diff = np.abs(actual.astype(np.int16) - expected.astype(np.int16)).max(axis=2)
    return float((diff > PIXEL_TOLERANCE).mean())


def assert_matches_baseline(name: str, actual: np.ndarray,
                            threshold: float = DEFAULT_THRESHOLD) -> None:
    path = BASELINES / f"{name}.png"
    if os.environ.get("ORBITVIEW_UPDATE_BASELINES") == "1":
        BASELINES.mkdir(exist_ok=True)
        Image.fromarray(actual).save(path)
        return
    if not path.exists():
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray(actual).save(OUTPUT / f"{name}.png")
        raise AssertionError(f"no baseline {path}: the rendered image is in {OUTPUT}; look at "
                             "it, and if it is right, refresh the baselines (imagecompare.py)")
    expected = np.asarray(Image.open(path).convert("RGB"))
    error = difference_fraction(actual, expected)
    if error > threshold:
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray(actual).save(OUTPUT / f"{name}.actual.png")
        if actual.shape == expected.shape:
            diff = np.abs(actual.astype(np.int16) - expected.astype(np.int16))
            Image.fromarray(np.clip(diff * 4, 0, 255).astype(np.uint8)).save(
                OUTPUT / f"{name}.diff.png")
        raise AssertionError(f"{name}: {error:.4f} of the pixels differ from {path} "
                             f"(threshold {threshold}); see {OUTPUT}")
