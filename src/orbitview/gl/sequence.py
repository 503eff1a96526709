"""The frames along a camera path, drawn one after another by one `OffscreenRenderer`.

This is the video's render loop: it lives in gl/, the layer that may draw, so the writers
in io/ take plain arrays and never see a renderer.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from orbitview.camera.tour import CameraPath
from orbitview.gl.offscreen import OffscreenRenderer


def render_path(
    offscreen: OffscreenRenderer, path: CameraPath, frames: int
) -> Iterator[np.ndarray]:
    """Frames along `path`, all cameras sampled at once (SquadPath's vectorised form); a
    generator, so a writer holds one frame at a time."""
    for camera in path.cameras(path.frame_fractions(frames)):
        yield offscreen.render(camera)
