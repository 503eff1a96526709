"""A time limit on every load, so that a file that never finishes reading (a stalled
network drive, a device that blocks, a reader stuck in a loop) is reported instead of
hanging the program with nothing said.

A thread stuck in a read cannot be stopped from Python, so the load runs on a daemon
thread that is left behind when its time is up: it cannot keep the process from exiting.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from orbitview.errors import LoadError

#: Seconds a load may take unless `--load-timeout` says otherwise (0: no limit). Ample for
#: the biggest meshes measured (a 16M-triangle scan loads in 40 s on 2 cores).
DEFAULT_LOAD_TIMEOUT = 300.0

T = TypeVar("T")


def timed_out(source: Any, seconds: float) -> LoadError:
    """The error for a load of `source` that took longer than `seconds`."""
    return LoadError(
        f"still loading after {seconds:g} s; gave up",
        source if isinstance(source, str) or hasattr(source, "__fspath__") else None,
        "a network drive or a pipe may be stalled; for a huge file raise the limit with "
        "--load-timeout SECONDS, or 0 for none",
    )


def within(
    work: Callable[[], T],
    seconds: float | None,
    source: Any = None,
    meanwhile: Callable[[], None] | None = None,
) -> T:
    """`work()`'s result, or `timed_out(source, seconds)` raised once `seconds` pass.

    `seconds` of None or 0 means no limit (the work then runs on this thread). Ctrl-C
    still interrupts the wait. `meanwhile()`, if given, runs on this thread while the
    work runs on its own (before it, without a limit); it must not raise.
    """
    if not seconds:
        if meanwhile is not None:
            meanwhile()
        return work()
    outcome: list[Any] = []
    done = threading.Event()

    def run() -> None:
        try:
            outcome.append((True, work()))
        except BaseException as error:  # handed to the waiting thread, raised there
            outcome.append((False, error))
        done.set()

    started = time.monotonic()
    threading.Thread(target=run, name="orbitview-load", daemon=True).start()
    if meanwhile is not None:
        meanwhile()
    if not done.wait(max(seconds - (time.monotonic() - started), 0.0)):
        raise timed_out(source, seconds)
    ok, value = outcome[0]
    if not ok:
        raise value
    return value
