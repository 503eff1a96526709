"""Camera undo/redo: a list of finished moves and a cursor into it. Pure."""

from __future__ import annotations

from orbitview.camera.camera import Camera

MAX_ENTRIES = 200


class CameraHistory:
    """Every finished move (a drag, a zoom, a jump) is pushed; undo/redo walk the list."""

    def __init__(self, initial: Camera) -> None:
        self.entries: list[Camera] = [initial]
        self.position = 0
        self._merging = False

    @property
    def current(self) -> Camera:
        return self.entries[self.position]

    def push(self, camera: Camera, merge: bool = False) -> None:
        """Record `camera` as the newest state; `merge` folds a burst (wheel notches) into one."""
        if camera == self.current:
            return
        if merge and self._merging and self.position > 0:
            self.entries[self.position] = camera
        else:
            del self.entries[self.position + 1 :]
            self.entries.append(camera)
            if len(self.entries) > MAX_ENTRIES:
                del self.entries[0]
            self.position = len(self.entries) - 1
        self._merging = merge

    def undo(self) -> Camera | None:
        """The state before the current one, or None at the start."""
        self._merging = False
        if self.position == 0:
            return None
        self.position -= 1
        return self.current

    def redo(self) -> Camera | None:
        """The state undone last, or None when nothing was undone."""
        self._merging = False
        if self.position >= len(self.entries) - 1:
            return None
        self.position += 1
        return self.current
