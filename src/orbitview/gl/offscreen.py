"""Rendering without a window: an anti-aliased target on an EGL context, pixels as numpy.

`OffscreenRenderer` keeps its context, framebuffers and uploaded model between calls, so
rendering many views of one mesh costs one draw and one read-back each. From the second
view of a model on, closed meshes are drawn without their hidden back faces (a check that
costs more than it saves for a single picture of a big mesh). `render_depth` and
`render_mask` give the same view's depth and coverage, per output pixel, for datasets.
"""

from __future__ import annotations

import contextlib
import threading
import weakref
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from orbitview.camera.camera import Camera
from orbitview.camera.views import start_camera
from orbitview.gl.context import create_context
from orbitview.gl.frame import ColorBar, Frame, RenderStyle, Ruler, TextPanel
from orbitview.gl.renderer import Renderer
from orbitview.gl.target import AUTO, OffscreenTarget
from orbitview.io.loader import Model, load
from orbitview.mesh.closed import find_solids

DEFAULT_SIZE = (1280, 720)


#: One lock for every offscreen GL call and context creation: calls from several threads
#: (each with its own renderer and context) take turns.
_GL_LOCK = threading.RLock()


class OffscreenRenderer:
    """A reusable headless renderer: `set_model` once, `render(camera)` many times.

    A renderer belongs to the thread that made it (its context is current there); a call
    from another thread is a clear RuntimeError: make one renderer per thread (calls of
    several take turns). `close()` (or `with`) frees its GL objects and context at once;
    one that is never closed frees them when it is collected.
    """

    def __init__(
        self,
        size: tuple[int, int] = DEFAULT_SIZE,
        ctx: moderngl.Context | None = None,
        antialias: str = AUTO,
    ) -> None:
        self._owns_context = ctx is None
        self._thread = threading.get_ident()
        with _GL_LOCK:
            _free_collected()
            self.ctx = ctx if ctx is not None else create_context()
        try:
            self.renderer = Renderer(self.ctx)
            self.target = OffscreenTarget(self.ctx, size, antialias)
        except BaseException:
            if self._owns_context:
                self.ctx.release()
            raise
        self._depth = _DepthTarget(self.ctx)
        #: How `render` draws unless a call says otherwise.
        self.style = RenderStyle()
        #: Views drawn of the current model, and whether its solids are still to look for.
        self._views_drawn, self._solids_wanted = 0, False
        self._closed = False
        self._finalizer = weakref.finalize(
            self,
            _collected,
            self.target,
            self._depth,
            self.renderer,
            self.ctx,
            self._owns_context,
            self._thread,
        )

    @property
    def size(self) -> tuple[int, int]:
        return self.target.size

    @property
    def model(self) -> Model | None:
        return self.renderer.model

    def resize(self, size: tuple[int, int]) -> None:
        with self._current():
            self.target.resize(size)

    def set_model(
        self, model: Model | Any, let_go: bool = False, look_for_solids: bool = True
    ) -> Model:
        """Upload a `Model` (or anything `load` takes); returns the Model. `let_go`
        empties its arrays as they are uploaded, for one picture of a big mesh (its
        solids are never looked for: that needs the arrays). `look_for_solids=False`:
        the caller looks for them itself (the notebook's session, in the background,
        so that the second frame is not held up by the check)."""
        if not isinstance(model, Model):
            model = load(model)
        for primitive in model.primitives:
            primitive.solid = None  # it may have been edited since it was last looked at
        with self._current():
            self.renderer.set_model(model, let_go)
            # views drawn of it so far; past the second, solids are not looked for
            self._views_drawn, self._solids_wanted = 0, look_for_solids and not let_go
        return model

    def refresh_model(self) -> None:
        """Upload the current model's primitives again, after their normals were refined
        in place (`ModelSession`): the same geometry, so the camera stays."""
        with self._current():
            self.renderer.refresh_model()

    def set_reduced_model(self, reduced: Model | None) -> None:
        """The current model's reduced level of detail, drawn by `reduced_detail` frames."""
        with self._current():
            self.renderer.set_reduced_model(reduced)

    def default_camera(self) -> Camera:
        """The camera that frames the current model: the standard first view (iso)."""
        if self.model is None:
            return Camera()
        return start_camera(self.model.bounds, aspect=self.size[0] / self.size[1])

    def render(
        self,
        camera: Camera | str | None = None,
        style: RenderStyle | None = None,
        *,
        panels: Sequence[TextPanel] = (),
        reduced_detail: bool = False,
        fast: bool = False,
        rulers: Sequence[Ruler] = (),
        colorbar: ColorBar | None = None,
    ) -> np.ndarray:
        """One picture, shape (height, width, 3) uint8, first row at the top. `camera` may
        be a standard view's name ('front', 'iso', ...) framing the model; `style`
        defaults to `self.style`; `panels` are text drawn over the picture, last;
        `reduced_detail` draws the level of detail the window shows while moving, `fast`
        without anti-aliasing, as the window's moving frames are; `rulers` are measure
        mode's (`gl.frame.Ruler`), drawn over the model; `colorbar` draws the distance
        heatmap's scale."""
        camera = _as_camera(camera, self) if camera is not None else self.default_camera()
        style = self.style if style is None else style
        frame = Frame(camera, style, tuple(panels), reduced_detail, tuple(rulers), colorbar)
        with self._current():
            self._look_for_solids()
            self.target.draw(self.renderer, frame, fast=fast)
            return self.target.read()

    def render_depth(self, camera: Camera | str | None = None) -> np.ndarray:
        """The view `render(camera)` shows, as depth: shape (height, width) float32, first
        row at the top. Each value is the eye-space distance of the model's nearest surface
        at the pixel's centre, along the view axis (not along the ray), in the model's
        units; 0.0 where no model is. Only the model (surfaces, lines, points at their
        size) is drawn: no background, grid, axes or text, and no anti-aliasing, so an
        edge pixel is the model's or the background's, never a blend. An orthographic
        camera sees behind its eye point too: a surface there has a negative depth.
        One draw at output size, into a framebuffer kept between calls."""
        return self.render_depth_and_mask(camera)[0]

    def render_mask(self, camera: Camera | str | None = None) -> np.ndarray:
        """Where the model is in `render(camera)`'s view: shape (height, width) bool, first
        row at the top, True on the pixels whose centre the model covers (the same
        pixels as `render_depth`'s non-zero ones, unless an orthographic eye sits inside
        the model). One draw, like `render_depth`."""
        camera = _as_camera(camera, self) if camera is not None else self.default_camera()
        with self._current():
            return self._draw_depth(camera) < 1.0

    def render_depth_and_mask(
        self, camera: Camera | str | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """`render_depth` and `render_mask` of one view from the same single draw."""
        camera = _as_camera(camera, self) if camera is not None else self.default_camera()
        with self._current():
            buffer = self._draw_depth(camera)
        covered = buffer < 1.0
        near, far = self.renderer.clip_planes(camera)
        projection = camera.projection_matrix(self.size[0] / self.size[1], near, far)
        depth = np.zeros(buffer.shape, dtype=np.float32)
        depth[covered] = _eye_depth(buffer[covered], projection)
        return depth, covered

    def _draw_depth(self, camera: Camera) -> np.ndarray:
        """The depth buffer (0..1, 1 = nothing) of the model alone, top row first."""
        framebuffer = self._depth.framebuffer(self.size)
        frame = Frame(camera, self.style).model_only()
        self.renderer.render(frame, framebuffer, self.size, background=False)
        data = framebuffer.read(components=1, attachment=-1, dtype="f4")
        width, height = self.size
        return np.frombuffer(data, dtype=np.float32).reshape(height, width)[::-1].copy()

    @contextlib.contextmanager
    def _current(self) -> Iterator[None]:
        """Its turn at the GL: the lock, and its own context made current and left so
        (another renderer may have made theirs current since; a context the caller passed
        in is theirs to make current)."""
        with _GL_LOCK:
            if self._closed:
                raise RuntimeError("this OffscreenRenderer is closed; make a new one")
            if threading.get_ident() != self._thread:
                raise RuntimeError(
                    "an OffscreenRenderer is used by the thread that made it; make one "
                    "per thread (orbitview.render does)"
                )
            _free_collected()
            if self._owns_context:
                self.ctx.__enter__()
            yield

    def _look_for_solids(self) -> None:
        """On the second view of a model, find its closed meshes (see closed.py)."""
        self._views_drawn += 1
        if self._views_drawn == 2 and self._solids_wanted and self.model is not None:
            find_solids(self.model)

    def close(self) -> None:
        """Free the GL objects (and the context, if it made it); closing twice is fine."""
        with _GL_LOCK:
            if not self._closed:
                self._closed = True
                parts = self._finalizer.detach()
                if parts is not None:
                    _release_gl(*parts[2])

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


class _DepthTarget:
    """A depth-only framebuffer of the output size (no colour, no multisampling), made on
    first use and remade when the size changes."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self._objects: tuple[moderngl.Framebuffer, moderngl.Renderbuffer] | None = None

    def framebuffer(self, size: tuple[int, int]) -> moderngl.Framebuffer:
        if self._objects is not None and self._objects[0].size != tuple(size):
            self.release()
        if self._objects is None:
            depth = self.ctx.depth_renderbuffer(size)
            self._objects = (self.ctx.framebuffer(depth_attachment=depth), depth)
        return self._objects[0]

    def release(self) -> None:
        if self._objects is not None:
            for obj in self._objects:
                obj.release()
            self._objects = None


def _eye_depth(buffer: np.ndarray, projection: Any) -> np.ndarray:
    """Depth-buffer values (0..1) -> distance in front of the eye along the view axis,
    by inverting `projection`'s z row (perspective or orthographic alike), in float64."""
    z_z, z_w = float(projection[2][2]), float(projection[3][2])  # glm: [column][row]
    w_z, w_w = float(projection[2][3]), float(projection[3][3])
    ndc = 2.0 * buffer.astype(np.float64) - 1.0
    # The eye point (0, 0, -d, 1) has clip z = -z_z d + z_w, clip w = -w_z d + w_w, and
    # ndc = z / w; solved for d.
    return (z_w - ndc * w_w) / (z_z - ndc * w_z)


def _release_gl(
    target: OffscreenTarget,
    depth: _DepthTarget,
    renderer: Renderer,
    ctx: moderngl.Context,
    owns_context: bool,
    thread: int,
) -> None:
    """Free a renderer's GL objects, then its context if it made it (collected on another
    thread, its own context is released whole)."""
    with _GL_LOCK:
        if threading.get_ident() == thread:
            if owns_context:
                ctx.__enter__()
            target.close()
            depth.release()
            renderer.release()
        if owns_context:
            ctx.release()


#: Renderers collected without `close()`, freed at the next renderer's turn at the GL: a
#: collection can come in the middle of another renderer's frame, which must go on in its
#: own context (freeing them there would make theirs current under it: a crash).
_COLLECTED: list[tuple[Any, ...]] = []


def _collected(*parts: Any) -> None:
    with _GL_LOCK:
        _COLLECTED.append(parts)


def _free_collected() -> None:
    """Free what `_collected` put aside (under the lock, before a renderer's GL calls)."""
    while _COLLECTED:
        _release_gl(*_COLLECTED.pop())


def _as_camera(camera: Any, offscreen: OffscreenRenderer) -> Camera:
    """A Camera, or a standard view's name ('front', 'iso', ...) framing the model."""
    if isinstance(camera, Camera):
        return camera
    if isinstance(camera, str):
        return _view_camera(camera, offscreen)
    raise TypeError(
        f"camera must be an orbitview Camera or a standard view's name such as 'iso', "
        f"got {type(camera).__name__}"
    )


class _Shared(threading.local):
    """`render()`'s renderer, one per thread: (renderer, (key, source) of its mesh). The
    source itself is kept so that its id cannot be reused while the key names it."""

    renderer: OffscreenRenderer | None = None
    source: tuple[tuple, Any] | None = None


_shared = _Shared()


def render(
    mesh_or_path: Any,
    camera: Camera | str | None = None,
    size: tuple[int, int] = DEFAULT_SIZE,
    style: RenderStyle | None = None,
) -> np.ndarray:
    """One headless picture of a mesh file, trimesh object, (vertices, faces) or Model.

    Returns (height, width, 3) uint8. `camera` may be a standard view's name ('iso').
    Each thread gets its own EGL context, made on its first call and kept; so is the
    uploaded mesh while the calls pass the same one (the same file, unchanged;
    the same trimesh object, unedited; the same Model), so a loop of `render(mesh, camera)`
    costs a draw a view, like `OffscreenRenderer`.
    """
    with _GL_LOCK:  # a renderer per thread; calls from several threads take turns
        if _shared.renderer is None:
            _shared.renderer = OffscreenRenderer(size)
        offscreen = _shared.renderer
        offscreen.resize(size)
        offscreen.style = style if style is not None else RenderStyle()
        key = _source_key(mesh_or_path)
        if key is None or _shared.source is None or _shared.source[0] != key:
            _shared.source = None
            offscreen.set_model(mesh_or_path)
            _shared.source = None if key is None else (key, mesh_or_path)
        return offscreen.render(camera)


def _view_camera(name: str, offscreen: OffscreenRenderer) -> Camera:
    """The standard view `name`, framing the current model."""
    from orbitview.camera.views import VIEW_NAMES

    if name not in VIEW_NAMES:
        raise ValueError(f"unknown view {name!r}: choose from {', '.join(VIEW_NAMES)}")
    bounds = offscreen.model.bounds if offscreen.model is not None else [[-1] * 3, [1] * 3]
    return start_camera(bounds, name, aspect=offscreen.size[0] / offscreen.size[1])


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
