"""The files a window steps through, each loaded now or on a background thread.

A file that fails is reported (one line on stderr, once while its error stays the same)
and skipped: the next one in the same direction is tried, and the model on screen stays
until another loads. Each later skip of it is said too (`on_skip`), in either direction:
never a silent jump past a file. It stays in the list, so once fixed (or fully
downloaded) it loads when stepped to again.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from orbitview.app.background import BackgroundWork, JobTimedOut
from orbitview.errors import OrbitviewError, print_error, warn
from orbitview.io.headers import MAX_UNPACKED_BYTES
from orbitview.io.loader import Model, load
from orbitview.io.timelimit import DEFAULT_LOAD_TIMEOUT, timed_out, within
from orbitview.mesh.normals import FACETED_DEG

#: Files bigger than this are shown first as read, faceted (no weld, no smoothing groups),
#: then refined with crease normals in the background (they take most of a big load).
PREVIEW_BYTES = 32 << 20
#: What a failed reload (`--watch`) is told with: the version before stays on screen.
KEPT = "the model shown stays"


def file_size(source: Any) -> int:
    """Bytes of a file path (0 for anything else, or a file that cannot be read)."""
    try:
        return os.stat(source).st_size if isinstance(source, (str, os.PathLike)) else 0
    except OSError:
        return 0


def report(source: Any, error: BaseException) -> str:
    """Print the failure's one line on stderr; returns it (without the prefix)."""
    if not isinstance(error, OrbitviewError):
        error = f"{source}: could not be shown: {type(error).__name__}: {error}"
    print_error(error)
    return str(error)


class FileList:
    """`files`, the one shown (`index`), and which is loading (`loading`)."""

    def __init__(
        self,
        crease_deg: float,
        on_loaded: Callable[[Model, Any], None],
        work: BackgroundWork | None = None,
        preview_bytes: int = PREVIEW_BYTES,
        load_timeout: float = DEFAULT_LOAD_TIMEOUT,
        max_unpacked: int | None = MAX_UNPACKED_BYTES,
        on_report: Callable[[str], None] | None = None,
        on_skip: Callable[[str], None] | None = None,
    ) -> None:
        self.crease_deg = crease_deg
        self.max_unpacked = max_unpacked
        #: Told each failure's line after it is printed (the window shows it too).
        self.on_report = on_report
        #: Told the line of a failure reported before, each time it is skipped again.
        self.on_skip = on_skip
        #: Seconds a file may take to load before it is reported and skipped (0: no limit).
        self.load_timeout = load_timeout
        self.preview_bytes = preview_bytes
        self.on_loaded = on_loaded
        self.work = work
        self.files: list[Any] = []
        self.index = -1
        self.loading: Any = None
        #: Set when every file failed before any model was shown.
        self.nothing_loaded = False
        #: id(source) -> the error last reported for it (not repeated on every pass).
        self._reported: dict[int, str] = {}

    def open(self, sources: list[Any]) -> bool:
        """Add files and show the first of them that loads. While nothing is shown yet
        (the first file may still have been loading when more were dropped, and its job
        was cancelled), the earlier files are tried too, after the new ones."""
        start = len(self.files)
        self.files.extend(sources)
        tried: set[int] = set()

        def stop(i: int) -> bool:
            if self.index >= 0:  # a model is shown: it stays unless a new file loads
                return i >= len(self.files)
            source = self.files[i % len(self.files)]
            if id(source) in tried:
                return True
            tried.add(id(source))
            return False

        return self._attempt(start, +1, stop)

    def step(self, direction: int) -> bool:
        """Show the next (+1) or previous (-1) file, skipping bad ones."""
        if len(self.files) < 2 or self.index < 0:
            return False
        current = self.files[self.index]
        return self._attempt(
            (self.index + direction) % len(self.files),
            direction,
            stop=lambda i: self.files[i % len(self.files)] is current,
        )

    def _load(self, source: Any) -> Model:
        """The model of `source`; a big file in the background comes first faceted, its
        crease normals marked as still to do (`Model.pending_crease_deg`)."""
        quick = (
            self.work is not None and self.crease_deg > 0 and file_size(source) > self.preview_bytes
        )
        if not quick:
            return load(source, self.crease_deg, max_unpacked=self.max_unpacked)
        model = load(source, FACETED_DEG, max_unpacked=self.max_unpacked)
        model.pending_crease_deg = self.crease_deg
        return model

    def reload(self, on_reloaded: Callable[[Model], None]) -> bool:
        """Load the shown file again (it changed on disk): `on_reloaded(model)` when it
        loads; when it fails, its error is said and the model shown stays."""
        if self.index < 0:
            return False
        source = self.files[self.index]
        self._reported.pop(id(source), None)  # each failed version is said

        def loaded(model: Model) -> None:
            self.loading = None
            for message in model.warnings:
                warn(message, source)
            on_reloaded(model)

        self.loading = source
        if self.work is not None:
            self.work.cancel_all()
            self.work.submit(
                lambda: self._load(source),
                loaded,
                lambda error: self._failed(source, error, KEPT),
                time_limit=self.load_timeout,
            )
            return True
        try:
            model = within(lambda: self._load(source), self.load_timeout, source)
        except Exception as error:  # never let a bad file take the window down
            self._failed(source, error, KEPT)
            return False
        loaded(model)
        return True

    def _position(self, source: Any) -> int | None:
        """Where `source` is in the list (by identity: meshes need not compare)."""
        return next((i for i, item in enumerate(self.files) if item is source), None)

    def _attempt(self, index: int, direction: int, stop: Callable[[int], bool]) -> bool:
        """Load files[index]; on failure go on in `direction` until `stop`. A loop, not a
        recursion: a folder of 600 bad files is 600 turns, not 600 stack frames."""
        while self.files and not stop(index):
            index %= len(self.files)
            source = self.files[index]
            self.loading = source
            if self.work is not None:  # the outcome comes later, through collect()
                self.work.cancel_all()
                self.work.submit(
                    lambda source=source: self._load(source),
                    lambda model, i=index, s=source: self._shown(i, s, model),
                    lambda error, s=source: self._next_after_failure(s, error, direction, stop),
                    time_limit=self.load_timeout,
                )
                return True
            try:
                model = within(lambda source=source: self._load(source), self.load_timeout, source)
            except Exception as error:  # never let a bad file take the window down
                position = self._failed(source, error)
                if position is None:
                    break
                index = position + direction
                continue
            self._shown(index, source, model)
            return True
        if self.index < 0:
            self.nothing_loaded = True
        return False

    def _shown(self, index: int, source: Any, model: Model) -> None:
        self.loading = None
        self._reported.pop(id(source), None)
        for message in model.warnings:
            warn(message, source)
        position = self._position(source)
        self.index = index if position is None else position
        self.on_loaded(model, source)

    def _failed(self, source: Any, error: BaseException, outcome: str = "skipped") -> int | None:
        """Report the failure (once while it stays the same), told with its `outcome`
        ("FILE: what is wrong; skipped"); where `source` is now."""
        self.loading = None
        if isinstance(error, JobTimedOut):
            error = timed_out(source, error.seconds)
        if self._reported.get(id(source)) != str(error):
            line = report(source, error)
            self._reported[id(source)] = str(error)
            if self.on_report is not None:
                self.on_report(f"{line}; {outcome}")
        elif self.on_skip is not None:
            self.on_skip(f"{error}; {outcome}")
        return self._position(source)

    def _next_after_failure(
        self, source: Any, error: BaseException, direction: int, stop: Callable[[int], bool]
    ) -> None:
        position = self._failed(source, error)
        if position is not None:
            self._attempt(position + direction, direction, stop)
