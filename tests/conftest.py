"""Shared fixtures: one EGL context for the whole run, test data paths."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

DATA = Path(__file__).parent / "data"

# Property tests draw new examples on every run: that finds new edge cases here, but it
# would let a landing fail on a draw that no change caused. CI (CI=true) draws the same
# examples every time, with no per-example deadline (a shared machine may stall).
# `--hypothesis-profile thorough` draws many more, to hunt for such edge cases.
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("thorough", max_examples=3000)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA


@pytest.fixture(scope="session")
def offscreen():
    """A headless renderer (real EGL, Mesa llvmpipe here) shared by the render tests."""
    from orbitview.gl.offscreen import OffscreenRenderer

    renderer = OffscreenRenderer((320, 240))
    yield renderer
    renderer.close()


@pytest.fixture()
def fresh(offscreen):
    """The shared renderer, reset to the default style and an empty scene."""
    from orbitview.gl.frame import RenderStyle

    offscreen.style = RenderStyle()
    offscreen.renderer.set_model(None)
    return offscreen


@pytest.fixture(scope="session")
def xserver():
    """A private Xvfb display (1600x1000x24) for the window tests; skips without Xvfb,
    xdotool or xdpyinfo. Yields the `tests.xvfb.Xvfb` (`.display`, `.env()`)."""
    from xvfb import Xvfb, missing_tools

    missing = missing_tools("Xvfb", "xdotool", "xdpyinfo")
    if missing:
        pytest.skip(f"the window tests need {', '.join(missing)}")
    server = Xvfb().start()
    yield server
    server.stop()


@pytest.fixture()
def egl_viewer(offscreen, tmp_path):
    """A factory of `Viewer`s on the shared EGL context (no window), released afterwards."""
    from orbitview.app.viewer import Viewer

    made = []

    def make(files=(DATA / "bunny.ply",), size=(400, 300), **options):
        options.setdefault("transition", 0.0)
        options.setdefault("view", "front")  # what these tests' expected cameras start from
        options.setdefault("screenshot_dir", tmp_path)
        viewer = Viewer(offscreen.ctx, size, size, **options)
        made.append(viewer)
        if files:
            assert viewer.open_files(list(files))
        return viewer

    yield make
    for viewer in made:
        viewer.release()


@pytest.fixture(params=["numpy", "compiled"])
def kernel_path(request, monkeypatch) -> str:
    """Both paths of the per-element loops: numpy's (the fallback and the oracle) and the
    compiled kernels' (skipped where the install did not build them)."""
    from orbitview.mesh import kernels

    if request.param == "compiled" and kernels._kernels is None:
        pytest.skip("the compiled kernels are not built in this install")
    monkeypatch.setenv("ORBITVIEW_KERNELS", request.param)
    return request.param
