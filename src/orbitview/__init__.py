"""orbitview: a fast, solid 3D mesh viewer with a quaternion trackball and headless EGL rendering.

Imports are lazy so that `import orbitview` (and the CLI's start-up) stays cheap: the
heavy modules (trimesh, moderngl) load only when a name that needs them is used. Every
name here is listed in docs/python.md ("From Python").
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "Camera": "orbitview.camera.camera",
    "CameraManipulator": "orbitview.camera.manipulator",
    "slerp": "orbitview.camera.rotation",
    "squad": "orbitview.camera.rotation",
    "SquadPath": "orbitview.camera.rotation",
    "Model": "orbitview.mesh.model",
    "load": "orbitview.io.loader",
    "RenderStyle": "orbitview.gl.frame",
    "Renderer": "orbitview.gl.renderer",
    "OffscreenRenderer": "orbitview.gl.offscreen",
    "render": "orbitview.gl.offscreen",
    "render_dataset": "orbitview.dataset.render",
    "DatasetConfig": "orbitview.dataset.config",
    "DatasetProgress": "orbitview.dataset.batch",
    "DatasetTally": "orbitview.dataset.batch",
    "show": "orbitview.notebook.inline",  # the widget under a kernel, else the window
    "Viewer": "orbitview.notebook.widget",  # NotebookViewer, the notebook widget
    "OrbitviewError": "orbitview.errors",
    "LoadError": "orbitview.errors",
    "ContextError": "orbitview.errors",
    "bundled_model": "orbitview.gl.resources",  # the examples' model, in every install
}

__all__ = ["__version__", *_EXPORTS]


#: Public names that are another name in their module.
_RENAMED = {"Viewer": "NotebookViewer", "bundled_model": "default_model_path"}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'orbitview' has no attribute {name!r}")
    return getattr(import_module(module), _RENAMED.get(name, name))


def __dir__() -> list[str]:
    """The public names, though none is imported yet, so that tab completion and `dir()`
    find them (the module's own namespace holds only its helpers until a name is used)."""
    return sorted({*__all__, *(name for name in globals() if name.startswith("__"))})
