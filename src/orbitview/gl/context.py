"""Headless OpenGL contexts (EGL on Linux), and leaving EGL aside while a window makes
its own GLX context current."""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Callable

import moderngl

from orbitview.errors import ContextError
from orbitview.io.paths import first_line

_EGL_DRAW, _EGL_READ = 0x3059, 0x305A
_EGL_HINT = (
    "install Mesa's EGL and DRI drivers, e.g. on Debian/Ubuntu: "
    "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
)


def create_context() -> moderngl.Context:
    """A standalone OpenGL 3.3 context: EGL on Linux (no display needed), native elsewhere."""
    backend = {"backend": "egl"} if sys.platform.startswith("linux") else {}
    try:
        return moderngl.create_standalone_context(require=330, **backend)
    except Exception as exc:
        detail = first_line(exc) or type(exc).__name__
        hint = _EGL_HINT if backend else "update the graphics driver (OpenGL 3.3 is needed)"
        raise ContextError(
            f"no headless OpenGL context could be created: {detail}", hint=hint
        ) from exc


def suspend_current_context() -> Callable[[], None]:
    """Leave no EGL context current on this thread, before a window makes its GLX one
    current: X refuses that while an EGL context is (BadAccess, which ends the process),
    e.g. for `orbitview.show` after `orbitview.render`. Returns what makes the suspended
    context current again (for a context the caller made; orbitview's own make theirs
    current on each call anyway). A no-op where EGL was never loaded."""
    if not sys.platform.startswith("linux"):
        return lambda: None
    try:  # the library moderngl's EGL backend (glcontext) loaded, if it did
        name = os.environ.get("GLCONTEXT_LINUX_LIBEGL", "libEGL.so.1")
        egl = ctypes.CDLL(name, mode=os.RTLD_NOLOAD)
    except OSError:
        return lambda: None  # not loaded: nothing can be current
    for function in ("eglGetCurrentDisplay", "eglGetCurrentContext", "eglGetCurrentSurface"):
        getattr(egl, function).restype = ctypes.c_void_p
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    display = egl.eglGetCurrentDisplay()
    if not display:
        return lambda: None
    draw, read = (egl.eglGetCurrentSurface(which) for which in (_EGL_DRAW, _EGL_READ))
    context = egl.eglGetCurrentContext()
    egl.eglMakeCurrent(display, None, None, None)
    return lambda: egl.eglMakeCurrent(display, draw, read, context)
