"""The window's title: what is shown, where it is in the file list, how the camera turns,
and while moving the frame time (so that a slow frame is seen where it happens)."""

from __future__ import annotations

from typing import Any


def window_title(viewer: Any) -> str:
    """The title of `viewer` (an `app.viewer.Viewer`) as it is now."""
    files = viewer.session.file_list
    if files.loading is not None:
        name = getattr(files.loading, "name", None) or "model"
        return f"loading {name}... - orbitview"
    where = f" ({files.index + 1}/{len(files.files)})" if len(files.files) > 1 else ""
    rotation = viewer.manipulator.mode.value
    summary = viewer.session.summary
    base = f"{viewer.session.name}{where} - {summary} - {rotation}, {viewer.up}-up - orbitview"
    if viewer.moving:
        return f"{base} - {viewer.frame_budget.last_seconds * 1000:.0f} ms/frame"
    return base
