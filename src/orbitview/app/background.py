"""Slow work off the window's thread: loading files, building the reduced level of detail.

Jobs run in order on one worker thread (numpy and file I/O release the GIL, so the window
keeps answering); their results are handed back on the main thread by `collect`, because
only that thread may touch the OpenGL context. `wake` (glfw.post_empty_event in the
window) ends the window's wait for events when a job finishes or runs out of time.

A job may have a time limit. One that overruns it (a load stuck reading a stalled drive)
is reported as `JobTimedOut`, and its thread, which Python cannot stop, is left behind: a
fresh worker takes the jobs queued after it. Workers are daemon threads, so a stuck one
never keeps the process from exiting when the window closes.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any


class JobTimedOut(Exception):
    """A background job ran past its time limit (seconds in `args[0]`)."""

    @property
    def seconds(self) -> float:
        return self.args[0]


@dataclass
class _Job:
    work: Callable[[], Any]
    on_done: Callable[[Any], None]
    on_error: Callable[[BaseException], None]
    time_limit: float | None
    future: Future = field(default_factory=Future)
    started: float | None = None  # time.monotonic() when the worker began it

    def overdue(self, now: float) -> bool:
        return (
            self.time_limit is not None
            and self.started is not None
            and not self.future.done()
            and now - self.started >= self.time_limit
        )


class _Worker:
    """One daemon thread running the jobs put on its queue, until it is retired."""

    def __init__(self, wake: Callable[[], None] | None) -> None:
        self.jobs: queue.SimpleQueue[_Job | None] = queue.SimpleQueue()
        self.retired = threading.Event()
        self._wake = wake
        threading.Thread(target=self._serve, name="orbitview-background", daemon=True).start()

    def _serve(self) -> None:
        while not self.retired.is_set():
            job = self.jobs.get()
            if job is None or self.retired.is_set():
                return
            if not job.future.set_running_or_notify_cancel():
                continue  # cancelled while queued
            job.started = time.monotonic()
            alarm = None
            if job.time_limit is not None and self._wake is not None:
                alarm = threading.Timer(job.time_limit, self._wake)
                alarm.daemon = True
                alarm.start()
            try:
                job.future.set_result(job.work())
            except BaseException as error:  # handed to the main thread by collect()
                job.future.set_exception(error)
            if alarm is not None:
                alarm.cancel()

    def retire(self) -> None:
        """Stop after the job in hand (at once if idle); queued jobs are not run."""
        self.retired.set()
        self.jobs.put(None)


class BackgroundWork:
    def __init__(self, wake: Callable[[], None] | None = None) -> None:
        self._wake = wake
        self._worker = _Worker(wake)
        self._jobs: list[_Job] = []

    def submit(
        self,
        work: Callable[[], Any],
        on_done: Callable[[Any], None],
        on_error: Callable[[BaseException], None],
        time_limit: float | None = None,
    ) -> None:
        """Queue `work`; `on_done(result)` or `on_error(exception)` follows in `collect`.
        With `time_limit` (seconds from when it starts), an overrun is `JobTimedOut`."""
        job = _Job(work, on_done, on_error, time_limit or None)
        if self._wake is not None:
            job.future.add_done_callback(lambda _future: self._wake())
        self._jobs.append(job)
        self._worker.jobs.put(job)

    def collect(self) -> bool:
        """Run the callbacks of finished (or overdue) jobs, in order; True if any."""
        now = time.monotonic()
        finished, pending = [], []
        for job in self._jobs:  # one pass: a job finishing meanwhile stays for next time
            (finished if job.future.done() or job.overdue(now) else pending).append(job)
        self._jobs = pending
        for job in finished:
            if not job.future.done():  # overdue: leave its thread, move the rest on
                self._replace_worker()
                job.on_error(JobTimedOut(job.time_limit))
            elif job.future.cancelled():
                continue
            elif job.future.exception() is None:
                job.on_done(job.future.result())
            else:
                job.on_error(job.future.exception())
        return bool(finished)

    def _replace_worker(self) -> None:
        self._worker.retire()
        self._worker = _Worker(self._wake)
        for job in self._jobs:
            if job.started is None and not job.future.done():
                self._worker.jobs.put(job)

    def cancel_all(self) -> None:
        """Forget pending jobs (a newer file was asked for); running ones finish unseen."""
        for job in self._jobs:
            job.future.cancel()
        self._jobs = []

    def shutdown(self) -> None:
        self.cancel_all()
        self._worker.retire()
