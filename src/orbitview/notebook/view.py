"""What the notebook widget does, without GL or jupyter_rfb: one view of one model.

`NotebookView` is the widget's `ViewerLike` (app/commands.py): the same camera driver, key
table, messages and model session as the window's viewer, fed the browser's events
(`handle_event`, jupyter_rfb's dicts, mapped by `events.py`) and asked for frames
(`frame_image`). It draws through an `OffscreenRenderer` it is given (or anything with
its `set_model`, `set_reduced_model`, `resize`, `render` and `render_depth`), so the
tests drive it with a fake one.

Sizes: `size` is the picture's in device pixels (CSS pixels times `pixel_ratio`, the
page's devicePixelRatio), the camera driver works in device pixels, and the browser's
positions (CSS pixels) are scaled by the ratio on the way in.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from pyglm import glm

from orbitview.app.commands import COMMANDS
from orbitview.app.framebudget import FrameBudget
from orbitview.app.inspect import MeasureMode, PickMode
from orbitview.app.keys import MODIFIER_KEYS, command_for
from orbitview.app.messages import Messages
from orbitview.app.screenshots import save_screenshot, screenshot_path
from orbitview.app.section import SectionMode
from orbitview.app.session import ModelSession
from orbitview.camera.animation import DEFAULT_DURATION
from orbitview.camera.camera import Camera
from orbitview.camera.driver import CameraDriver
from orbitview.camera.inputs import InputAction, MouseButton
from orbitview.camera.views import DEFAULT_VIEW, resolve_up, start_camera
from orbitview.gl.frame import RenderStyle
from orbitview.io.bookmarks import BookmarkFile
from orbitview.io.loader import Model, load
from orbitview.mesh.normals import DEFAULT_CREASE_DEG
from orbitview.notebook.events import button_of, key_of, modifiers_of, wheel_notches

#: Keys that leave a playing tour alone (as in the window).
_KEEP_TOUR = ("tour", "screenshot", "help", "copy camera")


class NotebookView:
    """The camera, the model and the next frame of one notebook widget."""

    def __init__(
        self,
        offscreen: Any,
        size: tuple[int, int],
        *,
        style: RenderStyle | None = None,
        view: str = DEFAULT_VIEW,
        up: str = "auto",
        crease_deg: float = DEFAULT_CREASE_DEG,
        inertia: bool = True,
        transition: float = DEFAULT_DURATION,
        background: bool = False,
        wake: Callable[[], None] | None = None,
        screenshot_dir: Path | None = None,
        units: str | None = None,
    ) -> None:
        self.offscreen = offscreen
        self.size = (max(1, int(size[0])), max(1, int(size[1])))
        self.pixel_ratio = 1.0
        self.style = style or RenderStyle()
        self.auto_point_size = False  # a widget keeps the style it was given
        self.start_view, self.up_option = view, up
        self.crease_deg = crease_deg
        self.screenshot_dir = screenshot_dir or Path.cwd()
        self.messages = Messages()
        self.frame_budget = FrameBudget()
        self.driver = CameraDriver(
            self.size,
            inertia=inertia,
            transition=transition,
            pick=self.pick,
            on_change=self._changed,
        )
        self.session = ModelSession(
            crease_deg,
            background=background,
            wake=wake,
            on_show=self._show,
            on_refined=self._refined,
            on_reduced=self._reduced,
            on_report=lambda line: self.say(line, error=True, echo=False),
            on_skip=self.say,
        )
        # The key table's view of a viewer (commands.ViewerLike):
        self.bookmark_file = BookmarkFile(None)  # bookmarks live as long as the widget
        self.bookmarks: dict[int, Camera] = {}
        self.section = SectionMode()  # K, Shift+K: the plane is the style's
        self.pick_mode, self.measure = PickMode(), MeasureMode(units)  # D, U
        #: The last point a click picked in pick mode (an `app.inspect` Pick), or None.
        self.last_pick = None
        self.clipboard = None  # the page's clipboard is not the kernel's
        self.on_quit: Callable[[], None] = lambda: None  # Q and Esc: a widget stays
        self.dirty = True
        self._kept: Camera | None = None
        self._clock = time.monotonic()

    # --- the model -----------------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        return self.driver.camera

    @camera.setter
    def camera(self, camera: Camera) -> None:
        if not isinstance(camera, Camera):
            raise TypeError(f"camera must be an orbitview Camera, got {type(camera).__name__}")
        self.driver.interrupt_animation()
        self.driver.manipulator.camera = camera
        self.driver.history.push(camera)
        self.dirty = True

    @property
    def model(self) -> Model | None:
        return self.session.model

    def open(self, source: Any, keep_camera: bool = False) -> Model:
        """Show `source` (a path, a trimesh object, a (vertices, faces) pair or a Model),
        read now, so the first frame shows it; its refinements (the reduced level of
        detail, the check for solids) follow in the background. `keep_camera` keeps the
        camera where it is (`load`), else the model's start view frames it."""
        model = source if isinstance(source, Model) else load(source, self.crease_deg)
        self._kept = self.camera if keep_camera and self.model is not None else None
        self.session.show(model)
        return model

    def _show(self, model: Model) -> None:
        self.offscreen.set_model(model, look_for_solids=False)  # the session looks, aside
        up = resolve_up(self.up_option, model.up)
        self.style.up = up
        home = start_camera(model.bounds, self.start_view, up, self.size[0] / self.size[1])
        self.driver.start(home, self.size, model.radius, up, glm.vec3(*model.centre))
        if self._kept is not None:
            self.camera = self._kept
        self.measure.clear()  # its rulers were on the last model
        self.dirty = True

    def _refined(self, _model: Model) -> None:
        self.offscreen.refresh_model()
        self.dirty = True

    def _reduced(self, reduced: Model) -> None:
        self.offscreen.set_reduced_model(reduced)

    def fitted(self, camera: Camera) -> Camera:
        """`camera` moved to frame the model (no model, no change)."""
        if self.model is None:
            return camera
        return camera.fit(self.model.bounds, aspect=self.size[0] / self.size[1])

    def step_file(self, direction: int) -> bool:
        return self.session.step_file(direction)

    def pick(self, x: float, y: float) -> glm.vec3 | None:
        """The world point drawn at device pixel (x, y), top-left origin, or None: the
        depth of one full view, the point at that depth on the pixel's ray."""
        width, height = self.size
        px, py = int(x), int(y)
        if self.model is None or not (0 <= px < width and 0 <= py < height):
            return None
        self._draw_at(self.size)
        depth = float(self.offscreen.render_depth(self.camera)[py, px])
        if depth == 0.0:  # nothing drawn there
            return None
        near = self.camera.unproject(px + 0.5, py + 0.5, 0.0, self.size)
        far = self.camera.unproject(px + 0.5, py + 0.5, 1.0, self.size)
        if near is None or far is None:
            return None
        d_near, d_far = self.camera.depth_of(near), self.camera.depth_of(far)
        return near + (far - near) * ((depth - d_near) / (d_far - d_near))

    # --- what the user is told -------------------------------------------------------
    def say(self, text: str, error: bool = False, echo: bool = False) -> None:
        """One line over the picture (in a notebook nothing goes to the terminal)."""
        self.messages.say(text, error, echo)
        self.dirty = True

    def toggle_help(self) -> None:
        self.messages.toggle_help()
        self.dirty = True

    def screenshot(self, path: Path | None = None) -> Path | None:
        """P: the view as a PNG in the screenshot folder (the kernel's working folder)."""
        return save_screenshot(
            self.snapshot, path or screenshot_path(self.screenshot_dir), self.say
        )

    # --- events ----------------------------------------------------------------------
    def handle_event(self, event: dict[str, Any]) -> None:
        """One jupyter_rfb event (a dict with its `type`); sets `dirty` when it changes the
        picture. Times are the page's (seconds, `timestamp`): the drags' speeds and the
        double-click are measured in the clock the events were made by. A drag starts at
        the press (the page reports where it was; a window's first move after it is its
        start, the same point a moment later)."""
        kind = event.get("type") or event.get("event_type")
        now = float(event.get("timestamp", event.get("time_stamp", 0.0)))
        mods = int(modifiers_of(event.get("modifiers", ())))
        if kind == "resize":
            self.resize(event)
        elif kind in ("pointer_down", "pointer_up"):
            button = button_of(event.get("button", 0))
            self.driver.set_modifiers(mods)
            self._cursor(event, now)
            if button is not None:
                action = InputAction.PRESS if kind == "pointer_down" else InputAction.RELEASE
                pressed = action == InputAction.PRESS
                section = self.section
                if section.press(self, button, mods) if pressed else section.release(self):
                    self.dirty = True  # Alt+left drag moves the section plane, not the camera
                    return
                if button == MouseButton.LEFT and pressed:
                    self._inspect_click()
                self.driver.mouse_button(button, action, mods, now)
                if action == InputAction.PRESS:  # the drag starts where the button went down
                    self._cursor(event, now)
        elif kind == "pointer_move":
            if self.section.moved(self, float(event.get("y", 0.0)) * self.pixel_ratio):
                self.dirty = True
                return
            self._cursor(event, now)
            if self.pick_mode.on:
                self.pick_mode.moved(*self.driver.cursor)
                self.dirty = True
        elif kind == "wheel":
            self._cursor(event, now)
            notches = wheel_notches(event.get("dy", 0.0))
            if self.section.wheel(self, notches, mods):
                self.dirty = True  # Alt+wheel moves the section plane
            else:
                self.driver.scroll(0.0, notches, mods)
        elif kind == "key_down":
            self.key(event.get("key", ""), mods)
        elif kind == "key_up":
            self.driver.set_modifiers(mods)
        # double_click: the camera driver finds it in the presses, as in the window
        if self.driver.manipulator.take_changed():
            self.dirty = True

    def _inspect_click(self) -> None:
        """A left click in pick mode says the point (a notebook has no clipboard of the
        kernel's: the line is shown and kept in `last_pick`); in measure mode it picks
        a ruler's next point."""
        if self.pick_mode.on:
            pick = self.pick_mode.current(self)
            self.last_pick = pick
            if pick is not None:
                self.say(f"picked: {pick.text()}")
        if self.measure.on:
            self.measure.click(self, *self.driver.cursor)
        self.dirty = True

    # The parts `app.inspect` reads of a viewer (as the window's has them):
    @property
    def framebuffer_size(self) -> tuple[int, int]:
        return self.size

    @property
    def renderer(self) -> Any:
        return self.offscreen.renderer

    def _cursor(self, event: dict[str, Any], now: float) -> None:
        ratio = self.pixel_ratio
        x, y = float(event.get("x", 0.0)) * ratio, float(event.get("y", 0.0)) * ratio
        self.driver.cursor_pos(x, y, now)

    def key(self, name: str, mods: int) -> None:
        """A key pressed: its command from the key table, run on this view."""
        code = key_of(name)
        self.driver.set_modifiers(mods)
        if code is None or code in MODIFIER_KEYS:
            return
        command = command_for(code, mods)
        if command not in _KEEP_TOUR:
            self.driver.stop_tour()  # any input stops the tour
        if command is not None:
            COMMANDS[command](self)
            self.dirty = True

    def resize(self, event: dict[str, Any]) -> None:
        """The widget's new size: the picture in device pixels, sharp on HiDPI screens."""
        width = int(event.get("pwidth") or 0)
        height = int(event.get("pheight") or 0)
        if width <= 0 or height <= 0:
            return
        ratio = float(event.get("ratio") or event.get("pixel_ratio") or 1.0)
        if ((width, height), ratio) == (self.size, self.pixel_ratio):
            return  # the size it has (the page's first report, most often)
        self.pixel_ratio = ratio
        self.style.ui_scale = ratio
        self.size = (width, height)
        self.driver.resize(width, height)
        self._draw_at(self.size)
        self.dirty = True

    def _changed(self) -> None:
        self.dirty = True

    # --- time and frames ---------------------------------------------------------------
    @property
    def animating(self) -> bool:
        """Frames come without input: a jump, the tour, a spin, a message fading out."""
        return self.driver.animating or self.messages.fading()

    @property
    def moving(self) -> bool:
        return self.driver.interacting or self.driver.animating

    def advance(self, now: float | None = None) -> bool:
        """Move the animations on to `now` (time.monotonic()); True when a frame is due."""
        now = time.monotonic() if now is None else now
        dt, self._clock = max(0.0, now - self._clock), now
        if self.session.collect():
            self.dirty = True
        if self.frame_budget.came_to_rest(self.moving):
            self.dirty = True
        if self.driver.advance(dt):
            self.dirty = True
        if self.messages.fading() or self.messages.expire():
            self.dirty = True
        return self.dirty

    def frame_image(self) -> np.ndarray:
        """The next frame: while moving, and when full frames are slow, the reduced level
        of detail without anti-aliasing, at half the size (`FrameBudget`): the page
        stretches it to the widget, and the drawing, the read-back, the JPEG and the
        page's decoding each cost a quarter; else in full."""
        picked = self.pick_mode.panels(self) if self.pick_mode.on else []  # at full size
        panels = picked + self.messages.panels(axes=self.style.show_axes)
        rulers = self.measure.drawn(self.model) if self.measure.rulers else ()
        fast = self.frame_budget.fast(self.moving)
        style = self.style
        if fast:
            self._draw_at(moving_size(self.size))
            style = replace(style, ui_scale=style.ui_scale / 2, point_size=style.point_size / 2)
        else:
            self._draw_at(self.size)
        started = time.perf_counter()
        image = self.offscreen.render(
            self.camera, style, panels=panels, reduced_detail=fast, fast=fast, rulers=rulers
        )
        self.frame_budget.drawn(time.perf_counter() - started, fast)
        self.dirty = False
        return image

    def _draw_at(self, size: tuple[int, int]) -> None:
        """The renderer's size for the next picture (its framebuffers follow, made anew
        only when it changes: when a drag starts or ends)."""
        if self.offscreen.size != size:
            self.offscreen.resize(size)

    def snapshot(self) -> np.ndarray:
        """The view in full, as (height, width, 3) uint8: no message, no help."""
        self._draw_at(self.size)
        return self.offscreen.render(self.camera, replace(self.style))

    def release(self) -> None:
        self.session.release()


def moving_size(size: tuple[int, int]) -> tuple[int, int]:
    """The size of a moving frame: half the widget's, each side (at least one pixel)."""
    return max(1, (size[0] + 1) // 2), max(1, (size[1] + 1) // 2)
