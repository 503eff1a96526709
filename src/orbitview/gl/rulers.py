"""Measurements drawn over the picture: a line, a mark at each point, a label.

Drawn after the model and its overlays with no depth test, so no surface hides them, and
the label after the lines, moved inside the picture where it would cross an edge. All in
framebuffer pixels (thin quads, as the axes gizmo: wide lines are capped in core GL),
sized by the UI scale. Nothing is drawn, or even built, for a frame without rulers.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import moderngl
import numpy as np
from pyglm import glm

from orbitview.gl.frame import Ruler
from orbitview.gl.text import TextRenderer

RULER_COLOR = (255, 200, 40, 255)
LABEL_COLOR = (255, 235, 150)
#: A ruler's proportions in pixels at UI scale 1: the line's thickness, an end mark's side.
LINE_PIXELS, MARK_PIXELS = 2.0, 7.0


def to_pixels(
    points: Sequence[Sequence[float]], view: glm.mat4, projection: glm.mat4, size: tuple[int, int]
) -> np.ndarray | None:
    """The framebuffer pixels (bottom-left origin) of centred-frame `points`, (n, 2), or
    None when one lies behind the eye (the ruler is not drawn then)."""
    width, height = size
    out = []
    for point in points:
        clip = projection * view * glm.vec4(glm.vec3(*point), 1.0)
        if clip.w <= 0:
            return None
        out.append(((clip.x / clip.w + 1) / 2 * width, (clip.y / clip.w + 1) / 2 * height))
    return np.array(out, dtype=np.float64)


def _quad(a: np.ndarray, b: np.ndarray, half: float) -> list[np.ndarray]:
    """Two triangles from `a` to `b`, 2 * `half` wide."""
    along = b - a
    length = float(np.hypot(*along))
    along = along / length if length > 1e-6 else np.array([1.0, 0.0])
    across = np.array([-along[1], along[0]]) * half
    corners = [a - across, a + across, b - across, b + across]
    return [corners[i] for i in (0, 1, 2, 2, 1, 3)]


def ruler_triangles(pixels: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The triangles of one ruler through `pixels`: a segment between each pair in turn,
    a square mark on each point; (k, 3) float32 pixel positions (z = 0)."""
    half, mark = LINE_PIXELS * scale / 2.0, MARK_PIXELS * scale / 2.0
    quads = [_quad(a, b, half) for a, b in itertools.pairwise(pixels)]
    step = np.array([mark, 0.0])
    quads += [_quad(p - step, p + step, mark) for p in pixels]
    flat = np.array([corner for quad in quads for corner in quad], dtype=np.float32)
    return np.column_stack([flat, np.zeros(len(flat), np.float32)])


def label_anchor(pixels: np.ndarray) -> tuple[float, float]:
    """Where a ruler's label is centred: a distance's midpoint, an angle's vertex."""
    anchor = pixels[1] if len(pixels) == 3 else pixels.mean(axis=0)
    return float(anchor[0]), float(anchor[1])


def draw_rulers(
    ctx: moderngl.Context,
    program: moderngl.Program,
    text: TextRenderer,
    rulers: Sequence[Ruler],
    view: glm.mat4,
    projection: glm.mat4,
    size: tuple[int, int],
    scale: float = 1.0,
) -> None:
    """Every ruler's lines and marks, then every label (last: never under a line)."""
    placed = [(r, to_pixels(r.points, view, projection, size)) for r in rulers]
    placed = [(r, p) for r, p in placed if p is not None]
    if not placed:
        return
    positions = np.concatenate([ruler_triangles(p, scale) for _, p in placed])
    colors = np.tile(np.uint8(RULER_COLOR), (len(positions), 1))
    vbo, cbo = ctx.buffer(positions.tobytes()), ctx.buffer(colors.tobytes())
    vao = ctx.vertex_array(program, [(vbo, "3f4", "in_position"), (cbo, "4f1", "in_color")])
    try:
        width, height = size
        ctx.viewport = (0, 0, width, height)
        ctx.disable(moderngl.DEPTH_TEST)
        program["u_view"].write(glm.mat4())
        program["u_proj"].write(glm.ortho(0.0, float(width), 0.0, float(height), -1.0, 1.0))
        program["u_base_color"] = (1.0, 1.0, 1.0, 1.0)
        program["u_use_vertex_color"] = True
        program["u_round_points"] = False
        vao.render(moderngl.TRIANGLES)
    finally:
        for obj in (vao, vbo, cbo):
            obj.release()
    for ruler, pixels in placed:
        text.draw_label(ruler.label, label_anchor(pixels), size, LABEL_COLOR, scale, inside=True)
    ctx.enable(moderngl.DEPTH_TEST)
