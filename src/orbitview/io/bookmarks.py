"""The views file (`--views FILE`, `--tour FILE`): saved cameras that survive a restart.

Format: a JSON list whose entry i is bookmark slot i + 1 (F1 is the first entry, F9 the
ninth) as `Camera.to_dict()`, or `null` for an empty slot; trailing empty slots are left
out. A view saved with a section plane or rulers holds them too (`ViewExtras`, in the
file's coordinates): "section" as `Section.to_dict()`, "rulers" as a list of rulers, each
2 or 3 points [x, y, z]; the clipboard's JSON is one such entry (`view_to_dict`). The
window reads it at start and rewrites it (atomically) whenever a bookmark is saved, and
never overwrites a file it could not read; `--tour` plays its views in order, empty slots
skipped (`load_views`). `read_saved_views` and `write_views` are the one reader and
writer.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from orbitview.camera.camera import Camera
from orbitview.errors import OrbitviewError, print_error, warn
from orbitview.mesh.section import Section

SLOTS = range(1, 10)


Point = tuple[float, float, float]


@dataclass(frozen=True)
class ViewExtras:
    """What a saved view holds besides its camera, in the file's coordinates: the section
    plane and the rulers' points (2 for a distance, 3 for an angle)."""

    section: Section | None = None
    rulers: tuple[tuple[Point, ...], ...] = ()

    def __bool__(self) -> bool:
        return self.section is not None or bool(self.rulers)


def view_to_dict(camera: Camera, extras: ViewExtras | None = None) -> dict:
    """A saved view as JSON: the camera's keys, and "section" and "rulers" if it has them."""
    data = camera.to_dict()
    if extras is not None and extras.section is not None:
        data["section"] = extras.section.to_dict()
    if extras is not None and extras.rulers:
        data["rulers"] = [[list(point) for point in ruler] for ruler in extras.rulers]
    return data


def view_from_dict(data: object) -> tuple[Camera, ViewExtras]:
    """The inverse of `view_to_dict` (a camera alone has no extras); errors as
    `Camera.from_dict`'s, ValueErrors that name what is wrong."""
    if not isinstance(data, dict) or not ({"section", "rulers"} & set(data)):
        return Camera.from_dict(data), ViewExtras()  # type: ignore[arg-type]
    data = dict(data)
    section, rulers = data.pop("section", None), data.pop("rulers", None) or []
    camera = Camera.from_dict(data)
    return camera, ViewExtras(
        None if section is None else Section.from_dict(section), _rulers(rulers)
    )


def _rulers(data: object) -> tuple[tuple[Point, ...], ...]:
    def point(value: object) -> Point:
        if not isinstance(value, list) or len(value) != 3:
            raise ValueError(f"a ruler's point is [x, y, z], got {str(value)[:80]}")
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            raise ValueError(f"a ruler's point is 3 numbers, got {str(value)[:80]}")
        if not all(math.isfinite(v) for v in value):
            raise ValueError(f"a ruler's point must be finite, got {str(value)[:80]}")
        return (float(value[0]), float(value[1]), float(value[2]))

    if not isinstance(data, list) or not all(
        isinstance(r, list) and 2 <= len(r) <= 3 for r in data
    ):
        raise ValueError(f"rulers are a list of 2 or 3 points each, got {str(data)[:80]}")
    return tuple(tuple(point(p) for p in ruler) for ruler in data)


def read_views(path: Path) -> list[Camera | None]:
    """The cameras of a views file, None for empty slots; `OrbitviewError` if it is bad."""
    return [None if view is None else view[0] for view in read_saved_views(path)]


def read_saved_views(path: Path) -> list[tuple[Camera, ViewExtras] | None]:
    """The views of a views file with their extras, None for empty slots."""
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
    path: Path, views: Sequence[Camera | None], extras: dict[int, ViewExtras] | None = None
) -> None:
    """Write a views file atomically: a reader never sees half of it, and a full disk
    leaves the old file as it was and no partial one beside it. `extras` are the views'
    sections and rulers, by position (1 for the first view)."""
    from orbitview.io.image import written_whole

    extras = extras or {}
    entries = [
        None if v is None else view_to_dict(v, extras.get(i)) for i, v in enumerate(views, 1)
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
        #: The section and rulers saved with a view, by its place in the file (1 = F1's).
        self.extras: dict[int, ViewExtras] = {}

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
        self.extras = {i: view[1] for i, view in enumerate(saved, 1) if view and view[1]}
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
            write_views(self.path, views, self.extras)
        except OSError as error:
            self.writable = False
            self.reason = f"it cannot be written: {error.strerror or error}"
            return False
        return True
