"""orbitview: a fast, solid 3D mesh viewer with a quaternion trackball and headless EGL rendering.

Imports are lazy so that `import orbitview` (and the CLI's start-up) stays cheap: the
heavy modules (trimesh, moderngl) load only when a name that needs them is used.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "Camera": "orbitview.camera.camera",
    "CameraManipulator": "orbitview.camera.manipulator",
    "Renderer": "orbitview.gl.renderer",
    "OffscreenRenderer": "orbitview.gl.offscreen",
    "render": "orbitview.gl.offscreen",
    "load": "orbitview.io.loader",
    "show": "orbitview.app.window",
    "slerp": "orbitview.camera.rotation",
    "squad": "orbitview.camera.rotation",
    "SquadPath": "orbitview.camera.rotation",
}

#: Modules users reached as `orbitview.NAME` before the layers were subpackages.
_MODULES = {"rotation": "orbitview.camera.rotation", "views": "orbitview.camera.views"}

__all__ = ["__version__", *_EXPORTS, *_MODULES]


def __getattr__(name: str) -> Any:
    if name in _MODULES:
        return import_module(_MODULES[name])
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'orbitview' has no attribute {name!r}")
    return getattr(import_module(module), name)
