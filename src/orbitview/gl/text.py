"""Text over the picture: the bundled TrueType font, drawn by Pillow into textures that the
renderer lays pixel for pixel on the framebuffer with alpha blending, in the window and
headless alike (so a test can check the pixels).

Each distinct text (a panel's lines at one pixel size, a label in one colour) is drawn by
Pillow once and kept as a texture in a small cache: a message shown for two seconds, or
the help screen, costs one rasterisation, not one a frame. Sizes are framebuffer pixels:
callers pass the UI scale (2 on a HiDPI screen, twice that again when supersampling).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from functools import lru_cache

import moderngl
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from orbitview.gl.frame import TEXT_PIXELS
from orbitview.gl.resources import font_path, shader_source

LABEL_PIXELS = 14.0  # the axes gizmo's letters
MARGIN_PIXELS = 12.0  # between a panel and the edges of the framebuffer
#: How long a message stays fully visible, then how long it takes to fade out.
MESSAGE_SECONDS = 2.0
FADE_SECONDS = 0.5
CORNERS = ("top-left", "top-right", "bottom-left", "bottom-right", "centre")
TEXT_COLOR = (236, 239, 244)
PANEL_COLOR = (14, 16, 21)
PANEL_OPACITY = 0.75
OUTLINE_COLOR = (12, 13, 17)
_SMALLEST_PIXELS = 6  # a panel shrunk to fit the framebuffer gets no smaller
_CACHE_SIZE = 64  # textures kept (least recently drawn go first)

Rect = tuple[int, int, int, int]  # x, y of the bottom-left corner, width, height: pixels


def message_alpha(age: float, shown: float = MESSAGE_SECONDS, fade: float = FADE_SECONDS) -> float:
    """The opacity of a message `age` seconds after it appeared: 1 for `shown` seconds,
    then down to 0 over `fade` seconds (0 from then on: drop it)."""
    if not math.isfinite(age):
        return 0.0
    if age <= shown:
        return 1.0
    if fade <= 0.0 or age >= shown + fade:
        return 0.0
    return 1.0 - (age - shown) / fade


@lru_cache(maxsize=16)
def load_font(pixels: int) -> ImageFont.FreeTypeFont:
    """The bundled font at a size in pixels (kept: opening it costs a file read)."""
    return ImageFont.truetype(str(font_path()), max(1, int(pixels)))


def clean_lines(lines: Sequence[str]) -> tuple[str, ...]:
    """The lines as drawn: embedded newlines split, tabs as spaces, other control
    characters (which the font has no glyph for) left out."""
    out = []
    for line in lines:
        for part in str(line).expandtabs(4).splitlines() or [""]:
            out.append("".join(c for c in part if c.isprintable()))
    return tuple(out)


def _over(top: np.ndarray, top_rgb: tuple, bottom: np.ndarray, bottom_rgb: tuple) -> np.ndarray:
    """Premultiplied RGBA (uint8) of a `top` coverage mask in one colour over a `bottom`
    one in another: the form the text shader and its blending expect."""
    ta = top.astype(np.float32)[..., None] / 255.0
    ba = bottom.astype(np.float32)[..., None] / 255.0 * (1.0 - ta)
    rgb = ta * np.float32(top_rgb) + ba * np.float32(bottom_rgb)
    alpha = (ta + ba) * 255.0
    return np.rint(np.concatenate([rgb, alpha], axis=2)).clip(0, 255).astype(np.uint8)


def panel_image(lines: Sequence[str], pixels: int) -> np.ndarray:
    """(h, w, 4) premultiplied RGBA, first row at the top: the lines in the font on a
    rounded, semi-transparent dark panel."""
    font = load_font(pixels)
    ascent, descent = font.getmetrics()
    line_height = ascent + descent
    pad = max(2, round(pixels * 0.6))
    lines = clean_lines(lines)
    width = max(math.ceil(font.getlength(line)) for line in lines) + 2 * pad
    height = line_height * len(lines) + 2 * pad
    glyphs = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(glyphs)
    for row, line in enumerate(lines):
        draw.text((pad, pad + row * line_height), line, font=font, fill=255)
    panel = Image.new("L", (width, height), 0)
    ImageDraw.Draw(panel).rounded_rectangle(
        (0, 0, width - 1, height - 1), radius=pad, fill=round(255 * PANEL_OPACITY)
    )
    return _over(np.asarray(glyphs), TEXT_COLOR, np.asarray(panel), PANEL_COLOR)


def label_image(text: str, pixels: int, color: tuple[int, int, int]) -> np.ndarray | None:
    """(h, w, 4) premultiplied RGBA of `text` in `color` with a dark outline (legible on
    any background), cropped to its ink; None if it has none."""
    font = load_font(pixels)
    stroke = max(1, round(pixels / 10))
    text = clean_lines([text])[0]
    probe = ImageDraw.Draw(Image.new("L", (1, 1)))
    left, top, right, bottom = probe.textbbox((0, 0), text, font=font, stroke_width=stroke)
    if right <= left or bottom <= top:
        return None
    size, origin = (right - left, bottom - top), (-left, -top)
    outline, fill = Image.new("L", size, 0), Image.new("L", size, 0)
    ImageDraw.Draw(outline).text(
        origin, text, font=font, fill=255, stroke_width=stroke, stroke_fill=255
    )
    ImageDraw.Draw(fill).text(origin, text, font=font, fill=255)
    return _over(np.asarray(fill), color, np.asarray(outline), OUTLINE_COLOR)


def place(
    corner: str, size: tuple[int, int], frame: tuple[int, int], margin: int
) -> tuple[int, int]:
    """Bottom-left pixel of a `size` rectangle at `corner` of a `frame`, `margin` in."""
    if corner not in CORNERS:
        raise ValueError(f"unknown corner {corner!r}: choose from {', '.join(CORNERS)}")
    (w, h), (width, height) = size, frame
    if corner == "centre":
        return (width - w) // 2, (height - h) // 2
    x = margin if corner.endswith("left") else width - margin - w
    y = margin if corner.startswith("bottom") else height - margin - h
    return x, y


class TextRenderer:
    """Draws text panels and labels into the framebuffer in use, caching their textures."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self.program = ctx.program(
            vertex_shader=shader_source("text.vert"), fragment_shader=shader_source("text.frag")
        )
        self.vao = ctx.vertex_array(self.program, [])
        self._textures: OrderedDict[tuple, moderngl.Texture | None] = OrderedDict()
        #: How many images Pillow has drawn (each cache miss): the cache's tests read it.
        self.rasterisations = 0

    def draw_panel(
        self,
        lines: Sequence[str],
        framebuffer_size: tuple[int, int],
        corner: str = "top-left",
        alpha: float = 1.0,
        scale: float = 1.0,
        size: float = TEXT_PIXELS,
    ) -> Rect | None:
        """The lines on a dark panel at `corner`, `size` font pixels times `scale` (shrunk
        to fit the framebuffer if need be); its rectangle, or None when nothing is drawn
        (no lines, alpha 0)."""
        lines = clean_lines(lines)
        if not lines or not alpha > 0.0:
            return None
        width, height = framebuffer_size
        margin = round(MARGIN_PIXELS * scale)
        room = (width - 2 * margin, height - 2 * margin)
        pixels = max(_SMALLEST_PIXELS, round(size * scale))
        texture = self._panel(lines, pixels)
        for _ in range(3):  # the size is nearly proportional to the font's: a step or two
            too_big = max(texture.size[0] / max(room[0], 1), texture.size[1] / max(room[1], 1))
            if too_big <= 1.0 or pixels <= _SMALLEST_PIXELS:
                break
            pixels = max(_SMALLEST_PIXELS, math.floor(pixels / too_big))
            texture = self._panel(lines, pixels)
        x, y = place(corner, texture.size, (width, height), margin)
        return self._draw(texture, (x, y), alpha, framebuffer_size)

    def draw_label(
        self,
        text: str,
        centre: tuple[float, float],
        framebuffer_size: tuple[int, int],
        color: tuple[int, int, int],
        scale: float = 1.0,
        alpha: float = 1.0,
        size: float = LABEL_PIXELS,
        inside: bool = False,
    ) -> Rect | None:
        """`text` in `color`, outlined, centred on the pixel `centre` (bottom-left origin),
        with `inside` moved into the picture where it would cross its edge; its rectangle,
        or None when nothing is drawn."""
        if not alpha > 0.0:
            return None
        pixels = max(_SMALLEST_PIXELS, round(size * scale))
        key = ("label", text, pixels, tuple(color))
        texture = self._cached(key, lambda: label_image(text, pixels, tuple(color)))
        if texture is None:
            return None
        w, h = texture.size
        corner = (round(centre[0] - w / 2.0), round(centre[1] - h / 2.0))
        if inside:
            width, height = framebuffer_size
            corner = (min(max(corner[0], 0), width - w), min(max(corner[1], 0), height - h))
        return self._draw(texture, corner, alpha, framebuffer_size)

    def draw_image(
        self,
        key: tuple,
        make: Callable[[], np.ndarray],
        corner: str,
        framebuffer_size: tuple[int, int],
        scale: float = 1.0,
    ) -> Rect | None:
        """An image of `make` ((h, w, 4) premultiplied RGBA, first row at the top, made
        once per `key`) at `corner`, pixel for pixel (a colour bar)."""
        texture = self._cached(("image", *key), make)
        if texture is None:
            return None
        margin = round(MARGIN_PIXELS * scale)
        x, y = place(corner, texture.size, framebuffer_size, margin)
        return self._draw(texture, (x, y), 1.0, framebuffer_size)

    def _panel(self, lines: tuple[str, ...], pixels: int) -> moderngl.Texture:
        texture = self._cached(("panel", lines, pixels), lambda: panel_image(lines, pixels))
        assert texture is not None  # a panel always has its background
        return texture

    def _cached(self, key: tuple, make: Callable[[], np.ndarray | None]) -> moderngl.Texture | None:
        """The texture of `key`, drawn by `make` on a miss (None: nothing to draw)."""
        if key in self._textures:
            self._textures.move_to_end(key)
            return self._textures[key]
        image = make()
        self.rasterisations += 1
        texture = None
        if image is not None:
            rows_up = np.ascontiguousarray(image[::-1])  # GL's first row is the bottom one
            texture = self.ctx.texture((image.shape[1], image.shape[0]), 4, rows_up.tobytes())
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._textures[key] = texture
        while len(self._textures) > _CACHE_SIZE:
            _, old = self._textures.popitem(last=False)
            if old is not None:
                old.release()
        return texture

    def _draw(
        self,
        texture: moderngl.Texture,
        corner: tuple[int, int],
        alpha: float,
        framebuffer_size: tuple[int, int],
    ) -> Rect:
        """The texture pixel for pixel at `corner`, blended (premultiplied) over what is
        there; leaves depth testing and blending off."""
        ctx = self.ctx
        (x, y), (w, h) = corner, texture.size
        ctx.viewport = (0, 0, *framebuffer_size)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
        texture.use(0)
        self.program["u_image"] = 0
        self.program["u_rect"] = (float(x), float(y), float(w), float(h))
        self.program["u_origin"] = (float(x), float(y))
        self.program["u_viewport"] = tuple(float(v) for v in framebuffer_size)
        self.program["u_alpha"] = float(min(alpha, 1.0))
        self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.disable(moderngl.BLEND)
        return x, y, w, h

    def release(self) -> None:
        """Free the textures and the shader."""
        for texture in self._textures.values():
            if texture is not None:
                texture.release()
        self._textures.clear()
        self.vao.release()
        self.program.release()
