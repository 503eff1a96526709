"""A frame is a request: one renderer draws views with different settings one after
another, and each comes out as it would alone (no setting leaks from one into the next)."""

from __future__ import annotations

import numpy as np
import pytest

from orbitview.camera.camera import Camera
from orbitview.camera.views import start_camera
from orbitview.gl.frame import Frame, RenderStyle, TextPanel
from orbitview.gl.renderer import Renderer
from orbitview.gl.target import OffscreenTarget
from orbitview.io.loader import load

pytestmark = pytest.mark.egl

SIZE = (200, 150)


def frames(model) -> list[Frame]:
    """Two views that differ in every setting a frame carries."""
    aspect = SIZE[0] / SIZE[1]
    busy = RenderStyle(wireframe=True, flat_shading=True, show_axes=True, show_grid=True)
    return [
        Frame(
            start_camera(model.bounds, "front", aspect=aspect),
            busy.with_background((0.9, 0.2, 0.2)),
            (TextPanel(("a message",), "top-right"),),
        ),
        Frame(start_camera(model.bounds, "iso", aspect=aspect), RenderStyle(cull_backfaces=True)),
    ]


def draw(renderer: Renderer, target: OffscreenTarget, frame: Frame) -> np.ndarray:
    target.draw(renderer, frame)
    return target.read()


def test_two_views_of_one_renderer_are_each_as_they_would_be_alone(offscreen, data_dir):
    model = load(data_dir / "bunny.ply")
    offscreen.resize(SIZE)  # the shared context, current
    alone = []
    for frame in frames(model):
        renderer, target = Renderer(offscreen.ctx), OffscreenTarget(offscreen.ctx, SIZE)
        try:
            renderer.set_model(model)
            alone.append(draw(renderer, target, frame))
        finally:
            target.close()
            renderer.release()
    assert np.abs(alone[0].astype(int) - alone[1].astype(int)).max() > 100  # they differ

    renderer, targets = Renderer(offscreen.ctx), [OffscreenTarget(offscreen.ctx, SIZE)] * 2
    try:
        renderer.set_model(model)
        for _ in range(2):  # interleaved, twice: the second round follows the other view
            for frame, target, picture in zip(frames(model), targets, alone, strict=True):
                np.testing.assert_array_equal(draw(renderer, target, frame), picture)
    finally:
        targets[0].close()
        renderer.release()


def test_a_frame_without_a_style_draws_the_default_one(offscreen, data_dir):
    model = load(data_dir / "bunny.ply")
    offscreen.resize(SIZE)
    renderer, target = Renderer(offscreen.ctx), OffscreenTarget(offscreen.ctx, SIZE)
    try:
        renderer.set_model(model)
        camera = Camera().fit(model.bounds, aspect=SIZE[0] / SIZE[1])
        default = draw(renderer, target, Frame(camera))
        explicit = draw(renderer, target, Frame(camera, RenderStyle()))
    finally:
        target.close()
        renderer.release()
    np.testing.assert_array_equal(default, explicit)
