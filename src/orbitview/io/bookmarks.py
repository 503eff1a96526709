"""The views file (`--views FILE`, `--tour FILE`): saved cameras that survive a restart.

Format: a JSON list whose entry i is bookmark slot i + 1 (F1 is the first entry, F9 the
ninth) as `Camera.to_dict()`, or `null` for an empty slot; trailing empty slots are left
out. A view saved with a section plane has its `Section.to_dict()` under "section" too
(`view_to_dict`, the clipboard's format as well). The window reads it at start and
rewrites it (atomically) whenever a bookmark is saved, and never overwrites a file it
could not read; `--tour` plays its views in order, empty slots skipped (`load_views`).
`read_saved_views` and `write_views` are the one reader and writer.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from orbitview.camera.camera import Camera
from orbitview.errors import OrbitviewError, print_error, warn
from orbitview.mesh.section import Section

SLOTS = range(1, 10)


def view_to_dict(camera: Camera, section: Section | None = None) -> dict:
    """A saved view as JSON: the camera's keys, and "section" when it has one."""
    data = camera.to_dict()
    if section is not None:
        data["section"] = section.to_dict()
    return data


def view_from_dict(data: object) -> tuple[Camera, Section | None]:
    """The inverse of `view_to_dict` (a camera alone has no section); errors as
    `Camera.from_dict`'s."""
    if isinstance(data, dict) and "section" in data:
        data = dict(data)
        raw = data.pop("section")
        return Camera.from_dict(data), None if raw is None else Section.from_dict(raw)
    return Camera.from_dict(data), None  # type: ignore[arg-type]


def read_views(path: Path) -> list[Camera | None]:
    """The cameras of a views file, None for empty slots; `OrbitviewError` if it is bad."""
    return [None if view is None else view[0] for view in read_saved_views(path)]


def read_saved_views(path: Path) -> list[tuple[Camera, Section | None] | None]:
    """The views of a views file with their sections, None for empty slots."""
    if Path(path).exists() and not Path(path).is_file():  # a pipe would block for ever
        raise OrbitviewError(
            "the views file is not a regular file (a pipe or a device?)",
            path,
            "give a JSON file",
        )
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except RecursionError:
        raise OrbitviewError(
            "the views file is nested too deeply to be views", path, "it must be a list of cameras"
        ) from None
    except OSError as exc:
        raise OrbitviewError(
            f"cannot read the views file: {exc.strerror or exc}", path, "check the path"
        ) from exc
    except ValueError as exc:
        raise OrbitviewError(
            f"the views file is not valid JSON: {exc}", path, "it must be a list of camera objects"
        ) from exc
    if not isinstance(data, list):
        raise OrbitviewError(
            "the views file must hold a JSON list of cameras",
            path,
            "save bookmarks in the window with --views FILE to make one",
        )
    try:
        return [None if item is None else view_from_dict(item) for item in data]
    except (TypeError, ValueError, AttributeError, KeyError, OverflowError, RecursionError) as exc:
        raise OrbitviewError(
            f"a view in the file is not a camera: {str(exc)[:120]}",
            path,
            "each entry needs target, distance and orientation",
        ) from exc


def load_views(path: Path) -> list[Camera]:
    """The views of a views file in order, empty slots skipped (what `--tour` plays)."""
    views = [v for v in read_views(path) if v is not None]
    if not views:
        raise OrbitviewError(
            "the views file holds only empty slots",
            path,
            "save bookmarks in the window with Ctrl+F1-F9 first",
        )
    return views


def write_views(
    path: Path, views: Sequence[Camera | None], sections: dict[int, Section] | None = None
) -> None:
    """Write a views file atomically: a reader never sees half of it, and a full disk
    leaves the old file as it was and no partial one beside it. `sections` are the
    views' section planes, by position (1 for the first view)."""
    from orbitview.io.image import written_whole

    sections = sections or {}
    entries = [
        None if v is None else view_to_dict(v, sections.get(i)) for i, v in enumerate(views, 1)
    ]
    text = json.dumps(entries, indent=2)
    with written_whole(Path(path)) as file:
        file.write((text + "\n").encode("utf-8"))


class BookmarkFile:
    """The window's bookmarks file; `None` as path means bookmarks in memory only."""

    def __init__(self, path: Path | None) -> None:
        self.path = Path(path) if path is not None else None
        self.writable = True
        #: Why the file is not written (set with `writable = False`), for the messages.
        self.reason = ""
        #: Views past the bookmark slots (a tour written by a script): kept on every save.
        self.beyond_slots: list[Camera | None] = []
        #: The section plane saved with a view, by its place in the file (1 = F1's).
        self.sections: dict[int, Section] = {}

    def load(self) -> dict[int, Camera]:
        """The saved bookmarks; a missing file is none, a broken or unreadable one is
        reported once (and then never written), a read-only one is read but not written."""
        if self.path is None:
            return {}
        try:
            self.path.stat()
        except FileNotFoundError:
            return {}
        except OSError as error:  # a folder that cannot be entered: as a file not read
            return self._not_used(error.strerror or str(error))
        try:
            saved = read_saved_views(self.path)
        except OrbitviewError as error:
            return self._not_used(error.message)
        if not os.access(self.path, os.W_OK):  # a rename would replace it all the same
            self.writable, self.reason = False, "the views file is read-only"
            warn("read-only: bookmarks saved in the window stay in memory", self.path)
        views = [None if view is None else view[0] for view in saved]
        self.sections = {i: v[1] for i, v in enumerate(saved, 1) if v and v[1] is not None}
        if len(views) > len(SLOTS):
            warn(
                f"only the first {len(SLOTS)} views are bookmarks (the other "
                f"{len(views) - len(SLOTS):,} stay in the file)",
                self.path,
            )
            self.beyond_slots = views[len(SLOTS) :]
        return {
            slot: camera for slot, camera in zip(SLOTS, views, strict=False) if camera is not None
        }

    def _not_used(self, why: str) -> dict[int, Camera]:
        self.writable, self.reason = False, "the views file could not be read"
        print_error(
            f"{self.path}: cannot read the bookmarks: {why} "
            "(it is left as it is; saved views are not written)"
        )
        return {}

    def save(self, bookmarks: dict[int, Camera]) -> bool:
        """Write the bookmarks; False when they stay in memory only (`reason` says why)."""
        if self.path is None or not self.writable:
            return False
        last = len(SLOTS) if self.beyond_slots else max(bookmarks, default=0)
        views = [bookmarks.get(slot) for slot in range(1, last + 1)] + self.beyond_slots
        try:
            write_views(self.path, views, self.sections)
        except OSError as error:
            self.writable = False
            self.reason = f"it cannot be written: {error.strerror or error}"
            return False
        return True
