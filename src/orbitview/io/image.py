"""Writing rendered pixels (and depth and masks, for datasets) to files: whole or not
at all."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

#: How the hidden file beside an output is named while it is written (see `partial_name`).
PARTIAL_PATTERN = ".{stem}.partial{suffix}"
#: Formats by extension that PIL knows without loading every one of its plugins (asking
#: PIL for its whole list costs about 40 ms, a few per cent of a 1M-triangle screenshot).
_COMMON_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".bmp": "BMP"}


def partial_name(output: Path) -> Path:
    """The hidden file beside `output` that is written first, then renamed into place."""
    return output.with_name(PARTIAL_PATTERN.format(stem=output.stem, suffix=output.suffix))


def load_writers() -> None:
    """Import PIL's common writers now (about 25 ms), where it costs nothing: while a file
    loads, say."""
    from PIL import Image

    Image.preinit()


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an (h, w, 3) uint8 image, as PNG or the format the file's extension names
    (.jpg, .webp, ...), making the folder if needed.

    The image is written beside the file, then renamed into place: a full disk or an
    interrupt leaves the old file as it was and no half-written one.
    """
    from PIL import Image

    path = Path(path)
    suffix = path.suffix.lower()
    kind = _COMMON_FORMATS.get(suffix)
    if kind is None:  # every plugin: after preinit(), older Pillow lists only the common ones
        Image.init()
        kind = Image.registered_extensions().get(suffix, "PNG")
    with _written_in_place(path) as partial:
        Image.fromarray(image).save(
            partial, format=kind, **({"quality": 92} if kind in ("JPEG", "WEBP") else {})
        )
    return path


#: The largest value of a 16-bit depth PNG: `save_depth_png` maps the farthest depth to it.
DEPTH_PNG_MAX = 65535
#: The PNG text key under which `save_depth_png` also records its scale.
DEPTH_SCALE_KEY = "depth_scale"


def save_depth_png(depth: np.ndarray, path: str | Path) -> float:
    """Write an (h, w) depth image (`OffscreenRenderer.render_depth`: distance in front
    of the eye, 0 = background) as a 16-bit greyscale PNG; returns its scale.

    Each pixel holds round(depth / scale), with the scale (model units per step) chosen
    so that the farthest depth is 65535: depth = value * scale, within scale / 2. 0 stays
    background; a depth under half a step is stored as 1, so it is not read as
    background. The scale is also in the PNG's text, under "depth_scale". An empty
    picture has scale 1.0. Written beside the file, then renamed into place.
    """
    from PIL import Image, PngImagePlugin

    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise ValueError(f"a depth image must be (height, width), got shape {depth.shape}")
    if not np.isfinite(depth).all() or (depth < 0).any():
        raise ValueError(
            "a depth PNG holds finite depths >= 0 (0 = background); this one has "
            "negative or non-finite values"
        )
    farthest = float(depth.max(initial=0.0))
    scale = farthest / DEPTH_PNG_MAX if farthest > 0 else 1.0
    steps = np.clip(np.rint(depth.astype(np.float64) / scale), 0, DEPTH_PNG_MAX)
    steps[(depth > 0) & (steps == 0)] = 1
    info = PngImagePlugin.PngInfo()
    info.add_text(DEPTH_SCALE_KEY, repr(scale))
    image = Image.fromarray(np.ascontiguousarray(steps, dtype="<u2"))  # mode "I;16"
    with _written_in_place(Path(path)) as partial:
        image.save(partial, format="PNG", pnginfo=info)
    return scale


def save_mask_png(mask: np.ndarray, path: str | Path) -> None:
    """Write an (h, w) mask as an 8-bit greyscale PNG: 255 where True, 0 elsewhere.
    Written beside the file, then renamed into place."""
    from PIL import Image

    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise ValueError(f"a mask must be (height, width), got shape {mask.shape}")
    image = Image.fromarray(np.where(mask, 255, 0).astype(np.uint8))
    with _written_in_place(Path(path)) as partial:
        image.save(partial, format="PNG")


def save_npy(array: np.ndarray, path: str | Path) -> None:
    """`np.save` an array (exact values: a float depth image, say), without pickles.
    Written beside the file, then renamed into place."""
    with _written_in_place(Path(path)) as partial, open(partial, "wb") as file:
        np.save(file, np.asarray(array), allow_pickle=False)  # a handle: no ".npy" added


@contextlib.contextmanager
def _written_in_place(path: Path) -> Iterator[Path]:
    """The partial file to write `path`'s content to (its folder made if needed), renamed
    into place when the block ends: a full disk or an interrupt leaves the old file as
    it was and no half-written one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = partial_name(path)
    try:
        yield partial
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
