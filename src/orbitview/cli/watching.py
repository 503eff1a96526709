"""`orbitview FILE --screenshot out.png --watch`: the picture rewritten each time the file
changes on disk, for a CI preview or an editor's side panel. Each picture is written
beside the image and renamed into place (`save_png`): a reader never sees half of one.
A version that cannot be read is said in one line, the last good picture stays, and
the next good version is drawn; Ctrl-C ends it."""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from orbitview.errors import EXIT_OK, OrbitviewError, print_error


def run_watched_screenshot(path: Path, args: argparse.Namespace) -> int:
    """Draw `path` to `args.screenshot` now and after each change, until interrupted."""
    from orbitview.app.watch import changes, import_watchfiles
    from orbitview.cli.headless import check_image_name, run_screenshot

    import_watchfiles()
    check_image_name(args.screenshot)  # a wrong name is wrong for every version
    stop = threading.Event()
    _draw(path, args, run_screenshot)
    print(f"orbitview: watching {path} (Ctrl-C to stop)", file=sys.stderr, flush=True)
    try:
        for _ in changes(path, stop):
            _draw(path, args, run_screenshot)
    finally:
        stop.set()
    return EXIT_OK


def _draw(path: Path, args: argparse.Namespace, run_screenshot: Callable[..., int]) -> None:
    """One picture of the file as it is now; a failure is said, and the watch goes on."""
    try:
        run_screenshot(path, args)
    except OrbitviewError as error:
        print_error(error)
        print(
            "orbitview: the last good picture stays; waiting for the next version",
            file=sys.stderr,
            flush=True,
        )
        return
    print(f"orbitview: wrote {args.screenshot}", file=sys.stderr, flush=True)
