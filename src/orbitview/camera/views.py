"""Standard views (front, top, iso, ...) as camera orientations, for either up axis.

Pure pyglm. An orientation rotates the world into the eye frame, where the eye looks down
-z with +y up (see camera.py). With `up="z"` (the convention of STL and 3MF files, and of
CAD tools) world +z is drawn upwards and the front view looks along +y.
"""

from __future__ import annotations

import math
from typing import Any

from pyglm import glm

from orbitview.camera.camera import Camera

_X = glm.vec3(1.0, 0.0, 0.0)
_Y = glm.vec3(0.0, 1.0, 0.0)

#: Orientation for a y-up world; each maps the named side of the model to the eye.
_Y_UP_VIEWS = {
    "front": glm.quat(),
    "back": glm.angleAxis(math.pi, _Y),
    "left": glm.angleAxis(math.pi / 2, _Y),
    "right": glm.angleAxis(-math.pi / 2, _Y),
    "top": glm.angleAxis(math.pi / 2, _X),
    "bottom": glm.angleAxis(-math.pi / 2, _X),
    "iso": glm.angleAxis(math.atan(1 / math.sqrt(2)), _X) * glm.angleAxis(-math.pi / 4, _Y),
}

VIEW_NAMES = tuple(_Y_UP_VIEWS)
#: The first view of every model: elevated three-quarter (iso), from which no face of the
#: box is seen edge-on, so a flat plate or a lying part shows as a surface, not a line.
DEFAULT_VIEW = "iso"
UP_AXES = ("y", "z")


def up_rotation(up: str = "y") -> glm.quat:
    """The rotation that stands a world with the given up axis on the screen's +y."""
    if up not in UP_AXES:
        raise ValueError(f"up axis must be one of {UP_AXES}, got {up!r}")
    return glm.quat() if up == "y" else glm.angleAxis(-math.pi / 2, _X)


def up_vector(up: str = "y") -> glm.vec3:
    """The world's up direction as a vector."""
    return glm.vec3(0.0, 1.0, 0.0) if up == "y" else glm.vec3(0.0, 0.0, 1.0)


def standard_orientation(name: str, up: str = "y") -> glm.quat:
    """The camera orientation of a standard view, e.g. `standard_orientation("top")`."""
    if name not in _Y_UP_VIEWS:
        raise ValueError(f"unknown view {name!r}; choose from {', '.join(VIEW_NAMES)}")
    return glm.normalize(_Y_UP_VIEWS[name] * up_rotation(up))


def resolve_up(option: str, file_up: str = "y") -> str:
    """The up axis for `--up OPTION`: "auto" takes the one the file says it has
    (`Model.up`, from its format or its exporter), else as given."""
    return file_up if option == "auto" else option


def start_camera(
    bounds: Any, view: str = DEFAULT_VIEW, up: str = "y", aspect: float = 1.0
) -> Camera:
    """A standard view that frames `bounds` (the first camera of every window and render)."""
    return Camera(orientation=standard_orientation(view, up)).fit(bounds, aspect=aspect)
