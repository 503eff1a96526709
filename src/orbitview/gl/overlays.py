"""Screen helpers drawn over the model: the axes gizmo and the ground grid.

Both are line lists drawn with the renderer's unlit program, so they need no shaders of
their own. The grid lies under the model, across the up axis, with a spacing of 1, 2 or
5 times a power of ten so that its squares read as round numbers.
"""

from __future__ import annotations

import math

import moderngl
import numpy as np
from pyglm import glm

GIZMO_PIXELS = 90  # side of the axes gizmo's square viewport
GRID_COLOR = (150, 155, 165, 255)
AXIS_COLORS = ((230, 70, 60, 255), (90, 200, 80, 255), (70, 120, 240, 255))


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


def _axes_lines() -> tuple[np.ndarray, np.ndarray]:
    positions = np.zeros((6, 3), dtype=np.float32)
    colors = np.zeros((6, 4), dtype=np.uint8)
    for axis in range(3):
        positions[2 * axis + 1, axis] = 1.0
        colors[2 * axis : 2 * axis + 2] = AXIS_COLORS[axis]
    return positions, colors


class Overlays:
    """GPU buffers for the gizmo and the grid, drawn with the renderer's unlit program."""

    def __init__(self, ctx: moderngl.Context, program: moderngl.Program) -> None:
        self.ctx = ctx
        self.program = program
        positions, colors = _axes_lines()
        self._axes = self._lines(positions, colors)
        self._grid: tuple | None = None
        self._grid_key: tuple | None = None

    def _lines(self, positions: np.ndarray, colors: np.ndarray) -> tuple:
        vbo = self.ctx.buffer(np.ascontiguousarray(positions, dtype="f4"))
        cbo = self.ctx.buffer(np.ascontiguousarray(colors, dtype="u1"))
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
        """The gizmo in the lower-left corner: x red, y green, z blue, turning with the model."""
        side = int(GIZMO_PIXELS * scale)
        width, height = framebuffer_size
        if side <= 0 or width < side or height < side:
            return
        self.ctx.viewport = (0, 0, side, side)
        self.ctx.disable(moderngl.DEPTH_TEST)
        view = glm.lookAt(glm.vec3(0, 0, 3), glm.vec3(0), glm.vec3(0, 1, 0)) * glm.mat4_cast(
            orientation
        )
        self.program["u_view"].write(view)
        self.program["u_proj"].write(glm.ortho(-1.3, 1.3, -1.3, 1.3, 0.1, 10.0))
        self._use_colors()
        self._axes[0].render(moderngl.LINES)
        self.ctx.viewport = (0, 0, width, height)
        self.ctx.enable(moderngl.DEPTH_TEST)

    @staticmethod
    def _release(objects: tuple | None) -> None:
        for obj in objects or ():
            obj.release()

    def release(self) -> None:
        self._release(self._axes)
        self._release(self._grid)
        self._grid = None
