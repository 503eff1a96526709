"""Rendering without a window: an anti-aliased target on an EGL context, pixels as numpy.

`OffscreenRenderer` keeps its context, framebuffers and uploaded model between calls, so
rendering many views of one mesh costs one draw and one read-back each. From the second
view of a model on, closed meshes are drawn without their hidden back faces (a check that
costs more than it saves for a single picture of a big mesh).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from orbitview.camera.camera import Camera
from orbitview.camera.views import start_camera
from orbitview.gl.context import create_context
from orbitview.gl.renderer import Renderer, RenderStyle
from orbitview.gl.target import AUTO, OffscreenTarget
from orbitview.io.loader import Model, load
from orbitview.mesh.closed import find_solids

DEFAULT_SIZE = (1280, 720)


class OffscreenRenderer:
    """A reusable headless renderer: `set_model` once, `render(camera)` many times."""

    def __init__(
        self,
        size: tuple[int, int] = DEFAULT_SIZE,
        ctx: moderngl.Context | None = None,
        antialias: str = AUTO,
    ) -> None:
        self._owns_context = ctx is None
        self.ctx = ctx if ctx is not None else create_context()
        try:
            self.renderer = Renderer(self.ctx)
            self.target = OffscreenTarget(self.ctx, size, antialias)
        except BaseException:
            if self._owns_context:
                self.ctx.release()
            raise
        self._model_seen = (0, 0)  # (id of the model last drawn, views drawn of it)

    @property
    def size(self) -> tuple[int, int]:
        return self.target.size

    @property
    def style(self) -> RenderStyle:
        return self.renderer.style

    @style.setter
    def style(self, style: RenderStyle) -> None:
        self.renderer.style = style

    @property
    def model(self) -> Model | None:
        return self.renderer.model

    def resize(self, size: tuple[int, int]) -> None:
        self._make_current()
        self.target.resize(size)

    def set_model(self, model: Model | Any) -> Model:
        """Upload a `Model` (or anything `load` takes); returns the Model."""
        if not isinstance(model, Model):
            model = load(model)
        for primitive in model.primitives:
            primitive.solid = None  # it may have been edited since it was last looked at
        self._make_current()
        self.renderer.set_model(model)
        self._model_seen = (id(model), 0)
        return model

    def default_camera(self) -> Camera:
        """The camera that frames the current model, looking along -z."""
        if self.model is None:
            return Camera()
        return start_camera(self.model.bounds, aspect=self.size[0] / self.size[1])

    def render(self, camera: Camera | None = None) -> np.ndarray:
        """One picture, shape (height, width, 3) uint8, first row at the top."""
        camera = camera if camera is not None else self.default_camera()
        self._look_for_solids()
        self._make_current()
        self.target.draw(self.renderer, camera)
        return self.target.read()

    def _make_current(self) -> None:
        """Make its own context current, and leave it so (as after creating it): another
        OffscreenRenderer, or the one behind `render()`, may have made theirs current
        since. moderngl does this on `with ctx:`, whose exit would leave none current. A
        context the caller passed in is theirs to make current."""
        if self._owns_context:
            self.ctx.__enter__()

    def _look_for_solids(self) -> None:
        """On the second view of a model, find its closed meshes (see closed.py)."""
        model_id, views = self._model_seen
        views = views + 1 if model_id == id(self.model) else 1
        self._model_seen = (id(self.model), views)
        if views == 2 and self.model is not None:
            find_solids(self.model)

    def release(self) -> None:
        self._make_current()
        self.target.close()
        self.renderer.release()
        if self._owns_context:
            self.ctx.release()

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *_: object) -> None:
        self.release()


_shared: OffscreenRenderer | None = None
#: (key, source) of what `_shared` holds: the source itself is kept so that its id cannot
#: be reused by another object while the key names it.
_shared_source: tuple[tuple, Any] | None = None


def render(
    mesh_or_path: Any,
    camera: Camera | None = None,
    size: tuple[int, int] = DEFAULT_SIZE,
    style: RenderStyle | None = None,
) -> np.ndarray:
    """One headless picture of a mesh file, trimesh object, (vertices, faces) or Model.

    Returns (height, width, 3) uint8. The EGL context is made on the first call and kept;
    so is the uploaded mesh while the calls pass the same one (the same file, unchanged;
    the same trimesh object, unedited; the same Model), so a loop of `render(mesh, camera)`
    costs a draw a view, like `OffscreenRenderer`.
    """
    global _shared, _shared_source
    if _shared is None:
        _shared = OffscreenRenderer(size)
    _shared.resize(size)
    _shared.style = style if style is not None else RenderStyle()
    key = _source_key(mesh_or_path)
    if key is None or _shared_source is None or _shared_source[0] != key:
        _shared_source = None
        _shared.set_model(mesh_or_path)
        _shared_source = None if key is None else (key, mesh_or_path)
    return _shared.render(camera)


def _source_key(source: Any) -> tuple | None:
    """What tells `source` apart from the next call's, or None when nothing can (upload
    it again): a file by its path, size and time; a trimesh object by identity and its
    content hash (trimesh keeps it, invalidated by edits); a Model by identity."""
    if isinstance(source, (str, Path)):
        try:
            stat = Path(source).stat()
        except OSError:
            return None  # load() says what is wrong
        return ("file", str(Path(source).resolve()), stat.st_size, stat.st_mtime_ns)
    if isinstance(source, Model):
        return ("model", id(source))
    if type(source).__module__.startswith("trimesh"):
        return ("trimesh", id(source), hash(source))
    return None
