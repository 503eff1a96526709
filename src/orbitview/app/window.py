"""The GLFW window: the only module that imports glfw. A thin adapter.

It opens an OpenGL 3.3 core window, passes GLFW's callback arguments to the `Viewer`
(cursor positions scaled to framebuffer pixels for HiDPI screens), and redraws only when
something changed: otherwise it sleeps in `glfw.wait_events`, so an idle window costs
next to no CPU. GLFW's buttons, actions, modifier bits and key codes are the values of
`orbitview.camera.inputs` (tests/test_keys.py checks them against glfw's constants), so
they are passed on as they come: this is the one module that knows they are GLFW's.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import glfw
import moderngl

from orbitview.app.framelog import FrameLog
from orbitview.app.keys import MODIFIER_KEYS, command_for
from orbitview.app.messages import help_hint
from orbitview.app.viewer import Viewer
from orbitview.errors import EXIT_BAD_INPUT, ContextError, OrbitviewError
from orbitview.gl.context import suspend_current_context

DEFAULT_SIZE = (1280, 800)
ANIMATION_TICK = 1.0 / 120.0  # how often to wake while something animates
MAX_STEP = 0.25  # seconds: the most one frame moves an animation on (after a stall)
#: How long an idle wait lasts at most: Python's signal handlers run only between waits,
#: so this is how soon Ctrl-C or SIGTERM closes an idle window (and all it costs is two
#: wake-ups a second).
SIGNAL_WAIT = 0.5
#: Exit statuses of a window closed by a signal, as the shell reports them.
SIGNAL_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}


@contextlib.contextmanager
def signals_close_the_window() -> Iterator[list[int]]:
    """While the window runs, Ctrl-C and SIGTERM only note the signal (the list it
    yields): the loop then closes the window. Python's default for Ctrl-C raises
    KeyboardInterrupt wherever the main thread is, and inside a GLFW callback (a ctypes
    call) that exception is printed and dropped, leaving the window running."""
    received: list[int] = []
    previous = {}
    try:
        for number in SIGNAL_STATUS:
            previous[number] = signal.signal(number, lambda n, _frame: received.append(n))
    except ValueError:  # not the main thread: signals stay as they are
        pass
    try:
        yield received
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


class _Closing(Exception):
    """Raised between the batches of a slow frame to stop it: the window is closing."""


def _no_display_error(detail: str) -> ContextError:
    hint = (
        "set DISPLAY or run under Xvfb (xvfb-run orbitview FILE), "
        "or render headless with --screenshot OUT.png"
    )
    return ContextError(f"cannot open a window: {detail}", hint=hint)


def _create_window(size: tuple[int, int], title: str) -> Any:
    if not glfw.init():
        _code, description = glfw.get_error()
        if isinstance(description, bytes):
            description = description.decode(errors="replace")
        raise _no_display_error(description or "GLFW could not initialise")
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    # macOS needs a forward-compatible context for 3.3 core; elsewhere it is left out, as
    # it forbids lines wider than 1 pixel, which supersampled frames need.
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, sys.platform == "darwin")
    glfw.window_hint(glfw.SCALE_TO_MONITOR, True)
    window = glfw.create_window(size[0], size[1], title, None, None)
    if not window:
        glfw.terminate()
        raise ContextError(
            "cannot create an OpenGL 3.3 window",
            hint="update the graphics driver, or use --screenshot OUT.png",
        )
    glfw.make_context_current(window)
    glfw.swap_interval(1)
    return window


class Window:
    """A GLFW window showing a `Viewer`; `run()` loops until it is closed.

    While the loop draws a frame, the events that come are kept and passed on after it
    (a frame that takes seconds is drawn in batches, and events are taken in between):
    only a quit, the window's close button or a signal stops the frame, at once.
    """

    def __init__(
        self,
        sources: list[Any],
        size: tuple[int, int] = DEFAULT_SIZE,
        title: str = "orbitview",
        **viewer_options: Any,
    ) -> None:
        glfw.ERROR_REPORTING = "ignore"
        self._received: list[int] = []  # the signals that came (see `run`)
        self._queued: list[tuple[Callable[..., None], tuple]] | None = None  # while drawing
        # A headless render's EGL context, current on this thread, would make GLX fail.
        self._resume_headless = suspend_current_context()
        try:
            self.window = _create_window(size, title)
        except BaseException:
            self._resume_headless()
            raise
        try:
            self.ctx = moderngl.create_context(require=330)
            self.viewer = self._make_viewer(viewer_options)
        except BaseException:
            glfw.destroy_window(self.window)
            glfw.terminate()
            self._resume_headless()
            raise
        self._finish_setup(sources)

    def _make_viewer(self, viewer_options: dict[str, Any]) -> Viewer:
        return Viewer(
            self.ctx,
            glfw.get_framebuffer_size(self.window),
            glfw.get_window_size(self.window),
            clipboard=(self._get_clipboard, self._set_clipboard),
            on_quit=lambda: glfw.set_window_should_close(self.window, True),
            background=True,
            wake=glfw.post_empty_event,
            while_drawing=self._between_batches,
            **viewer_options,
        )

    def _finish_setup(self, sources: list[Any]) -> None:
        self.viewer.frame_log = FrameLog.from_environment()
        self._install_callbacks()
        self._shown_title = ""
        if not self.viewer.open_files(sources):
            self.close()
            raise OrbitviewError("none of the files could be opened")

    # --- clipboard ---------------------------------------------------------------------
    def _get_clipboard(self) -> str | None:
        text = glfw.get_clipboard_string(self.window)
        return text.decode("utf-8", errors="replace") if isinstance(text, bytes) else text

    def _set_clipboard(self, text: str) -> None:
        glfw.set_clipboard_string(self.window, text)

    # --- callbacks: translate and pass on ---------------------------------------------
    def _measure_scale(self) -> None:
        """Framebuffer pixels per window pixel (2 on HiDPI screens), kept for cursor events."""
        fw, fh = glfw.get_framebuffer_size(self.window)
        ww, wh = glfw.get_window_size(self.window)
        self._cursor_scale = (fw / ww if ww else 1.0), (fh / wh if wh else 1.0)

    def _install_callbacks(self) -> None:
        w, viewer = self.window, self.viewer

        self._measure_scale()

        def on_cursor(_w: Any, x: float, y: float) -> None:
            sx, sy = self._cursor_scale
            self._deliver(viewer.cursor_pos, x * sx, y * sy, time.monotonic())

        glfw.set_cursor_pos_callback(w, on_cursor)
        glfw.set_mouse_button_callback(
            w,
            lambda _w, button, action, mods: self._deliver(
                viewer.mouse_button, button, action, mods, time.monotonic()
            ),
        )
        glfw.set_scroll_callback(
            w, lambda _w, dx, dy: self._deliver(viewer.scroll, dx, dy, self._mods())
        )
        glfw.set_key_callback(w, lambda _w, key, _sc, action, mods: self._key(key, action, mods))
        glfw.set_framebuffer_size_callback(w, lambda _w, fw, fh: self._deliver(self._resized))
        glfw.set_window_size_callback(w, lambda _w, ww, wh: self._deliver(self._resized))
        glfw.set_window_refresh_callback(w, lambda _w: setattr(viewer, "dirty", True))
        glfw.set_drop_callback(w, lambda _w, paths: self._deliver(self._dropped, paths))

    def _deliver(self, handler: Callable[..., None], *args: Any) -> None:
        """Pass an event on to the viewer, or keep it for after the frame being drawn."""
        if self._queued is None:
            handler(*args)
        else:
            self._queued.append((handler, args))

    def _key(self, key: int, action: int, mods: int) -> None:
        if self._queued is not None and action == glfw.PRESS and command_for(key, mods) == "quit":
            glfw.set_window_should_close(self.window, True)  # stops the frame being drawn
        self._deliver(self.viewer.key, key, action, mods)

    def _between_batches(self, seconds: float) -> None:
        """Between the batches of a slow frame: take in the events (kept for after it),
        and stop it if the window is to close. Not in a frame drawn inside a callback
        (a pick, the screenshot key): GLFW takes no events there."""
        if self._queued is None:
            return
        self.viewer.log(f"drawing {seconds:.4f}")
        glfw.poll_events()
        if glfw.window_should_close(self.window) or self._received:
            raise _Closing

    def _mods(self) -> int:
        """The modifier bits held now (GLFW's scroll callback does not pass them)."""
        mods = 0
        for key, bit in MODIFIER_KEYS.items():
            if glfw.get_key(self.window, key) == glfw.PRESS:
                mods |= bit
        return mods

    def _resized(self) -> None:
        self._measure_scale()
        self.viewer.resize(
            glfw.get_framebuffer_size(self.window), glfw.get_window_size(self.window)
        )

    def _dropped(self, paths: list[str]) -> None:
        self.viewer.open_files([Path(p) for p in paths])

    # --- loop --------------------------------------------------------------------------
    def run(self) -> int:
        """Draw on demand until the window is closed; returns the exit status: 0, or 2
        when every file failed to load (each was reported on stderr). Ctrl-C and SIGTERM
        close the window first, then raise KeyboardInterrupt / SystemExit(143)."""
        print(f"orbitview: {help_hint()}", flush=True)
        last = time.monotonic()
        with signals_close_the_window() as received:
            self._received = received
            try:
                status = self._loop(last, received)
            finally:
                self.close()
        if received:  # after the window is gone: as Ctrl-C or SIGTERM would end a program
            if received[0] == signal.SIGINT:
                raise KeyboardInterrupt
            print("orbitview: terminated", file=sys.stderr)
            raise SystemExit(SIGNAL_STATUS[signal.SIGTERM])
        return status

    def _loop(self, last: float, received: list[int]) -> int:
        while not glfw.window_should_close(self.window) and not received:
            animating = self.viewer.animating
            if animating:
                glfw.wait_events_timeout(ANIMATION_TICK)
            elif not self.viewer.dirty or self._minimised():
                glfw.wait_events_timeout(SIGNAL_WAIT)  # idle: sleep until an event comes
            else:
                glfw.poll_events()
            now = time.monotonic()
            # Time only flows for animations that were running while we waited: a
            # move started by this batch of events begins at its first frame.
            dt = min(now - last, MAX_STEP) if animating else 0.0
            last = now
            if glfw.window_should_close(self.window) or received:
                break
            if self.viewer.advance(dt) and not self._minimised() and not self._present():
                break
            if self.viewer.file_list.nothing_loaded:
                return EXIT_BAD_INPUT
            self._update_title()
        return 0

    def _present(self) -> bool:
        """Draw a frame and show it, then pass on the events that came meanwhile; False
        when the window closed while it was drawn."""
        started = time.perf_counter()
        self._queued = []
        try:
            self.viewer.draw(self.ctx.screen)
        except _Closing:
            return False
        finally:
            queued, self._queued = self._queued, None
        glfw.swap_buffers(self.window)
        if self.viewer.frame_log.enabled:
            self.viewer.log(f"present {time.perf_counter() - started:.4f}")
        for handler, args in queued:
            handler(*args)
        return True

    def _minimised(self) -> bool:
        width, height = glfw.get_framebuffer_size(self.window)
        return (
            width <= 0 or height <= 0 or bool(glfw.get_window_attrib(self.window, glfw.ICONIFIED))
        )

    def _update_title(self) -> None:
        title = self.viewer.title()
        if title != self._shown_title:
            glfw.set_window_title(self.window, title)
            self._shown_title = title

    def close(self) -> None:
        if hasattr(self, "viewer"):
            self.viewer.frame_log.close()
        if self.window is not None:
            self.viewer.release() if hasattr(self, "viewer") else None
            glfw.destroy_window(self.window)
            self.window = None
            glfw.terminate()
            self._resume_headless()  # as it was before the window: a caller's context


def run(paths: list[Path], size: tuple[int, int] | None = None, **viewer_options: Any) -> int:
    """`orbitview FILE...`: open the window on the files; returns the exit status."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise _no_display_error("no display (DISPLAY is not set)")
    from orbitview.io.files import usable_paths

    window = Window(usable_paths(paths), size=size or DEFAULT_SIZE, **viewer_options)
    return window.run()


def show(mesh_or_path: Any, size: tuple[int, int] = DEFAULT_SIZE, **viewer_options: Any) -> None:
    """Open the viewer window on a file, a trimesh object or a (vertices, faces) pair and
    return when the window is closed."""
    Window([mesh_or_path], size=size, **viewer_options).run()
