"""The distance heatmap's colour bar: the diverging colormap as a vertical strip on a dark
panel, with its scale (+limit at the top, 0, -limit at the bottom, in the file's units)
beside it, drawn by Pillow into one image that the text renderer lays on the picture."""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from orbitview.gl.frame import TEXT_PIXELS, ColorBar
from orbitview.gl.text import PANEL_COLOR, PANEL_OPACITY, TEXT_COLOR, TextRenderer, load_font
from orbitview.mesh.distance import diverging_colors

#: The strip's size, in font pixels (times the font's size).
STRIP_WIDTH, STRIP_HEIGHT = 1.2, 12.0


def scale_labels(bar: ColorBar) -> tuple[str, str, str]:
    """The labels at the top, middle and bottom of the bar."""
    return f"+{bar.limit:.3g} {bar.units}", "0", f"-{bar.limit:.3g} {bar.units}"


def colorbar_image(bar: ColorBar, pixels: int) -> np.ndarray:
    """(h, w, 4) premultiplied RGBA, first row at the top: the bar and its labels."""
    font = load_font(pixels)
    labels = scale_labels(bar)
    pad = max(2, round(pixels * 0.6))
    strip_w, strip_h = round(STRIP_WIDTH * pixels), round(STRIP_HEIGHT * pixels)
    text_w = max(math.ceil(font.getlength(label)) for label in labels)
    ascent, descent = font.getmetrics()
    width = 3 * pad + strip_w + text_w
    height = strip_h + 2 * pad + ascent + descent
    panel = Image.new("RGBA", (width, height), (*PANEL_COLOR, round(255 * PANEL_OPACITY)))
    top = pad + (ascent + descent) // 2
    levels = np.linspace(1.0, -1.0, strip_h) * bar.limit
    strip = np.repeat(diverging_colors(levels, bar.limit)[:, None, :], strip_w, axis=1)
    panel.paste(Image.fromarray(strip, "RGBA"), (pad, top))
    draw = ImageDraw.Draw(panel)
    for row, label in zip((0, strip_h // 2, strip_h - 1), labels, strict=True):
        y = top + row - (ascent + descent) // 2
        draw.text((2 * pad + strip_w, y), label, font=font, fill=(*TEXT_COLOR, 255))
    image = np.asarray(panel).astype(np.float32)
    image[..., :3] *= image[..., 3:] / 255.0  # premultiplied, as the text shader blends
    return np.rint(image).astype(np.uint8)


def draw_colorbar(
    text: TextRenderer, bar: ColorBar, framebuffer_size: tuple[int, int], scale: float
) -> None:
    """The bar at the right of the framebuffer in use, `scale` times its usual size."""
    pixels = max(6, round(TEXT_PIXELS * scale))
    fits = min(1.0, 0.6 * framebuffer_size[1] / ((STRIP_HEIGHT + 3) * pixels))
    pixels = max(6, math.floor(pixels * fits))  # at most 60% of a small picture's height
    key = ("colorbar", bar.limit, bar.units, pixels)
    text.draw_image(
        key, lambda: colorbar_image(bar, pixels), "bottom-right", framebuffer_size, scale
    )
