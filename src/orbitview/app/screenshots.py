"""The window's screenshots: PNGs named by the time, written into the screenshot folder.

A screenshot is the current view drawn in full (no message, no help, full detail and
anti-aliasing): the same picture a headless render of the camera gives.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from orbitview.io.image import save_png


def screenshot_path(folder: Path) -> Path:
    """`orbitview-YYYYmmdd-HHMMSS-mmm.png` in `folder`: the names sort by time."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    millis = int(time.time() * 1000) % 1000
    return folder / f"orbitview-{stamp}-{millis:03d}.png"


def save_screenshot(
    image: Callable[[], np.ndarray], path: Path, say: Callable[..., None]
) -> Path | None:
    """Write `image()` to `path` as a PNG and `say` where it went; a folder that cannot be
    written is said as an error, and gives None."""
    try:
        save_png(image(), path)
    except OSError as error:
        say(f"{path}: cannot write the screenshot: {error}", error=True)
        return None
    say(f"screenshot saved to {path}")
    return path
