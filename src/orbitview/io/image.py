"""Writing rendered pixels to image files: whole or not at all."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

#: How the hidden file beside an output is named while it is written (see `partial_name`).
PARTIAL_PATTERN = ".{stem}.partial{suffix}"


def partial_name(output: Path) -> Path:
    """The hidden file beside `output` that is written first, then renamed into place."""
    return output.with_name(PARTIAL_PATTERN.format(stem=output.stem, suffix=output.suffix))


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an (h, w, 3) uint8 image, as PNG or the format the file's extension names
    (.jpg, .webp, ...), making the folder if needed.

    The image is written beside the file, then renamed into place: a full disk or an
    interrupt leaves the old file as it was and no half-written one.
    """
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = partial_name(path)
    kind = Image.registered_extensions().get(path.suffix.lower(), "PNG")
    try:
        Image.fromarray(image).save(
            partial, format=kind, **({"quality": 92} if kind in ("JPEG", "WEBP") else {})
        )
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return path
