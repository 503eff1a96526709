"""What one picture asks of the renderer, as values: how to draw (`RenderStyle`), text
over it (`TextPanel`) and the whole request for one frame (`Frame`). Plain values, cheap
to import (no GL): the command line's options read their defaults here.

The renderer keeps its uploaded model and GL objects between frames, and nothing else:
every setting of a picture comes with the request, so two views drawn by one renderer
(a window and a thumbnail, two notebook views) never leak settings into each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from orbitview.camera.camera import Camera

#: The default background: a subtle gradient, sRGB 0..1.
BACKGROUND_TOP = (0.33, 0.36, 0.42)
BACKGROUND_BOTTOM = (0.12, 0.13, 0.16)
DEFAULT_POINT_SIZE = 3.0
#: The sizes points may have, in output pixels (the window's + and - keys, --point-size).
POINT_SIZE_RANGE = (1.0, 40.0)
TEXT_PIXELS = 14.0  # a panel's font size (its em, in pixels) at UI scale 1
#: Where a section plane cuts the model: its cap (and an open mesh's back faces), sRGB.
SECTION_CAP_COLOR = (0.86, 0.33, 0.18)
#: The axes a section plane may be along, by name (`Section.along`, `--section x=0.5`).
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Section:
    """A section plane in the file's own coordinates (not the centred frame the renderer
    draws in, so it means the same wherever the model sits): what lies on the side
    `normal` points to is cut away, so a camera looking against the normal sees into the
    part. The normal is made unit; a zero or non-finite one is a ValueError."""

    point: Vec3
    normal: Vec3

    def __post_init__(self) -> None:
        point = tuple(float(v) for v in self.point)
        normal = tuple(float(v) for v in self.normal)
        length = math.sqrt(sum(v * v for v in normal))
        if len(point) != 3 or len(normal) != 3:
            raise ValueError("a section plane needs a point and a normal of 3 numbers each")
        if not all(math.isfinite(v) for v in point) or not (0.0 < length < math.inf):
            raise ValueError(
                f"a section plane needs a finite point and a non-zero normal, got "
                f"point {point}, normal {normal}"
            )
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "normal", tuple(v / length for v in normal))

    @classmethod
    def along(cls, axis: str, value: float) -> Section:
        """The plane `axis` = `value` (axis one of `AXES`), cutting away the side above it."""
        normal = AXES[axis]
        return cls(tuple(value * v for v in normal), normal)  # type: ignore[arg-type]

    @property
    def position(self) -> float:
        """Where the plane is along its normal: the signed distance from the origin."""
        return sum(p * n for p, n in zip(self.point, self.normal, strict=True))

    @property
    def axis(self) -> str | None:
        """The axis the normal lies along: "x", "y" or "z", "-x" ... the other way round;
        None for another direction."""
        for name, along in AXES.items():
            if self.normal == along:
                return name
            if self.normal == tuple(-v for v in along):
                return f"-{name}"
        return None

    def moved(self, distance: float) -> Section:
        """The same plane moved `distance` along its normal."""
        point = tuple(p + distance * n for p, n in zip(self.point, self.normal, strict=True))
        return Section(point, self.normal)  # type: ignore[arg-type]

    def clip_plane(self, offset: Vec3) -> tuple[float, float, float, float]:
        """(a, b, c, d) in the centred frame of a model at `offset` (`Model.offset`): the
        renderer keeps the points where a*x + b*y + c*z + d >= 0."""
        centred = [p - float(o) for p, o in zip(self.point, offset, strict=True)]
        d = sum(c * n for c, n in zip(centred, self.normal, strict=True))
        return (-self.normal[0], -self.normal[1], -self.normal[2], d)

    def describe(self) -> str:
        """'x = 0.5 (x > 0.5 cut away)', or the point and normal of a plane along no axis."""
        axis = self.axis
        if axis is not None:
            name = axis[-1]
            value = f"{self.point['xyz'.index(name)]:.6g}"
            return f"{name} = {value} ({name} {'<' if axis[0] == '-' else '>'} {value} cut away)"
        point = ", ".join(f"{v:.6g}" for v in self.point)
        normal = ", ".join(f"{v:.3f}" for v in self.normal)
        return f"through ({point}), normal ({normal}): the side it points to cut away"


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
class Frame:
    """One picture's request: the camera, the style, the text drawn over it last (in
    order: messages, the help screen), and whether to draw the reduced level of detail
    (the window's frames while the camera moves)."""

    camera: Camera
    style: RenderStyle = field(default_factory=RenderStyle)
    panels: tuple[TextPanel, ...] = ()
    reduced_detail: bool = False
    rulers: tuple[Ruler, ...] = ()

    def model_only(self) -> Frame:
        """The same view of the model alone, at full detail (see `RenderStyle.model_only`)."""
        return Frame(self.camera, self.style.model_only())
