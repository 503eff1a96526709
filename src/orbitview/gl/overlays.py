"""Screen helpers drawn over the model: the axes gizmo and the ground grid.

Both are drawn with the renderer's unlit program, so they need no shaders of their own.
The grid is a line list under the model, across the up axis, with a spacing of 1, 2 or
5 times a power of ten so that its squares read as round numbers. The gizmo's axes are
thin quads in framebuffer pixels (wide lines are capped at a few pixels, or refused, in
core profiles), labelled X, Y and Z in the font of the text overlays, all sized by the
UI scale so they read the same at 100% and 200%.
"""

from __future__ import annotations

import math

import moderngl
import numpy as np
from pyglm import glm

from orbitview.gl.text import TextRenderer

GIZMO_PIXELS = 90  # side of the axes gizmo's square, at UI scale 1
GRID_COLOR = (150, 155, 165, 255)
AXIS_COLORS = ((230, 70, 60, 255), (90, 200, 80, 255), (70, 120, 240, 255))
AXIS_NAMES = ("X", "Y", "Z")
#: The gizmo's proportions, in pixels at UI scale 1: each axis's length from the centre,
#: its thickness, and how far past its end the letter's centre sits.
AXIS_LENGTH, AXIS_THICKNESS, LABEL_GAP = 27.0, 3.0, 9.0
#: The letters a little lighter than their axes, to stand out against them.
LABEL_COLORS = ((255, 120, 110), (140, 235, 130), (130, 170, 255))


def nice_step(length: float) -> float:
    """The round number (1, 2 or 5 x 10^k) closest above `length`."""
    if not (math.isfinite(length) and length > 0):
        return 1.0
    exponent = math.floor(math.log10(length))
    for factor in (1.0, 2.0, 5.0, 10.0):
        if factor * 10.0**exponent >= length:
            return factor * 10.0**exponent
    return 10.0 ** (exponent + 1)


def grid_lines(bounds: np.ndarray, up: str = "y", cells: int = 10) -> np.ndarray:
    """Line-segment endpoints (n, 3) of a square grid just under `bounds`."""
    lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    up_axis = 1 if up == "y" else 2
    a, b = [axis for axis in range(3) if axis != up_axis]
    size = max(hi[a] - lo[a], hi[b] - lo[b], 1e-30) * 1.5
    step = nice_step(size / cells)
    half = math.ceil(size / step / 2.0) * step
    ticks = np.arange(-half, half + step * 0.5, step)
    centre = (lo + hi) / 2.0
    points = []
    for t in ticks:
        for along, across in ((a, b), (b, a)):
            for end in (-half, half):
                p = centre.copy()
                p[up_axis] = lo[up_axis]
                p[along] = centre[along] + t
                p[across] = centre[across] + end
                points.append(p)
    return np.asarray(points, dtype=np.float32)


def gizmo_layout(orientation: glm.quat, scale: float = 1.0) -> list[tuple[int, np.ndarray, float]]:
    """(axis, end, depth) of each axis, farthest first (drawn first, so nearer ones
    cross over them): `end` in pixels from the gizmo's centre (x right, y up), `depth`
    towards the eye. The orientation turns the world into the eye frame, as the camera's."""
    turn = glm.mat3_cast(orientation)
    ends = []
    for axis in range(3):
        unit = glm.vec3(0.0)
        unit[axis] = 1.0
        seen = turn * unit
        ends.append((axis, np.array([seen.x, seen.y]) * AXIS_LENGTH * scale, float(seen.z)))
    return sorted(ends, key=lambda item: item[2])


def axis_quads(
    layout: list[tuple[int, np.ndarray, float]], centre: np.ndarray, scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Two triangles per axis, from the centre to its end, AXIS_THICKNESS * scale wide:
    positions (18, 3) in framebuffer pixels and colours (18, 4)."""
    half = AXIS_THICKNESS * scale / 2.0
    positions = np.zeros((18, 3), dtype=np.float32)
    colors = np.zeros((18, 4), dtype=np.uint8)
    for slot, (axis, end, _) in enumerate(layout):
        length = float(np.hypot(*end))
        along = end / length if length > 1e-6 else np.array([1.0, 0.0])
        across = np.array([-along[1], along[0]]) * half
        start, tip = centre, centre + end + along * half
        corners = [start - across, start + across, tip - across, tip + across]
        quad = [corners[i] for i in (0, 1, 2, 2, 1, 3)]
        positions[6 * slot : 6 * slot + 6, :2] = quad
        colors[6 * slot : 6 * slot + 6] = AXIS_COLORS[axis]
    return positions, colors


def label_centres(
    layout: list[tuple[int, np.ndarray, float]], centre: np.ndarray, scale: float = 1.0
) -> dict[int, np.ndarray]:
    """Where each axis's letter goes: LABEL_GAP past its end, along it. An axis pointing
    at the eye (or away) ends at the centre: its letter goes beside the centre, on the
    side the other two axes leave free."""
    ends = {axis: end for axis, end, _ in layout}
    out = {}
    for axis, end in ends.items():
        length = float(np.hypot(*end))
        if length >= 0.3 * AXIS_LENGTH * scale:
            out[axis] = centre + end * (1.0 + LABEL_GAP * scale / length)
            continue
        others = sum(e / max(float(np.hypot(*e)), 1e-9) for a, e in ends.items() if a != axis)
        away = -others / float(np.hypot(*others)) if np.hypot(*others) > 1e-6 else None
        away = np.array([0.7, 0.7]) if away is None else away
        out[axis] = centre + end + away * LABEL_GAP * scale
    return out


class Overlays:
    """GPU buffers for the gizmo and the grid, drawn with the renderer's unlit program."""

    def __init__(
        self, ctx: moderngl.Context, program: moderngl.Program, text: TextRenderer
    ) -> None:
        self.ctx = ctx
        self.program = program
        self.text = text
        self._axes = self._lines(np.zeros((18, 3), "f4"), np.zeros((18, 4), "u1"), dynamic=True)
        self._grid: tuple | None = None
        self._grid_key: tuple | None = None

    def _lines(self, positions: np.ndarray, colors: np.ndarray, dynamic: bool = False) -> tuple:
        vbo = self.ctx.buffer(np.ascontiguousarray(positions, dtype="f4"), dynamic=dynamic)
        cbo = self.ctx.buffer(np.ascontiguousarray(colors, dtype="u1"), dynamic=dynamic)
        vao = self.ctx.vertex_array(
            self.program, [(vbo, "3f4", "in_position"), (cbo, "4f1", "in_color")]
        )
        return vao, vbo, cbo

    def _use_colors(self) -> None:
        self.program["u_base_color"] = (1.0, 1.0, 1.0, 1.0)
        self.program["u_use_vertex_color"] = True
        self.program["u_round_points"] = False

    def draw_grid(self, bounds: np.ndarray, up: str, view: glm.mat4, projection: glm.mat4) -> None:
        key = (bounds.tobytes(), up)
        if key != self._grid_key:
            self._release(self._grid)
            positions = grid_lines(bounds, up)
            colors = np.tile(np.uint8(GRID_COLOR), (len(positions), 1))
            self._grid, self._grid_key = self._lines(positions, colors), key
        self.program["u_view"].write(view)
        self.program["u_proj"].write(projection)
        self._use_colors()
        self._grid[0].render(moderngl.LINES)

    def draw_axes(
        self, orientation: glm.quat, framebuffer_size: tuple[int, int], scale: float = 1.0
    ) -> None:
        """The gizmo in the lower-left corner, GIZMO_PIXELS * scale square: x red, y green,
        z blue, turning with the model, each labelled with its letter."""
        side = int(GIZMO_PIXELS * scale)
        width, height = framebuffer_size
        if side <= 0 or width < side or height < side:
            return
        centre = np.array([side / 2.0, side / 2.0])
        layout = gizmo_layout(orientation, scale)
        positions, colors = axis_quads(layout, centre, scale)
        vao, vbo, cbo = self._axes
        vbo.write(positions.tobytes())
        cbo.write(colors.tobytes())
        self.ctx.viewport = (0, 0, width, height)
        self.ctx.disable(moderngl.DEPTH_TEST)
        self.program["u_view"].write(glm.mat4())
        self.program["u_proj"].write(glm.ortho(0.0, float(width), 0.0, float(height), -1.0, 1.0))
        self._use_colors()
        vao.render(moderngl.TRIANGLES)
        for axis, where in label_centres(layout, centre, scale).items():
            self.text.draw_label(
                AXIS_NAMES[axis], tuple(where), framebuffer_size, LABEL_COLORS[axis], scale
            )
        self.ctx.enable(moderngl.DEPTH_TEST)

    @staticmethod
    def _release(objects: tuple | None) -> None:
        for obj in objects or ():
            obj.release()

    def release(self) -> None:
        self._release(self._axes)
        self._release(self._grid)
        self._grid = None
