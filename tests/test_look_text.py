"""Text over the picture: the bundled font drawn by the renderer, headless and in the
viewer's frames, on a dark panel at a corner, faded by an alpha, sized by the UI scale."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from io import BytesIO
from pathlib import Path

import numpy as np
import pytest
from PIL import ImageFont

from orbitview.camera.camera import Camera
from orbitview.gl.frame import RenderStyle, TextPanel
from orbitview.gl.resources import FONT_NAME, font_path
from orbitview.gl.text import CORNERS, FADE_SECONDS, MESSAGE_SECONDS, message_alpha

ROOT = Path(__file__).parent.parent
SIZE = (320, 240)
GREY = (0.5, 0.5, 0.5)  # the known background: sRGB 128 everywhere


def picture(fresh, panels, ui_scale: float = 1.0, size=SIZE) -> np.ndarray:
    """The empty scene on a flat grey background with `panels` drawn over it."""
    fresh.resize(size)
    fresh.renderer.set_model(None)
    fresh.style = RenderStyle(ui_scale=ui_scale).with_background(GREY)
    return fresh.render(Camera(), panels=panels).astype(int)


def changed(image: np.ndarray, background: np.ndarray) -> np.ndarray:
    return np.abs(image - background).max(axis=2) > 6


def box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(top, left, bottom, right) of the set pixels, inclusive."""
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return rows[0], columns[0], rows[-1], columns[-1]


MESSAGE = TextPanel(("Screenshot saved: shot-0001.png",))


@pytest.mark.egl
def test_a_panel_is_dark_with_bright_glyphs_in_its_corner(fresh):
    plain = picture(fresh, [])
    image = picture(fresh, [MESSAGE])
    mask = changed(image, plain)
    top, left, bottom, right = box(mask)
    assert top >= 8 and left >= 8 and bottom < SIZE[1] / 2 and right < SIZE[0] - 8
    panel = image[mask]
    assert (panel.max(axis=1) < 70).sum() > 500  # the dark panel around the letters
    assert (panel.min(axis=1) > 200).sum() > 40  # the glyphs: near-white strokes
    assert (plain == plain[0, 0]).all()  # (and outside it, only the background)
    outside = np.ones(mask.shape, bool)
    outside[top - 1 : bottom + 2, left - 1 : right + 2] = False
    assert (image[outside] == plain[outside]).all()


@pytest.mark.egl
@pytest.mark.parametrize("corner", CORNERS)
def test_a_panel_sits_in_the_corner_it_is_given(fresh, corner):
    plain = picture(fresh, [])
    top, left, bottom, right = box(
        changed(picture(fresh, [TextPanel(("Wireframe",), corner)]), plain)
    )
    height, width = SIZE[1], SIZE[0]
    rows = {"top": bottom < height / 2, "bottom": top > height / 2}
    columns = {"left": right < width / 2, "right": left > width / 2}
    if corner == "centre":
        assert top < height / 2 < bottom and left < width / 2 < right
    else:
        vertical, horizontal = corner.split("-")
        assert rows[vertical] and columns[horizontal], (corner, (top, left, bottom, right))


@pytest.mark.egl
def test_alpha_zero_draws_nothing_and_a_half_draws_half(fresh):
    plain = picture(fresh, [])
    assert (picture(fresh, [TextPanel(MESSAGE.lines, alpha=0.0)]) == plain).all()
    full = np.abs(picture(fresh, [MESSAGE]) - plain).sum()
    half = np.abs(picture(fresh, [TextPanel(MESSAGE.lines, alpha=0.5)]) - plain).sum()
    assert half == pytest.approx(full / 2, rel=0.05)


@pytest.mark.egl
def test_a_panel_at_ui_scale_2_is_twice_the_size(fresh):
    plain = picture(fresh, [], size=(640, 480))
    sizes = []
    for scale in (1.0, 2.0):
        top, left, bottom, right = box(
            changed(picture(fresh, [MESSAGE], ui_scale=scale, size=(640, 480)), plain)
        )
        sizes.append(np.array([bottom - top + 1, right - left + 1]))
    assert np.allclose(sizes[1] / sizes[0], 2.0, rtol=0.08), sizes


@pytest.mark.egl
def test_a_message_shown_for_many_frames_is_rasterised_once(fresh):
    text = fresh.renderer.text
    picture(fresh, [TextPanel(("Bookmark 1 saved",))])
    before = text.rasterisations
    for _ in range(10):
        picture(fresh, [TextPanel(("Bookmark 1 saved",), alpha=0.7)])
    assert text.rasterisations == before
    picture(fresh, [TextPanel(("Bookmark 2 saved",))])
    assert text.rasterisations == before + 1


@pytest.mark.egl
def test_a_panel_too_tall_for_the_frame_shrinks_to_fit_it(fresh):
    """The help screen in a small window: all of it shows, smaller, inside the margins."""
    lines = tuple(f"F{k:<3} command number {k}" for k in range(30))
    plain = picture(fresh, [])
    image = picture(fresh, [TextPanel(lines, "centre")])
    top, left, bottom, right = box(changed(image, plain))
    assert top > 4 and left > 4 and bottom < SIZE[1] - 4 and right < SIZE[0] - 4
    assert (image.min(axis=2) > 150).sum() > 200  # still text in it


@pytest.mark.egl
@pytest.mark.parametrize(
    ("mode", "fast"), [("ssaa", False), ("ssaa", True), ("msaa", False), ("none", False)]
)
def test_every_kind_of_frame_shows_the_same_panel(offscreen, mode, fast):
    """The window's frames (still: supersampled or multisampled; moving: drawn straight
    at output size) show a panel as the headless ones do, in the same place and shade."""
    from orbitview.gl.frame import Frame
    from orbitview.gl.renderer import Renderer
    from orbitview.gl.target import OffscreenTarget

    offscreen.resize(SIZE)  # the shared context, current
    renderer = Renderer(offscreen.ctx)
    style = RenderStyle().with_background(GREY)
    target = OffscreenTarget(offscreen.ctx, SIZE, antialias=mode)
    try:
        target.draw(renderer, Frame(Camera(), style), fast=fast)
        plain = target.read().astype(int)
        panels = (TextPanel(("Flat shading on",), "top-right"),)
        target.draw(renderer, Frame(Camera(), style, panels), fast=fast)
        image = target.read().astype(int)
    finally:
        target.close()
        renderer.release()
    top, left, bottom, right = box(changed(image, plain))
    assert bottom < SIZE[1] / 2 and left > SIZE[0] / 2
    patch = image[top : bottom + 1, left : right + 1]
    assert (patch.max(axis=2) < 70).sum() > 300 and (patch.min(axis=2) > 200).sum() > 20


def test_a_message_stays_two_seconds_then_fades_out():
    assert message_alpha(0.0) == message_alpha(MESSAGE_SECONDS) == 1.0
    assert message_alpha(MESSAGE_SECONDS + FADE_SECONDS / 2) == pytest.approx(0.5)
    assert message_alpha(MESSAGE_SECONDS + FADE_SECONDS) == 0.0 == message_alpha(1e9)
    assert message_alpha(float("nan")) == 0.0


def test_the_font_and_its_licence_are_in_assets():
    assert font_path().name == FONT_NAME and font_path().is_file()
    ImageFont.truetype(str(font_path()), 14)  # a TrueType font Pillow reads
    licence = (font_path().parent / "DejaVuSansMono-LICENSE.txt").read_text(encoding="utf-8")
    assert "Copyright (c) 2003 by Bitstream, Inc." in licence
    assert "Copyright (c) 2006 by Tavmjong Bah" in licence


def test_the_built_wheel_carries_the_font_and_the_text_shaders(tmp_path):
    import importlib.util

    if importlib.util.find_spec("pip") is None:  # CI's lowest-versions venv (made by uv)
        pytest.skip("building the wheel needs pip, which this venv has not got")
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert built.returncode == 0, built.stderr[-2000:]
    (wheel,) = tmp_path.glob("orbitview-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        assert {
            f"orbitview/assets/{FONT_NAME}",
            "orbitview/assets/DejaVuSansMono-LICENSE.txt",
            "orbitview/shaders/text.vert",
            "orbitview/shaders/text.frag",
        } <= names
        font = archive.read(f"orbitview/assets/{FONT_NAME}")
    assert font == (ROOT / "assets" / FONT_NAME).read_bytes()
    ImageFont.truetype(BytesIO(font), 14)
