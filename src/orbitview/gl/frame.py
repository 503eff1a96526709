"""What one picture asks of the renderer, as values: how to draw (`RenderStyle`), text
over it (`TextPanel`) and the whole request for one frame (`Frame`). Plain values, cheap
to import (no GL): the command line's options read their defaults here.

The renderer keeps its uploaded model and GL objects between frames, and nothing else:
every setting of a picture comes with the request, so two views drawn by one renderer
(a window and a thumbnail, two notebook views) never leak settings into each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from orbitview.camera.camera import Camera
from orbitview.mesh.section import Section

#: The default background: a subtle gradient, sRGB 0..1.
BACKGROUND_TOP = (0.33, 0.36, 0.42)
BACKGROUND_BOTTOM = (0.12, 0.13, 0.16)
#: The gradient behind a dark model (its colours' luma under DARK_MODEL): lighter, so
#: that a navy part is not lost in the dark default.
LIGHT_BACKGROUND_TOP = (0.74, 0.77, 0.82)
LIGHT_BACKGROUND_BOTTOM = (0.52, 0.55, 0.60)
DARK_MODEL = 0.12
#: The wireframe's opacity on a light background, where opaque dark lines over a dense
#: mesh turned the whole surface near black: blended, its shading shows through.
WIREFRAME_ALPHA_ON_LIGHT = 0.5
DEFAULT_POINT_SIZE = 3.0
#: The sizes points may have, in output pixels (the window's + and - keys, --point-size).
POINT_SIZE_RANGE = (1.0, 40.0)
TEXT_PIXELS = 14.0  # a panel's font size (its em, in pixels) at UI scale 1
#: Where a section plane cuts the model: its cap (and an open mesh's back faces), sRGB.
SECTION_CAP_COLOR = (0.86, 0.33, 0.18)
#: The largest point size a sparse cloud gets by default (--point-size goes beyond).
SPARSE_POINT_SIZE = 10.0


def background_for(lightness: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(top, bottom) of the default gradient behind a model of this `Model.lightness`: the
    usual dark one, or a lighter one behind a dark model (its own colours unchanged)."""
    if lightness < DARK_MODEL:
        return LIGHT_BACKGROUND_TOP, LIGHT_BACKGROUND_BOTTOM
    return BACKGROUND_TOP, BACKGROUND_BOTTOM


def fit_style(
    style: RenderStyle, model: Any, picture: tuple[int, int], points: bool, background: bool
) -> None:
    """What is left to the model (a `mesh.model.Model`) in `style`, for a `picture` of
    (w, h) output pixels: with `points`, the point size a cloud's density asks for; with
    `background`, the default gradient, lighter behind a dark model."""
    from orbitview.mesh.model import POINTS  # numpy: not for the command line's start

    if points:
        style.point_size = point_size_for(model.count(POINTS), picture)
    if background:
        style.background_top, style.background_bottom = background_for(model.lightness())


def point_size_for(points: int, picture: tuple[int, int]) -> float:
    """The default point size of a cloud of `points` framed in a `picture` of (w, h)
    output pixels: DEFAULT_POINT_SIZE for a dense cloud, larger for a sparse one (100
    points at 3 px are specks), a third of the points' spacing, were they spread over a
    quarter of the picture, and at most SPARSE_POINT_SIZE."""
    if points <= 0:
        return DEFAULT_POINT_SIZE
    spacing = (0.25 * picture[0] * picture[1] / points) ** 0.5
    return min(max(spacing / 3.0, DEFAULT_POINT_SIZE), SPARSE_POINT_SIZE)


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
    section: Section | None = None  # a section plane cuts the model; None: no cut

    def default_background(self) -> bool:
        """Whether the background is the default gradient (none was chosen)."""
        return (self.background_top, self.background_bottom) == (BACKGROUND_TOP, BACKGROUND_BOTTOM)

    def light_background(self) -> bool:
        """Whether the background's mean luma is over one half (white, light grey)."""
        pairs = zip(self.background_top, self.background_bottom, strict=True)
        mean = [(top + bottom) / 2.0 for top, bottom in pairs]
        return 0.2126 * mean[0] + 0.7152 * mean[1] + 0.0722 * mean[2] > 0.5

    def with_background(self, color: tuple[float, float, float]) -> RenderStyle:
        """A solid background of one sRGB colour."""
        return replace(self, background_top=color, background_bottom=color)

    def model_only(self) -> RenderStyle:
        """This style without what is drawn over the model (axes, grid, wireframe): for
        depth, masks and picking, which must see the surface alone. Back-face culling
        and the section stay: they change what the picture shows."""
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
