"""Anti-aliasing targets: supersampling and multisampling give the same picture."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from imagecompare import difference_fraction
from orbitview.camera.camera import Camera
from orbitview.gl.frame import Frame
from orbitview.gl.renderer import Renderer
from orbitview.gl.target import MULTISAMPLE, NONE, SUPERSAMPLE, OffscreenTarget, default_antialias

pytestmark = pytest.mark.egl


@pytest.fixture(scope="module")
def scene(offscreen):
    from orbitview.io.loader import load

    renderer = Renderer(offscreen.ctx)
    box = trimesh.creation.box((1.0, 1.0, 1.0)).apply_transform(
        trimesh.transformations.rotation_matrix(0.4, (0.3, 1.0, 0.2))
    )
    renderer.set_model(load(box))
    yield offscreen.ctx, renderer
    renderer.release()


def picture(ctx, renderer, mode: str, size=(200, 150)) -> np.ndarray:
    target = OffscreenTarget(ctx, size, antialias=mode)
    try:
        target.draw(renderer, Frame(Camera(distance=3.0)))
        return target.read()
    finally:
        target.close()


def test_software_opengl_supersamples(offscreen):
    assert (
        "llvmpipe" not in offscreen.ctx.info["GL_RENDERER"]
        or default_antialias(offscreen.ctx) == SUPERSAMPLE
    )


def test_supersampling_and_multisampling_agree(scene):
    ctx, renderer = scene
    ssaa, msaa = picture(ctx, renderer, SUPERSAMPLE), picture(ctx, renderer, MULTISAMPLE)
    assert ssaa.shape == msaa.shape == (150, 200, 3)
    assert difference_fraction(ssaa, msaa) < 0.01


@pytest.mark.parametrize("mode", [SUPERSAMPLE, MULTISAMPLE])
def test_anti_aliasing_adds_edge_shades_that_plain_rendering_lacks(scene, mode):
    ctx, renderer = scene
    plain = picture(ctx, renderer, NONE)
    smooth = picture(ctx, renderer, mode)
    # Along a silhouette a plain render jumps from background to surface; an anti-aliased
    # one has in-between pixels, so it differs from the plain one only near the edges.
    changed = np.abs(smooth.astype(int) - plain.astype(int)).max(axis=2) > 8
    assert 0.002 < changed.mean() < 0.1


def test_fast_frames_draw_at_output_size_without_resolve(scene):
    ctx, renderer = scene
    target = OffscreenTarget(ctx, (120, 90), antialias=SUPERSAMPLE)
    try:
        assert target.render_size == (240, 180) and target.pixel_scale == 2
        target.draw(renderer, Frame(Camera(distance=3.0)), fast=True)
        fast = target.read()
        target.draw(renderer, Frame(Camera(distance=3.0)))
        full = target.read()
        assert fast.shape == full.shape == (90, 120, 3)
        assert difference_fraction(fast, full) < 0.05
    finally:
        target.close()


@pytest.mark.parametrize(
    ("size", "message"),
    [
        ("64", "image size must be (width, height) in pixels, got '64'"),
        ((64,), "image size must be (width, height) in pixels"),
        ((100000, 64), "image size 100000x64 is larger than this OpenGL allows"),
        ((0, 64), "image size must be positive, got 0x64"),
        ((float("inf"), 64), "image size must be (width, height) in pixels"),
        (b"64", "image size must be (width, height) in pixels"),
    ],
)
def test_bad_sizes_are_a_clear_value_error(size, message):
    from orbitview.gl.offscreen import render

    with pytest.raises(ValueError) as caught:
        render(trimesh.creation.box(), size=size)
    assert message in str(caught.value)
