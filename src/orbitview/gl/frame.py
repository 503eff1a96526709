"""What one picture asks of the renderer, as values: how to draw (`RenderStyle`), text
over it (`TextPanel`) and the whole request for one frame (`Frame`). Plain values, cheap
to import (no GL): the command line's options read their defaults here.

The renderer keeps its uploaded model and GL objects between frames, and nothing else:
every setting of a picture comes with the request, so two views drawn by one renderer
(a window and a thumbnail, two notebook views) never leak settings into each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from orbitview.camera.camera import Camera

#: The default background: a subtle gradient, sRGB 0..1.
BACKGROUND_TOP = (0.33, 0.36, 0.42)
BACKGROUND_BOTTOM = (0.12, 0.13, 0.16)
DEFAULT_POINT_SIZE = 3.0
#: The sizes points may have, in output pixels (the window's + and - keys, --point-size).
POINT_SIZE_RANGE = (1.0, 40.0)
TEXT_PIXELS = 14.0  # a panel's font size (its em, in pixels) at UI scale 1


@dataclass(frozen=True)
class TextPanel:
    """A block of text drawn over the picture, last, when a `Frame` lists it: a message,
    the help screen."""

    lines: tuple[str, ...]
    corner: str = "top-left"  # one of CORNERS
    alpha: float = 1.0  # 0 draws nothing; `message_alpha` fades a message
    size: float = TEXT_PIXELS  # font pixels at UI scale 1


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

    def model_only(self) -> RenderStyle:
        """This style without what is drawn over the model (axes, grid, wireframe): for
        depth, masks and picking, which must see the surface alone. Back-face culling
        stays: it changes what the picture shows."""
        return replace(self, show_axes=False, show_grid=False, wireframe=False)


@dataclass(frozen=True)
class Ruler:
    """A measurement drawn over the model, last before the text: a line through `points`
    (the centred frame: two for a distance, three for an angle at the middle one), a mark
    at each, and `label`, kept inside the picture."""

    points: tuple[tuple[float, float, float], ...]
    label: str


@dataclass(frozen=True)
class ColorBar:
    """The distance heatmap's scale, drawn at the picture's right edge: the diverging
    colormap from -limit (bottom, blue) through 0 to +limit (top, red), labelled."""

    limit: float
    units: str = "units"


@dataclass(frozen=True)
class Frame:
    """One picture's request: the camera, the style, the text drawn over it last (in
    order: messages, the help screen), and whether to draw the reduced level of detail
    (the window's frames while the camera moves)."""

    camera: Camera
    style: RenderStyle = field(default_factory=RenderStyle)
    panels: tuple[TextPanel, ...] = ()
    reduced_detail: bool = False
    rulers: tuple[Ruler, ...] = ()
    colorbar: ColorBar | None = None

    def model_only(self) -> Frame:
        """The same view of the model alone, at full detail (see `RenderStyle.model_only`)."""
        return Frame(self.camera, self.style.model_only())
