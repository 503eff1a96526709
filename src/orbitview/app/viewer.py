"""What the interactive window does, without knowing it is a GLFW window.

`Viewer` owns the renderer, the manipulator, the list of files and the toggles; the window
module feeds it GLFW-shaped events and a clock and shows the frames it draws. Keeping this
free of glfw lets the tests drive it with the same codes a real window sends.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import moderngl
import numpy as np
from pyglm import glm

from orbitview.app import keys
from orbitview.app.background import BackgroundWork
from orbitview.app.commands import COMMANDS
from orbitview.app.filelist import FileList
from orbitview.camera.animation import DEFAULT_DURATION, CameraTransition
from orbitview.camera.camera import Camera
from orbitview.camera.history import CameraHistory
from orbitview.camera.manipulator import (
    LEFT,
    MIDDLE,
    PRESS,
    RELEASE,
    RIGHT,
    Action,
    CameraManipulator,
)
from orbitview.camera.views import (
    DEFAULT_VIEW,
    resolve_up,
    standard_orientation,
    start_camera,
    up_rotation,
)
from orbitview.errors import print_error, warn
from orbitview.gl.renderer import Renderer, RenderStyle
from orbitview.gl.target import OffscreenTarget
from orbitview.gl.text import FADE_SECONDS, MESSAGE_SECONDS, TextPanel, message_alpha
from orbitview.io.bookmarks import BookmarkFile
from orbitview.io.headers import MAX_UNPACKED_BYTES
from orbitview.io.image import save_png
from orbitview.io.loader import Model
from orbitview.io.timelimit import DEFAULT_LOAD_TIMEOUT
from orbitview.mesh.closed import find_solids
from orbitview.mesh.lod import needs_lod, reduce_model
from orbitview.mesh.model import INWARD, OUTWARD
from orbitview.mesh.normals import DEFAULT_CREASE_DEG
from orbitview.mesh.surface import with_crease

#: Seconds a full-quality frame may take before moving frames are drawn the fast way.
FAST_FRAME_BUDGET = 1.0 / 30.0
DOUBLE_CLICK_SECONDS = 0.35
DOUBLE_CLICK_PIXELS = 5.0
#: Keys that leave a playing tour alone (T itself toggles it); every other input stops it.
_KEEP_TOUR = ("tour", "screenshot", "help", "copy camera")


class Viewer:
    """The viewer's state and behaviour; `draw` renders into the caller's framebuffer."""

    def __init__(
        self,
        ctx: moderngl.Context,
        framebuffer_size: tuple[int, int],
        window_size: tuple[int, int] | None = None,
        *,
        style: RenderStyle | None = None,
        view: str = DEFAULT_VIEW,
        up: str = "auto",
        crease_deg: float = DEFAULT_CREASE_DEG,
        inertia: bool = True,
        transition: float = DEFAULT_DURATION,
        screenshot_dir: Path | None = None,
        clipboard: tuple[Callable[[], str | None], Callable[[str], None]] | None = None,
        on_quit: Callable[[], None] | None = None,
        views_file: Path | None = None,
        background: bool = False,
        wake: Callable[[], None] | None = None,
        load_timeout: float = DEFAULT_LOAD_TIMEOUT,
        max_unpacked: int | None = MAX_UNPACKED_BYTES,
    ) -> None:
        self.ctx = ctx
        self.renderer = Renderer(ctx)
        self.renderer.style = style or RenderStyle()
        self.framebuffer_size = _at_least_one(framebuffer_size)
        self.target = OffscreenTarget(ctx, self.framebuffer_size)
        self.window_size = _at_least_one(window_size or framebuffer_size)
        self._update_ui_scale()
        self.start_view, self.up_option = view, up
        self.crease_deg = crease_deg
        self.transition_seconds = transition
        self.screenshot_dir = screenshot_dir or Path.cwd()
        self.clipboard = clipboard
        self.on_quit = on_quit or (lambda: None)
        self.work = BackgroundWork(wake) if background else None
        self.file_list = FileList(
            crease_deg,
            self.set_model,
            self.work,
            load_timeout=load_timeout,
            max_unpacked=max_unpacked,
            on_report=lambda line: self.say(line, error=True, echo=False),
        )
        self.model: Model | None = None
        #: The line last said to the user, and when (monotonic): shown over the picture
        #: until it has faded (see `say`).
        self.message: tuple[str, float] | None = None
        self.help_shown = False
        self._summary = ""
        self.up = "y"
        self.manipulator = CameraManipulator(
            Camera(), *self.framebuffer_size, inertia_enabled=inertia
        )
        self.history = CameraHistory(self.manipulator.camera)
        self.transition: CameraTransition | None = None
        self.transition_clock = 0.0
        self.bookmark_file = BookmarkFile(views_file)
        self.bookmarks: dict[int, Camera] = self.bookmark_file.load()
        self.tour = None
        self.snap = False
        self.dirty = True
        self.last_frame_seconds = 0.0
        self._full_frame_seconds = 0.0
        self.frame_log: Any = None
        self._last_frame_fast = False
        self.interacting = False
        self._last_click: tuple[float, float, float] | None = None
        self._cursor = (0.0, 0.0)
        self.commands = COMMANDS

    # --- files -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.model.name if self.model is not None else "no model"

    @property
    def files(self) -> list[Any]:
        return self.file_list.files

    @property
    def index(self) -> int:
        return self.file_list.index

    def open_files(self, sources: list[Any]) -> bool:
        """Add files (or meshes) and show the first that loads; bad ones are reported and
        dropped, and the model on screen stays when none loads (a bad dropped file)."""
        return self.file_list.open(sources)

    def step_file(self, direction: int) -> bool:
        """Show the next (+1) or previous (-1) file, skipping (and reporting) bad ones."""
        return self.file_list.step(direction)

    def set_model(self, model: Model, source: Any = None) -> None:
        self.model = model
        self._summary = model.summary()
        self.renderer.set_model(model)
        self.up = resolve_up(self.up_option, model.up)
        self.renderer.style.up = self.up
        width, height = self.framebuffer_size
        home = start_camera(model.bounds, self.start_view, self.up, width / height)
        inertia = self.manipulator.inertia_enabled
        mode = self.manipulator.mode
        self.manipulator = CameraManipulator(
            home,
            *self.framebuffer_size,
            scene_radius=model.radius,
            mode=mode,
            inertia_enabled=inertia,
            up_rotation=up_rotation(self.up),
        )
        self.history = CameraHistory(home)
        self.transition = None
        self.tour = None
        self.dirty = True
        self.log(f"model {model.triangle_count}")
        if model.pending_crease_deg is None:
            self._build_reduced_detail(model)
            self._look_for_solids(model)
        self._refine_normals(model)  # else first: then the reduced detail and the solids

    def _refine_normals(self, model: Model) -> None:
        """A quick first version of a big file (its triangles as read, faceted) gets its
        weld and crease normals in the background; the refined picture replaces it in
        place (same bounds: the camera stays), and its reduced detail and the check for
        solids follow."""
        crease = model.pending_crease_deg
        if crease is None:
            return

        def ready(primitives: list) -> None:
            for new, old in zip(primitives, model.primitives, strict=False):
                new.solid = old.solid if new.solid is None else new.solid
            model.primitives = primitives
            model.pending_crease_deg = None
            self.renderer.refresh_model()
            self.dirty = True
            self.log("crease-normals")
            self._build_reduced_detail(model)  # dragging needs it more than culling
            self._look_for_solids(model)

        self._refine(
            model,
            lambda: [with_crease(p, crease) for p in model.primitives],
            ready,
            "the model stays faceted",
        )

    def _build_reduced_detail(self, model: Model) -> None:
        """Big models get a simplified copy for moving frames, built in the background."""
        if not needs_lod(model):
            return

        def build() -> Model:
            reduced = reduce_model(model, crease_deg=self.crease_deg)
            find_solids(reduced)
            return reduced

        def ready(reduced: Model) -> None:
            self.renderer.set_reduced_model(reduced)
            self.log(f"reduced-detail {reduced.count('triangles')}")

        self._refine(model, build, ready, "no reduced level of detail")

    def _look_for_solids(self, model: Model) -> None:
        """Closed meshes are drawn without their hidden back faces once this check, slow
        for big meshes, is done; the frames before it are the same pixels, only slower."""

        def look() -> list:
            shown = Model(list(model.primitives), model.bounds)  # as they are now
            find_solids(shown)
            return [p.solid for p in shown.primitives]

        def found(flags: list) -> None:
            for primitive, solid in zip(model.primitives, flags, strict=False):
                primitive.solid = solid  # (refined normals have the same geometry)
            solids = sum(solid in (OUTWARD, INWARD) for solid in flags)
            self.log(f"solids {solids}")

        self._refine(model, look, found, "back faces stay drawn")

    def _refine(
        self, model: Model, work: Callable[[], Any], ready: Callable[[Any], None], fallback: str
    ) -> None:
        """`ready(work())` for `model`, the work in the background: skipped, and its result
        dropped, once another model is shown; a failure is a warning (`fallback`: what the
        user gets instead)."""

        def guarded() -> tuple[bool, Any]:
            if self.model is not model:
                return False, None  # another file came first: the worker moves on to it
            return True, work()

        def done(outcome: tuple[bool, Any]) -> None:
            if outcome[0] and self.model is model:
                ready(outcome[1])

        def failed(error: BaseException) -> None:
            warn(f"{fallback} ({type(error).__name__}: {error})", model.name)

        if self.work is None:
            done(guarded())
        else:
            self.work.submit(guarded, done, failed)

    def fitted(self, camera: Camera) -> Camera:
        if self.model is None:
            return camera
        width, height = self.framebuffer_size
        return camera.fit(self.model.bounds, aspect=width / height)

    # --- camera moves ------------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        return self.manipulator.camera

    def animate_to(self, camera: Camera, record: bool = True) -> None:
        """Move to `camera` along a SLERP transition (a jump when transitions are off).
        A move to another target (fit, reset, a saved view) ends turning about a pivot."""
        self.manipulator.stop_inertia()
        if camera.target != self.camera.target:
            self.manipulator.pivot = None
        self.tour = None
        if record:
            self.history.push(camera)
        if self.transition_seconds <= 0:
            self.manipulator.camera = camera
            self.dirty = True
            return
        self.transition = CameraTransition(self.camera, camera, self.transition_seconds)
        self.transition_clock = 0.0
        self.dirty = True

    def view(self, name: str) -> None:
        orientation = standard_orientation(name, self.up)
        self.animate_to(replace(self.camera, orientation=orientation))

    def set_pivot(self, x: float, y: float) -> None:
        """Double-click: the surface point under (x, y) becomes the rotation centre, and
        stays where it is on the screen while the model turns about it (as in f3d and
        three.js: moving it to the centre could push most of the model out of view)."""
        point = self.pick(x, y)
        if point is None:  # background: turn about the model's centre again, centred
            self.manipulator.pivot = None
            if self.model is not None:
                centre = glm.vec3(*self.model.centre)
                self.animate_to(replace(self.camera, target=centre))
            return
        self.manipulator.pivot = point

    def pick(self, x: float, y: float) -> glm.vec3 | None:
        """The world point drawn at framebuffer pixel (x, y), top-left origin, or None."""
        width, height = self.framebuffer_size
        px, py = int(x), int(height - 1 - y)
        if not (0 <= px < width and 0 <= py < height) or self.model is None:
            return None
        depth = self.renderer.depth_at(self.camera, (width, height), (px, py))
        if depth is None or depth >= 1.0:
            return None
        near, far = self.renderer.clip_planes(self.camera)
        projection = self.camera.projection_matrix(width / height, near, far)
        inverse = glm.inverse(projection * self.camera.view_matrix())
        ndc = glm.vec4(
            2.0 * (px + 0.5) / width - 1.0, 2.0 * (py + 0.5) / height - 1.0, 2.0 * depth - 1.0, 1.0
        )
        world = inverse * ndc
        if world.w == 0:
            return None
        return glm.vec3(world) / world.w

    def screenshot(self, path: Path | None = None) -> Path | None:
        """Write the current view as a PNG (by default named by the time)."""
        if path is None:
            stamp = time.strftime("%Y%m%d-%H%M%S")
            millis = int(time.time() * 1000) % 1000
            path = self.screenshot_dir / f"orbitview-{stamp}-{millis:03d}.png"
        try:
            save_png(self.image(), path)
        except OSError as error:
            self.say(f"{path}: cannot write the screenshot: {error}", error=True)
            return None
        self.say(f"screenshot saved to {path}")
        return path

    # --- events ------------------------------------------------------------------------
    def interrupt_animation(self) -> None:
        """Any user input stops a transition or a tour where it is."""
        if self.transition is not None:
            self.manipulator.camera = self.transition.at(self.transition_clock)
            self.transition = None
        self.tour = None

    def key(self, key: int, action: int, mods: int) -> None:
        """GLFW key callback. The modifier bits are handed to the manipulator (the scroll
        callback has none); for a modifier key itself the bits are corrected, because X11
        reports the state from before the event (Ctrl's own press comes without Ctrl)."""
        bit = keys.MODIFIER_KEYS.get(key)
        if bit is not None:
            mods = mods | bit if action in (keys.PRESS, keys.REPEAT) else mods & ~bit
        self.manipulator.set_modifiers(mods)
        if action not in (keys.PRESS, keys.REPEAT):
            return
        command = keys.command_for(key, mods)
        if action == keys.PRESS and command not in _KEEP_TOUR and bit is None:
            self.stop_tour()  # any input stops the tour
        if command is not None:
            self.run_command(command)

    def run_command(self, name: str) -> None:
        """Run the command `name` of the table (commands.COMMANDS), if there is one."""
        command = self.commands.get(name)
        if command is not None:
            command(self)
            self.dirty = True

    def stop_tour(self) -> None:
        if self.tour is not None:
            self.tour = None
            self.dirty = True

    def mouse_button(self, button: int, action: int, mods: int, now: float) -> None:
        action_name = None
        if action == PRESS:
            self.interrupt_animation()
            if button == LEFT and self._is_double_click(now):
                self._last_click = None
                self.set_pivot(*self._cursor)
                return
            if button == LEFT:
                self._last_click = (now, *self._cursor)
        elif action == RELEASE:
            action_name = self.manipulator.drag_action(button)
        self.manipulator.mouse_button(button, action, mods, now)
        self.interacting = any(
            self.manipulator.button_state(b).name != "IDLE" for b in (LEFT, RIGHT, MIDDLE)
        )
        if action == RELEASE and action_name is not None:
            self._finish_move(rotated=action_name is Action.ROTATE)

    def _is_double_click(self, now: float) -> bool:
        if self._last_click is None:
            return False
        t, x, y = self._last_click
        return (
            now - t <= DOUBLE_CLICK_SECONDS
            and abs(x - self._cursor[0]) <= DOUBLE_CLICK_PIXELS
            and abs(y - self._cursor[1]) <= DOUBLE_CLICK_PIXELS
        )

    def _finish_move(self, rotated: bool = True) -> None:
        """A drag (or its spin) ended: snap onto a nearby standard view, record for undo."""
        if self.manipulator.spinning:
            return  # recorded (and snapped) when the spin dies down
        if self.snap and rotated:
            from orbitview.camera.snapping import nearest_standard_view

            snapped = nearest_standard_view(self.camera.orientation, self.up)
            if snapped is not None:
                self.animate_to(replace(self.camera, orientation=snapped))
                return
        self.history.push(self.camera)

    def cursor_pos(self, x: float, y: float, now: float) -> None:
        self._cursor = (x, y)
        self.manipulator.cursor_pos(x, y, now)

    def scroll(self, dx: float, dy: float, mods: int | None = None) -> None:
        """GLFW scroll callback; `mods` are the held modifiers if the window knows them
        (GLFW's callback has none), else the last ones the key callback saw."""
        self.interrupt_animation()
        self.manipulator.scroll(dx, dy, mods)
        self.history.push(self.camera, merge=True)

    def resize(self, framebuffer_size: tuple[int, int], window_size: tuple[int, int]) -> None:
        """Window resized or minimised; a 0x0 size keeps the last good one."""
        if framebuffer_size[0] <= 0 or framebuffer_size[1] <= 0:
            return
        self.framebuffer_size = tuple(framebuffer_size)
        self.window_size = _at_least_one(window_size)
        self.manipulator.resize(*self.framebuffer_size)
        self.target.resize(self.framebuffer_size)
        self._update_ui_scale()
        self.dirty = True

    def _update_ui_scale(self) -> None:
        """Framebuffer pixels per window unit (2 on HiDPI screens), for overlay sizes."""
        self.renderer.style.ui_scale = self.framebuffer_size[0] / self.window_size[0]

    # --- what the user is told -------------------------------------------------------
    def say(self, text: str, error: bool = False, echo: bool = True) -> None:
        """One line for the user: on the terminal as before (stderr for an error; `echo`
        False when it was printed already), and over the picture for a couple of
        seconds, where someone using the window looks."""
        if echo and error:
            print_error(text)
        elif echo:
            print(f"orbitview: {text}", flush=True)
        self.message = (("error: " if error else "") + text, time.monotonic())
        self.dirty = True

    def toggle_help(self) -> None:
        """H: the key table over the picture (and on the terminal), H again hides it."""
        self.help_shown = not self.help_shown
        if self.help_shown:
            print(f"orbitview controls:\n{keys.bindings_text()}", flush=True)
        self.dirty = True

    def text_panels(self, now: float | None = None) -> list[TextPanel]:
        """What is drawn over the picture in the window: the help table, the message."""
        panels = []
        if self.help_shown:
            panels.append(TextPanel(tuple(keys.bindings_text().splitlines()), corner="centre"))
        if self.message is not None:
            text, since = self.message
            alpha = message_alpha((time.monotonic() if now is None else now) - since)
            if alpha > 0.0:
                panels.append(TextPanel((text,), corner="bottom-left", alpha=alpha))
        return panels

    def _message_fading(self) -> bool:
        """True while the message fades out (frames are drawn then)."""
        if self.message is None:
            return False
        age = time.monotonic() - self.message[1]
        return MESSAGE_SECONDS < age < MESSAGE_SECONDS + FADE_SECONDS

    # --- time and drawing --------------------------------------------------------------
    @property
    def animating(self) -> bool:
        return (
            self.transition is not None
            or self.tour is not None
            or self.manipulator.spinning
            or self._message_fading()
        )

    def advance(self, dt: float) -> bool:
        """Move animations on by dt seconds; True when a new frame is needed."""
        if self.work is not None and self.work.collect():
            self.dirty = True
        if self._last_frame_fast and not self.moving:
            self.dirty = True  # the camera came to rest: draw it in full quality
        if self.transition is not None:
            self.transition_clock += dt
            self.manipulator.camera = self.transition.at(self.transition_clock)
            if self.transition.done(self.transition_clock):
                self.transition = None
            self.dirty = True
        elif self.tour is not None:
            self.manipulator.camera = self.tour.advance(dt)
            self.dirty = True
        elif self.manipulator.spinning:
            self.manipulator.step(dt)
            if not self.manipulator.spinning:  # the spin died down: like a release
                self._finish_move()
        if self.manipulator.take_changed():
            self.dirty = True
        if self._message_fading():
            self.dirty = True
        elif self.message is not None and message_alpha(time.monotonic() - self.message[1]) <= 0:
            self.message = None  # faded out: one more frame, without it
            self.dirty = True
        return self.dirty

    @property
    def moving(self) -> bool:
        return self.interacting or self.animating

    def render_frame(self, full: bool = False) -> None:
        """Draw into the offscreen target (the same path as headless renders).

        While the camera moves and a full frame is too slow for smooth motion, frames are
        drawn without anti-aliasing and with the reduced level of detail (as ParaView
        does); at rest, and for screenshots, always in full.
        """
        fast = not full and self.moving and self._full_frame_seconds > FAST_FRAME_BUDGET
        self.renderer.reduced_detail = fast
        self.renderer.text_panels = [] if full else self.text_panels()  # none in screenshots
        started = time.perf_counter()
        self.target.draw(self.renderer, self.camera, fast=fast)
        self.ctx.finish()
        self.last_frame_seconds = time.perf_counter() - started
        if not fast:
            self._full_frame_seconds = self.last_frame_seconds
        self._last_frame_fast = fast
        if self.frame_log is not None:
            self.log(
                f"{'moving' if self.moving else 'rest'} {'fast' if fast else 'full'} "
                f"{self.last_frame_seconds:.4f}"
            )

    def log(self, line: str) -> None:
        """One line to the frame log (ORBITVIEW_FRAME_LOG), for the benchmarks."""
        if self.frame_log is not None:
            self.frame_log.write(f"{time.monotonic():.4f} {line}\n")
            self.frame_log.flush()

    def draw(self, screen: moderngl.Framebuffer) -> None:
        """Render a frame and copy it to the window's framebuffer."""
        self.render_frame()
        self.ctx.copy_framebuffer(screen, self.target.resolve())
        self.dirty = False

    def title(self) -> str:
        if self.file_list.loading is not None:
            name = getattr(self.file_list.loading, "name", None) or "model"
            return f"loading {name}... - orbitview"
        files = self.file_list.files
        where = f" ({self.file_list.index + 1}/{len(files)})" if len(files) > 1 else ""
        rotation = self.manipulator.mode.value
        base = f"{self.name}{where} - {self._summary} - {rotation}, {self.up}-up - orbitview"
        if self.moving:
            return f"{base} - {self.last_frame_seconds * 1000:.0f} ms/frame"
        return base

    def image(self) -> np.ndarray:
        """The current frame as (h, w, 3) uint8 (for tests and `show`)."""
        self.render_frame(full=True)
        return self.target.read()

    def release(self) -> None:
        if self.work is not None:
            self.work.shutdown()
        self.target.close()
        self.renderer.release()


def _at_least_one(size: tuple[int, int]) -> tuple[int, int]:
    return max(1, int(size[0])), max(1, int(size[1]))
