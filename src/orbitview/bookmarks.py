"""The bookmarks file (`--views FILE`): saved views that survive a restart.

Format: a JSON list whose entry i is bookmark slot i + 1 (F1 is the first entry, F9 the
ninth) as `Camera.to_dict()`, or `null` for an empty slot; trailing empty slots are left
out. The same file feeds `--tour` (empty slots skipped). It is read at start and rewritten
(atomically) whenever a bookmark is saved; a file that cannot be read is never overwritten.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from orbitview.camera import Camera
from orbitview.errors import format_error, warn

SLOTS = range(1, 10)


class BookmarkFile:
    """Reads and writes one bookmarks file; `None` as path means bookmarks in memory only."""

    def __init__(self, path: Path | None) -> None:
        self.path = Path(path) if path is not None else None
        self.writable = True

    def load(self) -> dict[int, Camera]:
        """The saved bookmarks; a missing file is none, a broken one is reported."""
        if self.path is None or not self.path.exists():
            return {}
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            if not isinstance(data, list):
                raise ValueError("expected a JSON list of cameras")
            bookmarks = {slot: Camera.from_dict(entry)
                         for slot, entry in zip(SLOTS, data) if entry is not None}
        except (OSError, ValueError, TypeError, KeyError, AttributeError) as error:
            self.writable = False
            print(format_error(f"{self.path}: cannot read the bookmarks: {error} "
                               "(it is left as it is; saved views are not written)"),
                  file=sys.stderr)
            return {}
        if len(data) > len(SLOTS):
            warn(f"only the first {len(SLOTS)} views are bookmarks", self.path)
        return bookmarks

    def save(self, bookmarks: dict[int, Camera]) -> None:
        if self.path is None or not self.writable:
            return
        last = max(bookmarks, default=0)
        data = [bookmarks[slot].to_dict() if slot in bookmarks else None
                for slot in range(1, last + 1)]
        temporary = self.path.with_name(self.path.name + ".tmp")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            temporary.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
            os.replace(temporary, self.path)
        except OSError as error:
            print(format_error(f"{self.path}: cannot save the bookmarks: {error}"),
                  file=sys.stderr)
