"""Image comparison for the baseline tests, and the record of the renderer that drew them.

A rendered image matches its baseline when both hold:

- its mean absolute error, per channel over the whole image in 0-255 units, is at most
  `MAE_CAP` (1.0): this catches changes spread over the picture (fandisk_iso 12% darker:
  9.5);
- at most `DEFAULT_THRESHOLD` (0.1%) of its pixels have a largest channel difference over
  `BASELINE_TOLERANCE` (2 of 255, past float rounding), unless the test says otherwise
  and why: this catches small local changes, which hardly move the mean of a picture
  that is mostly background. On fandisk_iso: crease angle 10 instead of 35 degrees 0.40%
  of the pixels (MAE 0.02), anti-aliasing off 0.67%, shifted 1 pixel 1.2%, turned
  1 degree 1.3% (`test_baselines.py::test_perturbed_render_fails` checks each fails).

So the baselines hold what this code draws on one renderer, nearly to the bit: another
Mesa/LLVM build (or a GPU, which anti-aliases by multisampling) may well fail. The
renderer that drew them is recorded in tests/baselines/RENDERER.txt; when the current one
differs, the baseline tests warn, and a failing comparison says so.

`difference_fraction` (share of pixels off by more than `PIXEL_TOLERANCE`, 24 of 255, a
difference a person starts to notice) stays the looser metric for comparing two renders
of this run with each other (test_lod, test_target, test_video, test_window_e2e).

A missing baseline fails and writes the rendered image into tests/output/ for review;
a failing comparison saves the actual image and a difference image in tests/output/.
Refresh all baselines, and RENDERER.txt, after an intended change of the picture (or to
move them to another renderer) with

    ORBITVIEW_UPDATE_BASELINES=1 python -m pytest tests/test_baselines.py

then look at every changed PNG before committing it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

BASELINES = Path(__file__).parent / "baselines"
OUTPUT = Path(__file__).parent / "output"
RENDERER_FILE = BASELINES / "RENDERER.txt"
UPDATE_VARIABLE = "ORBITVIEW_UPDATE_BASELINES"

PIXEL_TOLERANCE = 24  # difference_fraction's band: visible to a person
BASELINE_TOLERANCE = 2  # the baselines' band: rounding of a level or two is not a change
DEFAULT_THRESHOLD = 0.001  # share of pixels allowed past BASELINE_TOLERANCE
MAE_CAP = 1.0  # mean absolute error, 0-255 units per channel, whole image

_RENDERER_KEYS = ("GL_RENDERER", "GL_VERSION", "antialias")


def updating() -> bool:
    """Whether this run rewrites the baselines instead of comparing with them."""
    return os.environ.get(UPDATE_VARIABLE) == "1"


def _abs_difference(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    return np.abs(actual.astype(np.int16) - expected.astype(np.int16))


def difference_fraction(
    actual: np.ndarray, expected: np.ndarray, tolerance: int = PIXEL_TOLERANCE
) -> float:
    """Share of pixels whose largest channel difference exceeds `tolerance`
    (0 = none, 1 = all, or different shapes)."""
    if actual.shape != expected.shape:
        return 1.0
    return float((_abs_difference(actual, expected).max(axis=2) > tolerance).mean())


def mean_absolute_error(actual: np.ndarray, expected: np.ndarray) -> float:
    """Mean absolute difference per channel over the whole image, in 0-255 units
    (255 for different shapes)."""
    if actual.shape != expected.shape:
        return 255.0
    return float(_abs_difference(actual, expected).mean())


def comparison_failures(
    actual: np.ndarray, expected: np.ndarray, threshold: float = DEFAULT_THRESHOLD
) -> list[str]:
    """Why `actual` does not match the baseline `expected`; empty when it matches."""
    if actual.shape != expected.shape:
        return [f"shape {actual.shape} instead of {expected.shape}"]
    failures = []
    error = mean_absolute_error(actual, expected)
    if error > MAE_CAP:
        failures.append(f"mean absolute error {error:.3f}/255 (cap {MAE_CAP})")
    fraction = difference_fraction(actual, expected, BASELINE_TOLERANCE)
    if fraction > threshold:
        failures.append(
            f"{fraction:.4%} of the pixels off by more than "
            f"{BASELINE_TOLERANCE}/255 (threshold {threshold:.2%})"
        )
    return failures


def load_baseline(name: str) -> np.ndarray:
    return np.asarray(Image.open(BASELINES / f"{name}.png").convert("RGB"))


def assert_matches_baseline(
    name: str,
    actual: np.ndarray,
    threshold: float = DEFAULT_THRESHOLD,
    renderer: dict[str, str] | None = None,
) -> None:
    """Compare with tests/baselines/`name`.png (or rewrite it, see the module docstring).
    `renderer` (from `renderer_info`) explains a failure on another renderer."""
    path = BASELINES / f"{name}.png"
    if updating():
        BASELINES.mkdir(exist_ok=True)
        Image.fromarray(actual).save(path)
        return
    if not path.exists():
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray(actual).save(OUTPUT / f"{name}.png")
        raise AssertionError(
            f"no baseline {path}: the rendered image is in {OUTPUT}; look at "
            "it, and if it is right, refresh the baselines (imagecompare.py)"
        )
    expected = load_baseline(name)
    failures = comparison_failures(actual, expected, threshold)
    if failures:
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray(actual).save(OUTPUT / f"{name}.actual.png")
        if actual.shape == expected.shape:
            diff = _abs_difference(actual, expected)
            Image.fromarray(np.clip(diff * 4, 0, 255).astype(np.uint8)).save(
                OUTPUT / f"{name}.diff.png"
            )
        note = renderer_note(renderer) if renderer is not None else None
        raise AssertionError(
            f"{name} differs from {path}: {'; '.join(failures)}; see {OUTPUT}"
            + (f"\n{note}" if note else "")
        )


def renderer_info(ctx: Any, antialias: str) -> dict[str, str]:
    """What decides the baselines' pixels: the GL renderer and version strings of the
    moderngl context (they name the Mesa and LLVM builds) and the anti-aliasing mode."""
    return {
        "GL_RENDERER": str(ctx.info["GL_RENDERER"]),
        "GL_VERSION": str(ctx.info["GL_VERSION"]),
        "antialias": antialias,
    }


def write_renderer(info: dict[str, str]) -> None:
    BASELINES.mkdir(exist_ok=True)
    lines = [
        "# The renderer that drew these baselines; written by refreshing them",
        f"# ({UPDATE_VARIABLE}=1 python -m pytest tests/test_baselines.py).",
    ]
    lines += [f"{key}: {info[key]}" for key in _RENDERER_KEYS]
    RENDERER_FILE.write_text("\n".join(lines) + "\n", encoding="utf-8")


def recorded_renderer() -> dict[str, str] | None:
    if not RENDERER_FILE.exists():
        return None
    recorded = {}
    for line in RENDERER_FILE.read_text(encoding="utf-8").splitlines():
        key, sep, value = line.partition(":")
        if sep and not line.startswith("#"):
            recorded[key.strip()] = value.strip()
    return recorded


def renderer_note(current: dict[str, str]) -> str | None:
    """A note when `current` is not the renderer that drew the baselines, else None."""
    recorded = recorded_renderer()
    if recorded is None:
        return (
            f"note: {RENDERER_FILE} is missing, so it is unknown which renderer drew "
            "the baselines; refreshing them writes it"
        )
    changed = [key for key in _RENDERER_KEYS if recorded.get(key) != current.get(key)]
    if not changed:
        return None
    details = "; ".join(
        f"{key} {current.get(key)!r}, baselines {recorded.get(key)!r}" for key in changed
    )
    return (
        f"note: this renderer is not the one that drew the baselines ({details}); "
        "the comparison is tight enough that pixels may differ between Mesa/LLVM "
        "builds, so a failure here may be the renderer, not the code"
    )
