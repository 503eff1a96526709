"""Running a dataset's jobs: on worker processes, on a Ray cluster, or in this process;
counting each file's result into the tally as it comes back, and saying how far it is.

Bad files are counted (and recorded in the manifest) and skipped, or with `strict` stop
the batch: no new mesh is started, those already in hand finish, as `make` does without -k.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orbitview.dataset.config import MAX_DEFAULT_JOBS
from orbitview.dataset.jobs import Job, OnView, Result, render_job
from orbitview.dataset.manifest import Manifest
from orbitview.io.image import PARTIAL_PATTERN

#: How often a run into a URL uploads its manifest (a killed run loses at most this much
#: of it; the rerun records those views again, without drawing them).
PUBLISH_SECONDS = 30.0


class DatasetProgress:
    """What a dataset render reports as it goes (the command line draws a bar of views and
    prints each failure); this base class reports nothing. Called on the calling thread."""

    def listed(self, files: int) -> None:
        """`files` mesh files are found so far: the inputs are being listed (before
        `start`; a folder of 100,000 files takes seconds)."""

    def start(self, views: int) -> None:
        """The run renders `views` views in all."""

    def advance(self, views: int) -> None:
        """`views` more are done: written, or lost with a file that failed."""

    def failed(self, error: str) -> None:
        """A file failed (it is skipped); `error` says why, in one line."""

    def close(self) -> None:
        """The run is over, or stopped by an error or Ctrl-C."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run: how many views it wrote (each whole: a rerun renders only
    the others)."""

    def __init__(self, written: int, views: int) -> None:
        super().__init__(written, views)
        self.written, self.views = written, views


@dataclass
class DatasetTally:
    """What a dataset render did: the command's summary line and exit status."""

    files: int = 0  # mesh files with views to render in this run
    done: int = 0  # files whose result came back
    rendered: int = 0  # views written
    meshes: int = 0  # files rendered, at least one view of each
    already_there: int = 0  # views in the output folder before the run: not rendered again
    failed: int = 0  # files skipped: unreadable, unwritable, or lost with a worker
    failed_views: int = 0  # the views those files did not get
    stopped: bool = False  # `strict` stopped at the first file that failed
    errors: list[str] = field(default_factory=list)  # each failed file's message
    out: str = ""  # the output folder, or its URL

    @property
    def ok(self) -> bool:
        """Every file was rendered."""
        return not self.failed


def default_jobs(meshes: int) -> int:
    """Worker processes for `meshes` files: one per core this process may use (on 2 cores
    with llvmpipe, two workers render a folder 1.46x as fast as one), at most
    MAX_DEFAULT_JOBS."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, meshes, MAX_DEFAULT_JOBS))


def _count(
    tally: DatasetTally,
    job: Job,
    result: Result,
    progress: DatasetProgress,
    manifest: Manifest | None,
) -> None:
    """Count one file's result; a failed file's views count as done, its error is
    recorded in the manifest (as one line)."""
    tally.done += 1
    tally.rendered += len(result.written)
    if result.error:
        tally.failed += 1
        tally.failed_views += job.view_count - len(result.written)
        tally.errors.append(result.error)
        progress.advance(job.view_count - len(result.written))
        progress.failed(result.error)
        if manifest is not None:
            error = " ".join(result.error.split())
            manifest.write({"type": "failure", "mesh": str(job.source), "error": error})
    elif result.written:
        tally.meshes += 1


def _in_process(
    jobs: list[Job], on_view: OnView, stop: threading.Event
) -> Iterator[tuple[Job, Result]]:
    """The jobs one after the other in this process (one worker and no time limit)."""
    for job in jobs:
        if stop.is_set():
            return
        yield job, render_job(job, on_view)


def run_jobs(
    jobs: list[Job],
    workers: int | None,
    strict: bool,
    out: Path,
    manifest: Manifest | None = None,
    timeout: float | None = None,
    ray: str | None = None,
    publish: Callable[[], None] | None = None,
    progress: DatasetProgress | None = None,
) -> DatasetTally:
    """Render the jobs, telling `progress` of each view: on the Ray cluster at `ray` if
    given, else on `workers` processes (or in this process for one and no time limit;
    None: one per core); each view's record goes into `manifest` as it comes back, and
    `publish` (uploading it) is called at most every PUBLISH_SECONDS."""
    from orbitview.dataset.workers import run_in_workers

    progress = progress or DatasetProgress()
    views = sum(job.view_count for job in jobs)
    progress.start(views)
    tally = DatasetTally(files=len(jobs))
    stop = threading.Event()
    published = [time.monotonic()]
    written = [0]  # views whose record came back, for the line after a Ctrl-C

    def on_view(record: dict[str, Any], rendered: bool) -> None:
        if manifest is not None:
            manifest.write(record)
        written[0] += rendered
        if publish is not None and time.monotonic() - published[0] > PUBLISH_SECONDS:
            publish()
            published[0] = time.monotonic()
        if rendered:
            progress.advance(1)

    if ray is not None:
        from orbitview.dataset.onray import run_on_ray

        results = run_on_ray(jobs, ray, workers, on_view, stop, timeout)
    elif workers == 1 and not timeout:
        results = _in_process(jobs, on_view, stop)
    else:
        results = run_in_workers(jobs, workers or default_jobs(len(jobs)), on_view, stop, timeout)
    try:
        for job, result in results:
            _count(tally, job, result, progress, manifest)
            if result.error and strict and not tally.stopped:
                tally.stopped = True
                stop.set()
        return tally
    except KeyboardInterrupt:
        raise Interrupted(written[0], views) from None
    finally:
        progress.close()
        # the hidden files a worker stopped mid-write leaves (see io/image.partial_name)
        for partial in out.glob(PARTIAL_PATTERN.format(stem="*", suffix="*")):
            partial.unlink(missing_ok=True)
