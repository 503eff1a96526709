"""Drawing a section plane (`RenderStyle.section`): the model clipped, and its cap.

The shaders' SECTION variants (mesh.vert, unlit.vert) write `gl_ClipDistance[0]`, so GL
drops what lies beyond the plane, and mesh.frag draws the back faces that are left in
the cap colour, lit flat by the plane's normal. That is the exact cap of a closed mesh
without a stencil buffer (moderngl 5 has no stencil API, and the targets' depth buffers
have no stencil bits): through the cut, the first surface a ray meets is a back face
exactly where the ray is inside the solid at the plane, which is where a stencil count
would put the cap. An open mesh shows its back faces in the cap colour, as it should.
The one difference from a cap drawn on the plane is its depth (the back face's): picks
there find the far wall, not the plane.

Frames without a section use the plain shaders: no clip distance, no branch.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import moderngl
from pyglm import glm

from orbitview.gl.frame import SECTION_CAP_COLOR, RenderStyle
from orbitview.gl.gpu import GpuPrimitive, srgb_to_linear
from orbitview.mesh.model import INWARD, Model

#: glEnable's name for the first clip distance (moderngl has no flag for it).
GL_CLIP_DISTANCE0 = 0x3000
_CAP_ALBEDO = tuple(srgb_to_linear(c) for c in SECTION_CAP_COLOR)


@dataclass(frozen=True)
class SectionPass:
    """A frame's section as its shaders take it."""

    plane: tuple[float, float, float, float]  # scene-local: kept where dot >= 0
    cap_normal: tuple[float, float, float]  # eye space, unit

    def set_uniforms(self, program: moderngl.Program, lit: bool = True) -> None:
        """The plane, and for the lit surface shader the cap's colour and normal."""
        program["u_section"] = self.plane
        if lit:
            program["u_cap_albedo"] = _CAP_ALBEDO
            program["u_cap_normal"] = self.cap_normal


def section_pass(style: RenderStyle, model: Model | None, view: glm.mat4) -> SectionPass | None:
    """The frame's section in the centred frame of `model` and the eye space of `view`;
    None without a section or a model."""
    if style.section is None or model is None:
        return None
    plane = style.section.clip_plane(tuple(float(v) for v in model.offset))
    normal = glm.normalize(glm.mat3(view) * glm.vec3(*style.section.normal))
    return SectionPass(plane, tuple(normal))


@contextlib.contextmanager
def clipping(ctx: moderngl.Context, section: SectionPass | None) -> Iterator[None]:
    """The clip distance on while the model is drawn (the overlays' shaders write none)."""
    if section is None:
        yield
        return
    ctx.enable_direct(GL_CLIP_DISTANCE0)
    try:
        yield
    finally:
        ctx.disable_direct(GL_CLIP_DISTANCE0)
        ctx.front_face = "ccw"


def face_inward(ctx: moderngl.Context, gpu: GpuPrimitive, section: SectionPass | None) -> None:
    """A solid wound inside out (`INWARD`) has its outside on its back faces: swap which
    faces are front, so the cap is still what is inside it."""
    if section is not None:
        ctx.front_face = "cw" if gpu.source.solid == INWARD else "ccw"
