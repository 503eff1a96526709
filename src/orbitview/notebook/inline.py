"""`orbitview.show`: the widget inline under a notebook's kernel, the window elsewhere.

A kernel is an IPython shell with a kernel attached (Jupyter, VS Code, nbclient); a plain
`python` or IPython in a terminal gets the window. Neither IPython nor jupyter_rfb is
imported unless a kernel is running, so `show` from a script costs what it did.
"""

from __future__ import annotations

import sys
from typing import Any

from orbitview.errors import OrbitviewError

NOTEBOOK_EXTRA = "pip install 'orbitview[notebook]'"


def in_kernel() -> bool:
    """Whether this process is a notebook's kernel (a front end may show widgets)."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    shell = ipython.get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def show(mesh_or_path: Any, size: tuple[int, int] | None = None, **options: Any) -> Any:
    """Show a file, a trimesh object or a (vertices, faces) pair: inline in a notebook
    (returns the `NotebookViewer`, already displayed), else in the window (returns when
    it is closed). `size` is the widget's in CSS pixels, or the window's."""
    if not in_kernel():
        from orbitview.app.window import show as show_window

        if size is None:
            return show_window(mesh_or_path, **options)
        return show_window(mesh_or_path, size, **options)
    try:
        from orbitview.notebook.widget import DEFAULT_SIZE, NotebookViewer
    except ImportError as error:
        raise OrbitviewError(
            f"orbitview.show in a notebook needs jupyter_rfb ({error}): {NOTEBOOK_EXTRA}"
        ) from error
    viewer = NotebookViewer(mesh_or_path, size or DEFAULT_SIZE, **options)
    viewer.display()
    return viewer
