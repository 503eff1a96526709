"""Draws a `Model` seen by a `Camera` into a framebuffer, with the caller's moderngl context.

The renderer never makes a context of its own: the window passes its GLFW context, the
headless path an EGL one (`headless.py`). It keeps one set of GPU buffers per model, so
many cameras can be drawn without uploading again.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace

import moderngl
import numpy as np
from pyglm import glm

from orbitview.camera.camera import ORTHOGRAPHIC, Camera
from orbitview.gl.overlays import Overlays
from orbitview.gl.resources import shader_source
from orbitview.gl.text import TEXT_PIXELS, TextPanel, TextRenderer
from orbitview.mesh.chunks import each_chunk
from orbitview.mesh.model import INWARD, LINES, OUTWARD, POINTS, TRIANGLES, Model, Primitive

#: The default background: a subtle gradient, sRGB 0..1.
BACKGROUND_TOP = (0.33, 0.36, 0.42)
BACKGROUND_BOTTOM = (0.12, 0.13, 0.16)
WIREFRAME_COLOR = (0.05, 0.06, 0.08)
_WIREFRAME_RGBA = (*WIREFRAME_COLOR, 1.0)
#: How each kind of primitive is drawn (the wireframe overlay: its triangles, as lines).
_GL_MODES = {TRIANGLES: moderngl.TRIANGLES, POINTS: moderngl.POINTS, LINES: moderngl.LINES}
DEFAULT_POINT_SIZE = 3.0
#: The sizes points may have, in output pixels (the window's + and - keys, --point-size).
POINT_SIZE_RANGE = (1.0, 40.0)


@dataclass
class RenderStyle:
    """How to draw: everything the user can toggle, plain values."""

    background_top: tuple[float, float, float] = BACKGROUND_TOP
    background_bottom: tuple[float, float, float] = BACKGROUND_BOTTOM
    wireframe: bool = False
    flat_shading: bool = False
    cull_backfaces: bool = False
    point_size: float = DEFAULT_POINT_SIZE  # output pixels
    show_axes: bool = False
    show_grid: bool = False
    up: str = "y"  # the model's up axis: where the grid lies
    ui_scale: float = 1.0  # framebuffer pixels per window pixel (HiDPI)

    def with_background(self, color: tuple[float, float, float]) -> RenderStyle:
        """A solid background of one sRGB colour."""
        return replace(self, background_top=color, background_bottom=color)


def with_defines(source: str, defines: tuple[str, ...]) -> str:
    """GLSL `source` with `#define NAME` lines after its #version line."""
    if not defines:
        return source
    version, _, rest = source.partition("\n")
    return "\n".join([version, *(f"#define {name}" for name in defines), rest])


def srgb_to_linear(value: float) -> float:
    """One sRGB channel (0..1) in linear light, as the shaders light in."""
    return value / 12.92 if value <= 0.04045 else ((value + 0.055) / 1.055) ** 2.4


def pack_normals(normals: np.ndarray) -> np.ndarray:
    """Unit normals -> 4 unsigned bytes each (x, y, z, pad): 4 bytes instead of 12."""
    packed = np.zeros((len(normals), 4), dtype=np.uint8)

    def pack(part: slice) -> None:  # a chunk at a time: no full-size float temporaries
        packed[part, :3] = np.clip(np.rint((normals[part] + 1.0) * 127.5), 0, 255)

    each_chunk(pack, len(normals))
    return packed


@dataclass
class _GpuPrimitive:
    """The GPU side of one `Primitive` (`source`, which the model holds anyway; its
    `solid` is filled in after the upload): its buffers, and a vertex array for each
    shader variant it has been drawn with."""

    source: Primitive
    #: (buffer, moderngl format, attribute name) of each vertex attribute.
    attributes: list[tuple[moderngl.Buffer, str, str]]
    index_buffer: moderngl.Buffer | None = None
    texture: moderngl.Texture | None = None
    #: The base colour, sRGB 0..1 and in linear light for the lit surface shader.
    base_color: tuple[float, float, float, float] = field(init=False)
    albedo: tuple[float, float, float] = field(init=False)
    #: Whether some vertex colour is not opaque: then it is drawn blended.
    translucent: bool = field(init=False)
    _arrays: dict[int, moderngl.VertexArray] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self.base_color = tuple(c / 255.0 for c in self.source.base_color)  # type: ignore
        self.albedo = tuple(srgb_to_linear(c) for c in self.base_color[:3])  # type: ignore
        colors = self.source.colors
        self.translucent = self.mode in (POINTS, LINES) and (
            self.source.base_color[3] < 255
            or (colors is not None and bool((colors[:, 3] < 255).any()))
        )

    @property
    def mode(self) -> str:
        return self.source.mode

    @property
    def vertex_colors(self) -> bool:
        return self.source.colors is not None

    @property
    def lit(self) -> bool:
        """Drawn with the lights: surfaces, and points that have normals."""
        return self.mode == TRIANGLES or (self.mode == POINTS and self.source.normals is not None)

    @property
    def buffers(self) -> list[moderngl.Buffer]:
        """Every GPU buffer it holds: the vertex attributes' and the index buffer."""
        indices = [] if self.index_buffer is None else [self.index_buffer]
        return [buf for buf, _, _ in self.attributes] + indices

    def vertex_array(self, program: moderngl.Program) -> moderngl.VertexArray:
        """The buffers bound to `program`'s inputs (those it uses: a variant may drop
        some, e.g. flat shading the normals), made on first use."""
        if program.glo not in self._arrays:
            content = [(buf, fmt, name) for buf, fmt, name in self.attributes if name in program]
            self._arrays[program.glo] = program.ctx.vertex_array(
                program, content, index_buffer=self.index_buffer, index_element_size=4
            )
        return self._arrays[program.glo]

    def release(self) -> None:
        textures = [] if self.texture is None else [self.texture]
        for resource in [*self._arrays.values(), *self.buffers, *textures]:
            resource.release()
        self._arrays.clear()


def _widest_line(ctx: moderngl.Context) -> float:
    """The widest line the context draws: its range's top, or 1 in a forward-compatible
    context (macOS's, or one a caller made), which refuses wider lines though it may
    report a range."""
    widest = float(ctx.info.get("GL_ALIASED_LINE_WIDTH_RANGE", (1.0, 1.0))[1])
    if widest <= 1.0:
        return 1.0
    _ = ctx.error  # clear any earlier error, so the next one is this probe's
    ctx.line_width = 2.0
    refused = ctx.error != "GL_NO_ERROR"
    ctx.line_width = 1.0
    return 1.0 if refused else widest


class Renderer:
    """Model + camera -> pixels in a framebuffer of the caller's context."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self._mesh_programs: dict[tuple[bool, ...], moderngl.Program] = {}
        self.unlit_program = self._program("unlit")
        self.background_program = self._program("background")
        self.background_vao = ctx.vertex_array(self.background_program, [])
        self.text = TextRenderer(ctx)
        self.overlays = Overlays(ctx, self.unlit_program, self.text)
        self.style = RenderStyle()
        #: Text drawn over every picture `render` makes, last, in order (messages, the
        #: help screen): the app sets it before each frame; empty draws none.
        self.text_panels: list[TextPanel] = []
        self.model: Model | None = None
        self._gpu: list[_GpuPrimitive] = []
        self._gpu_reduced: list[_GpuPrimitive] = []
        #: Draw the reduced level of detail (set by the window while the camera moves).
        self.reduced_detail = False
        self._widest_line = _widest_line(ctx)
        self._line_width = 1.0
        self._point_size = DEFAULT_POINT_SIZE

    def _program(self, name: str, defines: tuple[str, ...] = ()) -> moderngl.Program:
        return self.ctx.program(
            vertex_shader=with_defines(shader_source(f"{name}.vert"), defines),
            fragment_shader=with_defines(shader_source(f"{name}.frag"), defines),
        )

    def mesh_program(
        self,
        vertex_colors: bool = False,
        texture: bool = False,
        flat: bool = False,
        orthographic: bool = False,
        points: bool = False,
    ) -> moderngl.Program:
        """The lit shader for one kind of primitive (vertex colours, a texture, points
        with normals) and one way of drawing it (flat shading, an orthographic camera),
        compiled on first use: on software GL a branch not taken costs about as much as
        one taken."""
        key = (vertex_colors, texture, flat, orthographic, points)
        if key not in self._mesh_programs:
            names = ("VERTEX_COLOR", "TEXTURE", "FLAT_SHADING", "ORTHOGRAPHIC", "POINTS")
            defines = tuple(name for name, wanted in zip(names, key, strict=False) if wanted)
            self._mesh_programs[key] = self._program("mesh", defines)
        return self._mesh_programs[key]

    # --- uploading ------------------------------------------------------------------
    def set_model(self, model: Model | None) -> None:
        """Upload `model` (replacing the previous one); None clears the scene."""
        for gpu in self._gpu + self._gpu_reduced:
            gpu.release()
        self._gpu, self._gpu_reduced = [], []
        self.model = model
        if model is not None:
            self._sphere = (glm.vec3(*model.centre), model.radius)
            self._gpu = [self._upload(p) for p in model.primitives if len(p.positions)]

    def refresh_model(self) -> None:
        """Upload the current model's primitives again (their normals were refined),
        keeping the reduced copy and everything else."""
        for gpu in self._gpu:
            gpu.release()
        self._gpu = (
            []
            if self.model is None
            else [self._upload(p) for p in self.model.primitives if len(p.positions)]
        )

    def set_reduced_model(self, reduced: Model | None) -> None:
        """Upload a simplified copy of the current model (see lod.py) for moving frames."""
        for gpu in self._gpu_reduced:
            gpu.release()
        self._gpu_reduced = (
            []
            if reduced is None
            else [self._upload(p) for p in reduced.primitives if len(p.positions)]
        )

    def _upload(self, primitive: Primitive) -> _GpuPrimitive:
        ctx = self.ctx
        is_surface = primitive.mode == TRIANGLES
        attributes = [
            (
                ctx.buffer(np.ascontiguousarray(primitive.positions, dtype="f4")),
                "3f4",
                "in_position",
            )
        ]
        normals = primitive.normals
        if is_surface and normals is None and not primitive.faceted:
            normals = np.tile(np.float32([0.0, 0.0, 1.0]), (len(primitive.positions), 1))
        if normals is not None and primitive.mode in (TRIANGLES, POINTS):
            attributes.append((ctx.buffer(pack_normals(normals)), "3f1 x1", "in_normal"))
        if primitive.colors is not None:
            attributes.append(
                (ctx.buffer(np.ascontiguousarray(primitive.colors, dtype="u1")), "4f1", "in_color")
            )
        texture = None
        if is_surface and primitive.texture is not None and primitive.uvs is not None:
            attributes.append(
                (ctx.buffer(np.ascontiguousarray(primitive.uvs, dtype="f4")), "2f4", "in_uv")
            )
            image = primitive.texture
            texture = ctx.texture((image.shape[1], image.shape[0]), 4, image.tobytes())
            texture.build_mipmaps()
            texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            texture.repeat_x = texture.repeat_y = True
        index_buffer = None
        if primitive.indices is not None:
            index_buffer = ctx.buffer(np.ascontiguousarray(primitive.indices, dtype="u4"))
        return _GpuPrimitive(primitive, attributes, index_buffer, texture)

    # --- drawing --------------------------------------------------------------------
    def clip_planes(self, camera: Camera) -> tuple[float, float]:
        """Near/far around the model's bounding sphere, wherever the target has moved."""
        if self.model is None:
            return camera.clip_planes(camera.distance)
        centre, model_radius = self._sphere
        radius = model_radius + glm.length(camera.target - centre)
        return camera.clip_planes(max(radius, 1e-30))

    def render(
        self,
        camera: Camera,
        framebuffer: moderngl.Framebuffer,
        size: tuple[int, int] | None = None,
        pixel_scale: float = 1.0,
        background: bool = True,
    ) -> None:
        """Draw the background and the model into `framebuffer` (its whole viewport).

        `pixel_scale` is framebuffer pixels per output pixel (2 when supersampling), so
        points and the axes gizmo keep their size in the final picture. `background=False`
        leaves it transparent where nothing is drawn, for a resolve pass that adds it.
        """
        ctx = self.ctx
        width, height = size if size is not None else framebuffer.size
        framebuffer.use()
        ctx.viewport = (0, 0, width, height)
        framebuffer.clear(depth=1.0)
        if width <= 0 or height <= 0:
            return
        if background:
            self._draw_background()
        near, far = self.clip_planes(camera)
        view = camera.view_matrix()
        projection = camera.projection_matrix(width / height, near, far)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
        outside = self._sphere_in_front(camera, near)
        self._point_size = float(self.style.point_size * pixel_scale)
        self.unlit_program["u_point_size"] = self._point_size
        # Lines, the grid and the gizmo one output pixel wide: drawn 1 pixel wide into a
        # supersampled frame they would come out half as bright. (Not the wireframe
        # overlay: on a dense mesh, lines that thin keep the surface visible.)
        self._line_width = min(float(pixel_scale), self._widest_line)
        use_reduced = self.reduced_detail and self._gpu_reduced
        orthographic = camera.projection == ORTHOGRAPHIC
        for gpu in self._gpu_reduced if use_reduced else self._gpu:
            self._set_culling(gpu, outside)
            self._draw(gpu, orthographic, view, projection)
        ctx.disable(moderngl.CULL_FACE)
        ctx.line_width = self._line_width
        if self.style.show_grid and self.model is not None:
            self.overlays.draw_grid(self.model.bounds, self.style.up, view, projection)
        if self.style.show_axes:
            self.overlays.draw_axes(
                camera.orientation, (width, height), self.style.ui_scale * pixel_scale
            )
        for panel in self.text_panels:
            self.draw_text_panel(
                panel.lines,
                panel.corner,
                panel.alpha,
                self.style.ui_scale * pixel_scale,
                panel.size,
                (width, height),
            )

    def draw_text_panel(
        self,
        lines: Sequence[str],
        corner: str = "top-left",
        alpha: float = 1.0,
        scale: float = 1.0,
        size: float = TEXT_PIXELS,
        framebuffer_size: tuple[int, int] | None = None,
    ) -> tuple[int, int, int, int] | None:
        """Draw `lines` on a dark panel at `corner` of the framebuffer in use, now (`render`
        does it for `text_panels`): `size` font pixels times `scale` (UI scale times
        supersampling), faded by `alpha`. Returns the panel's pixels (x, y, w, h; bottom-
        left origin), or None when nothing was drawn. The size defaults to the viewport's."""
        size_px = framebuffer_size or tuple(self.ctx.viewport[2:])
        return self.text.draw_panel(lines, size_px, corner, alpha, scale, size)

    def depth_at(
        self, camera: Camera, size: tuple[int, int], pixel: tuple[int, int]
    ) -> float | None:
        """The depth-buffer value (0..1, 1 = nothing) at `pixel` (bottom-left origin)."""
        width, height = size
        x, y = pixel
        if not (0 <= x < width and 0 <= y < height):
            return None
        depth = self.ctx.depth_renderbuffer((width, height))
        framebuffer = self.ctx.framebuffer(depth_attachment=depth)
        style, panels = self.style, self.text_panels
        try:
            self.style = replace(style, show_axes=False, show_grid=False, wireframe=False)
            self.text_panels = []
            self.render(camera, framebuffer, size)
            data = framebuffer.read(viewport=(x, y, 1, 1), attachment=-1, dtype="f4")
        finally:
            self.style = style
            self.text_panels = panels
            framebuffer.release()
            depth.release()
        return float(np.frombuffer(data, dtype="f4")[0])

    def _sphere_in_front(self, camera: Camera, near: float) -> bool:
        """Whether the model's bounding sphere lies wholly beyond the near plane: then the
        eye is outside every solid and none is cut open, so no back face can show."""
        if self.model is None:
            return False
        centre, radius = self._sphere
        depth = camera.depth_of(centre)
        return depth - radius > near + 1e-6 * abs(depth)

    def _set_culling(self, gpu: _GpuPrimitive, sphere_in_front: bool) -> None:
        """Skip back faces where the user asked for it, or where it changes no pixel: a
        closed solid seen from outside (about a third of a frame saved on software GL)."""
        solid = gpu.source.solid
        # Not under the wireframe overlay: there back faces hide some samples of the lines.
        automatic = sphere_in_front and not self.style.wireframe
        if self.style.cull_backfaces or (automatic and solid == OUTWARD):
            self.ctx.cull_face = "back"
        elif automatic and solid == INWARD:
            self.ctx.cull_face = "front"
        else:
            self.ctx.disable(moderngl.CULL_FACE)
            return
        self.ctx.enable(moderngl.CULL_FACE)

    def _draw_background(self) -> None:
        self.ctx.disable(moderngl.DEPTH_TEST)
        self.background_program["u_top"] = self.style.background_top
        self.background_program["u_bottom"] = self.style.background_bottom
        self.background_vao.render(moderngl.TRIANGLES, vertices=3)

    def _draw(
        self, gpu: _GpuPrimitive, orthographic: bool, view: glm.mat4, projection: glm.mat4
    ) -> None:
        if not gpu.lit:
            self._draw_unlit(gpu, view, projection, gpu.base_color, gpu.vertex_colors)
            return
        if gpu.mode == POINTS:
            self._draw_lit_points(gpu, orthographic, view, projection)
            return
        flat = self.style.flat_shading or gpu.source.faceted
        program = self.mesh_program(gpu.vertex_colors, gpu.texture is not None, flat, orthographic)
        program["u_view"].write(view)
        program["u_proj"].write(projection)
        program["u_albedo"] = gpu.albedo
        if gpu.texture is not None:
            gpu.texture.use(0)
            program["u_texture"] = 0
        if self.style.wireframe:
            self.ctx.polygon_offset = (1.0, 1.0)
        gpu.vertex_array(program).render(moderngl.TRIANGLES)
        if self.style.wireframe:
            self.ctx.polygon_offset = (0.0, 0.0)
            self.ctx.wireframe = True
            self._draw_unlit(gpu, view, projection, _WIREFRAME_RGBA, False)
            self.ctx.wireframe = False

    def _draw_lit_points(
        self, gpu: _GpuPrimitive, orthographic: bool, view: glm.mat4, projection: glm.mat4
    ) -> None:
        """Points with normals: round splats lit like a surface (never flat: a point has
        no facet), in their colours."""
        program = self.mesh_program(gpu.vertex_colors, orthographic=orthographic, points=True)
        program["u_view"].write(view)
        program["u_proj"].write(projection)
        program["u_albedo"] = gpu.albedo
        program["u_point_size"] = self._point_size
        with self._blending(gpu.translucent):
            gpu.vertex_array(program).render(moderngl.POINTS)

    @contextlib.contextmanager
    def _blending(self, wanted: bool) -> Iterator[None]:
        """Premultiplied-alpha blending while drawing translucent points (the shaders
        write premultiplied colour, so the supersampling resolve composites it right)."""
        if not wanted:
            yield
            return
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
        try:
            yield
        finally:
            self.ctx.blend_func = moderngl.DEFAULT_BLENDING
            self.ctx.disable(moderngl.BLEND)

    def _draw_unlit(
        self,
        gpu: _GpuPrimitive,
        view: glm.mat4,
        projection: glm.mat4,
        color: tuple[float, ...],
        vertex_colors: bool,
    ) -> None:
        """Points, lines, or (in polygon-line mode) a surface's wireframe overlay."""
        program = self.unlit_program
        program["u_view"].write(view)
        program["u_proj"].write(projection)
        program["u_base_color"] = color
        program["u_use_vertex_color"] = vertex_colors
        program["u_round_points"] = gpu.mode == POINTS
        self.ctx.line_width = 1.0 if gpu.mode == TRIANGLES else self._line_width
        with self._blending(gpu.translucent):
            gpu.vertex_array(program).render(_GL_MODES[gpu.mode])

    def release(self) -> None:
        """Free every GPU object this renderer made (the context stays the caller's)."""
        self.set_model(None)
        self.overlays.release()
        self.text.release()
        for obj in (
            self.background_vao,
            *self._mesh_programs.values(),
            self.unlit_program,
            self.background_program,
        ):
            obj.release()
        self._mesh_programs.clear()


__all__ = ["LINES", "POINTS", "TRIANGLES", "RenderStyle", "Renderer", "TextPanel"]
