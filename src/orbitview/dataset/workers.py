"""Worker processes for `orbitview render`, each keeping one EGL context for many meshes.

A worker renders the meshes it is handed one at a time. One that dies on a file (the OOM
killer, a crash in a driver) or passes the per-file time limit is replaced by a fresh one,
and that file alone is reported as failed: the batch goes on. Each worker talks to the
parent over its own pipe, so killing one cannot leave a lock held that the others need (as
a shared queue's lock would be).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from orbitview.dataset.jobs import Job, OnView, Result, render_job, timed_out
from orbitview.dataset.remote import remove_downloads

#: How long the parent waits for a message before it checks the time limits (seconds).
_POLL_SECONDS = 0.1


def start_worker(parent: int) -> None:
    """In each worker process: Ctrl-C is the parent's to handle (it stops the workers),
    and the worker ends when the parent does, however it ends (SIGKILL included), instead
    of rendering on under PID 1 with its EGL context."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the parent stops a worker at once
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent was gone before prctl took effect
        os._exit(1)


def _serve(conn: Connection, parent: int) -> None:
    """A worker's loop: render each job sent, sending each view's record, then the result."""
    start_worker(parent)

    def report(record: dict[str, Any], rendered: bool) -> None:
        conn.send(("view", record, rendered))

    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if job is None:
            return
        conn.send(("done", render_job(job, report)))


@dataclass
class _Worker:
    process: Any  # multiprocessing.Process
    conn: Connection
    job: Job | None = None
    started: float = 0.0
    written: list[Path] = field(default_factory=list)  # the job's views reported so far


def _start(context: Any) -> _Worker:
    ours, theirs = context.Pipe()
    process = context.Process(target=_serve, args=(theirs, os.getpid()), daemon=True)
    process.start()
    theirs.close()
    return _Worker(process, ours)


def _end(worker: _Worker) -> None:
    """Kill a worker at once and reap it, and remove what it was downloading."""
    with contextlib.suppress(OSError, ValueError):
        worker.process.kill()
    worker.process.join(5)
    worker.conn.close()
    if worker.process.pid is not None:
        remove_downloads(worker.process.pid)


def _death(worker: _Worker) -> str:
    """Why a worker's pipe closed: its exit status, in words."""
    worker.process.join(5)
    code = worker.process.exitcode
    if code is not None and code < 0:
        name = signal.Signals(-code).name if -code in signal.valid_signals() else -code
        how = f"was killed by {name}"
        if -code == signal.SIGKILL:
            how += " (out of memory?)"
    else:
        how = f"exited with status {code}"
    return f"{worker.job.source if worker.job else '?'}: the worker process rendering it {how}"


def run_in_workers(
    jobs: list[Job],
    workers: int,
    on_view: OnView,
    stop: threading.Event,
    timeout: float | None = None,
) -> Iterator[tuple[Job, Result]]:
    """Each job's result as it comes back, rendered by `workers` processes; `on_view` gets
    each view as it is written. Once `stop` is set no new job is handed out (those in hand
    finish). A job past `timeout` seconds, or whose worker dies, comes back as a failure
    and its worker is replaced."""
    context = multiprocessing.get_context()
    pending = deque(jobs)
    pool = [_start(context) for _ in range(max(1, min(workers, len(jobs))))]
    finished = False
    try:
        while True:
            for index, worker in enumerate(pool):
                if worker.job is None and pending and not stop.is_set():
                    pool[index] = _hand(worker, pending.popleft(), context)
            busy = [worker for worker in pool if worker.job is not None]
            if not busy:
                break
            ready = set(wait([worker.conn for worker in busy], _POLL_SECONDS))
            for index, worker in enumerate(pool):
                if worker.job is None:
                    continue
                outcome = _outcome(worker, worker.conn in ready, on_view, timeout)
                if outcome is None:
                    continue
                job, result, replace = outcome
                worker.job = None
                if replace:
                    _end(worker)
                    pool[index] = _start(context)
                yield job, result
        finished = True
    finally:
        for worker in pool:
            if finished:  # a clean end: each worker returns from its loop
                with contextlib.suppress(OSError):
                    worker.conn.send(None)
                worker.process.join(5)
            _end(worker)  # else (Ctrl-C, an error): at once, mid-mesh


def _hand(worker: _Worker, job: Job, context: Any) -> _Worker:
    """Send `job` to an idle worker; one that died while idle is replaced first."""
    try:
        worker.conn.send(job)
    except OSError:  # a broken pipe: it died between two meshes
        _end(worker)
        worker = _start(context)
        worker.conn.send(job)
    worker.job, worker.started, worker.written = job, time.monotonic(), []
    return worker


def _outcome(
    worker: _Worker, readable: bool, on_view: OnView, timeout: float | None
) -> tuple[Job, Result, bool] | None:
    """What one busy worker has to say: None while its job goes on, else (job, result,
    whether the worker must be replaced)."""
    job = worker.job
    assert job is not None
    if readable:
        try:
            while worker.conn.poll():
                kind, *payload = worker.conn.recv()
                if kind == "done":
                    return job, payload[0], False
                record, rendered = payload
                if rendered:
                    worker.written.append(job.out_dir / record["image"])
                on_view(record, rendered)
        except (EOFError, OSError):  # the worker died mid-job
            return job, Result(job.source, worker.written, _death(worker)), True
    if timeout and time.monotonic() - worker.started > timeout:
        result = timed_out(job, timeout, "worker")
        result.written = worker.written
        return job, result, True
    return None
