"""Shared fixtures: one EGL context for the whole run, test data paths."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA


@pytest.fixture(scope="session")
def offscreen():
    """A headless renderer (real EGL, Mesa llvmpipe here) shared by the render tests."""
    from orbitview.headless import OffscreenRenderer

    renderer = OffscreenRenderer((320, 240))
    yield renderer
    renderer.release()


@pytest.fixture()
def fresh(offscreen):
    """The shared renderer, reset to the default style and an empty scene."""
    from orbitview.renderer import RenderStyle

    offscreen.style = RenderStyle()
    offscreen.renderer.set_model(None)
    return offscreen
