"""`--watch`: a file rewritten on disk (by a script, a CAD program, an editor) is loaded
again once its writer has finished.

The `watchfiles` package (inotify on Linux, the native watchers on macOS and Windows)
watches the file's folder, so that a file replaced by a rename, or deleted and written
anew, is seen as well as one rewritten in place. Nothing polls while the file stays as it
is: an idle watched window costs no CPU. After a change, the file counts as finished once
its size and time have stayed the same for `SETTLE_SECONDS` (a half-written file then
waits for the rest) or when it is gone (the reload says so; the model shown stays).
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from orbitview.errors import OrbitviewError

#: How long a changed file's size and time must stay the same before it is loaded.
SETTLE_SECONDS = 0.3
#: How often a changed file is looked at while it settles.
SETTLE_STEP = 0.05
#: How long `FileWatcher.close` waits for its thread (the watcher looks at its stop
#: signal every 50 ms).
JOIN_SECONDS = 2.0


def import_watchfiles() -> Any:
    """The `watchfiles` module, or an error that says how to install it."""
    try:
        import watchfiles
    except ImportError:
        raise OrbitviewError(
            "--watch needs the watchfiles package, which is not installed",
            hint='pip install "orbitview[watch]"',
        ) from None
    return watchfiles


def _state(path: Path) -> tuple[int, int] | None:
    """(size, modification time in ns) of `path`, None when it is not there."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    return info.st_size, info.st_mtime_ns


def settled(path: Path, stop: threading.Event | None = None) -> bool:
    """Wait until `path` stays the same for `SETTLE_SECONDS` (or is gone); False when
    `stop` was set meanwhile."""
    stop = stop or threading.Event()  # never set: a plain wait
    last, since = _state(path), time.monotonic()
    while time.monotonic() - since < SETTLE_SECONDS:
        if stop.wait(SETTLE_STEP):
            return False
        now = _state(path)
        if now != last:
            last, since = now, time.monotonic()
    return True


def changes(path: Path, stop: threading.Event) -> Iterator[None]:
    """One item each time `path` has changed and settled, until `stop` is set."""
    watchfiles = import_watchfiles()
    target = os.path.abspath(path)

    def about_the_file(_change: Any, changed: str) -> bool:
        return os.path.abspath(changed) == target

    folder = os.path.dirname(target)
    for _batch in watchfiles.watch(
        folder, watch_filter=about_the_file, stop_event=stop, step=50, debounce=400
    ):
        if settled(path, stop):
            yield None


class FileWatcher:
    """Calls `on_change()` (on its own thread) each time the watched file has changed and
    settled; `watch(path)` points it at another file, `close()` stops it."""

    def __init__(self, on_change: Callable[[], None]) -> None:
        import_watchfiles()  # said before any window opens
        self.on_change = on_change
        self.path: Path | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def watch(self, path: Path | None) -> None:
        """Watch `path` from now on (None: nothing); the same file goes on as it is."""
        if path is not None:
            path = Path(path)
        if path == self.path:
            return
        self.close()
        self.path = path
        if path is None:
            return
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(path, self._stop), name="orbitview-watch", daemon=True
        )
        self._thread.start()

    def _run(self, path: Path, stop: threading.Event) -> None:
        for _ in changes(path, stop):
            if not stop.is_set():
                self.on_change()

    def close(self) -> None:
        """Stop watching, and wait (briefly) for the thread: one left inside the watcher
        when the interpreter exits can abort the process."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=JOIN_SECONDS)
        self._thread = None
        self.path = None
