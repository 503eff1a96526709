"""Slow work off the window's thread: loading files, building the reduced level of detail.

Jobs run on one worker thread (numpy and file I/O release the GIL, so the window keeps
answering); their results are handed back on the main thread by `collect`, because only
that thread may touch the OpenGL context. `wake` (glfw.post_empty_event in the window)
ends the window's wait for events when a job finishes.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any


class BackgroundWork:
    def __init__(self, wake: Callable[[], None] | None = None) -> None:
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="orbitview")
        self._jobs: list[tuple[Future, Callable[[Any], None], Callable[[BaseException], None]]] = []
        self._wake = wake

    def submit(
        self,
        work: Callable[[], Any],
        on_done: Callable[[Any], None],
        on_error: Callable[[BaseException], None],
    ) -> None:
        future = self._executor.submit(work)
        if self._wake is not None:
            future.add_done_callback(lambda _future: self._wake())
        self._jobs.append((future, on_done, on_error))

    def collect(self) -> bool:
        """Run the callbacks of finished jobs, in order; True if any finished."""
        finished, pending = [], []
        for job in self._jobs:  # one pass: a job finishing meanwhile stays for next time
            (finished if job[0].done() else pending).append(job)
        self._jobs = pending
        for future, on_done, on_error in finished:
            error = future.exception()
            if error is None:
                on_done(future.result())
            else:
                on_error(error)
        return bool(finished)

    def cancel_all(self) -> None:
        """Forget pending jobs (a newer file was asked for); running ones finish unseen."""
        for future, _, _ in self._jobs:
            future.cancel()
        self._jobs = []

    def shutdown(self) -> None:
        self.cancel_all()
        self._executor.shutdown(wait=False, cancel_futures=True)
