"""`orbitview render`: many views of many meshes, for datasets and thumbnails.

Each worker process keeps one EGL context and uploads each mesh once, then renders its
N views, reporting each view as it is written (the progress bar counts views, not meshes).
Bad files are reported (one line each) and skipped, or with --strict stop the batch; a
summary ends the run, and the exit status says whether every file was rendered.

A rerun skips the views whose PNGs are there already (they are written whole or not at
all), and OUT/manifest.jsonl records each view as it comes back (see manifest.py).
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orbitview.cli.render_options import MAX_DEFAULT_JOBS, build_parser, check_options
from orbitview.dataset.jobs import (
    Job,
    OnView,
    Result,
    render_job,
)
from orbitview.dataset.manifest import MANIFEST_NAME, Manifest
from orbitview.errors import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    OrbitviewError,
    counted,
    format_error,
)
from orbitview.io.image import PARTIAL_PATTERN

#: How often a run into a URL uploads its manifest (a killed run loses at most this much
#: of it; the rerun records those views again, without drawing them).
PUBLISH_SECONDS = 30.0


def read_list(name: str) -> list[str]:
    """The paths of a --from list: one a line, blank lines and # comments skipped; `-`
    reads stdin."""
    try:
        text = sys.stdin.read() if name == "-" else Path(name).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        reason = getattr(error, "strerror", None) or str(error)
        raise OrbitviewError(
            f"cannot read the list: {reason}", Path(name), "give a text file, one path a line"
        ) from None
    lines = (line.strip() for line in text.splitlines())
    return [line for line in lines if line and not line.startswith("#")]


def collect_sources(inputs: Iterable[str], recursive: bool = False) -> list[Path | str]:
    """Files as given; every mesh file in a folder given (and in its subfolders, if
    `recursive`), sorted; and the files a glob matches (`**` spans folders), sorted. A glob
    that matches nothing is an error, as a missing file is."""
    from orbitview.dataset.remote import expand, is_url
    from orbitview.io.files import mesh_files_in, supported_formats

    sources: list[Path | str] = []
    for name in inputs:
        if is_url(name):
            sources.extend(expand(name, recursive, set(supported_formats())))
            continue
        item = Path(name)
        if item.is_dir():
            sources.extend(mesh_files_in(item, recursive))
        elif not item.exists() and glob.has_magic(str(item)):
            matches = sorted(glob.glob(str(item), recursive=True))
            if not matches:
                raise OrbitviewError(
                    f"no files match {str(item)!r}",
                    hint="check the pattern; quote it, so that orbitview expands it "
                    "(** spans folders)",
                )
            sources.extend(Path(m) for m in matches if not Path(m).is_dir())
        else:
            sources.append(item)
    return sources


def unique_labels(sources: list[Path | str]) -> list[str]:
    """Output names: the file's stem, or stem plus extension and folders where two
    files would otherwise write the same PNGs (part.stl and part.obj, a/x.ply and b/x.ply)."""
    from orbitview.dataset.remote import name_of

    names = [name_of(s) for s in sources]
    stems = [s.stem for s in names]
    labels = []
    for source, stem in zip(names, stems, strict=False):
        if stems.count(stem) == 1:
            labels.append(stem)
            continue
        parts = [*source.parent.parts[-2:], source.name]
        labels.append("_".join(p for p in parts if p not in ("/", ".", "")).replace(".", "_"))
    seen: dict[str, int] = {}
    for i, label in enumerate(labels):  # still the same (the same file twice): number them
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            labels[i] = f"{label}_{seen[label]}"
    return labels


def default_jobs(meshes: int) -> int:
    """Worker processes for `meshes` files: one per core this process may use (on 2 cores
    with llvmpipe, two workers render a folder 1.46x as fast as one), at most
    MAX_DEFAULT_JOBS."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, meshes, MAX_DEFAULT_JOBS))


def make_jobs(args: argparse.Namespace, sources: list[Path]) -> list[Job]:
    """One job per mesh file, carrying every option the worker needs."""
    return [
        Job(
            source,
            label,
            args.out,
            args.views,
            args.size,
            args.up,
            args.elevation,
            args.background,
            args.load_timeout,
            args.max_unpacked,
            standard_views=tuple(dict.fromkeys(args.view or ())),  # in order, each once
            flat=args.flat,
            wireframe=args.wireframe,
            crease_deg=args.crease,
            depth=args.depth,
            mask=args.mask,
            out_url=args.out_url,
        )
        for source, label in zip(sources, unique_labels(sources), strict=False)
    ]


def plan_resume(
    jobs: list[Job],
    manifest: Manifest,
    force: bool,
    there: Callable[[Path], bool] = Path.is_file,
) -> tuple[list[Job], int]:
    """Mark in each job the views already there: a final-named PNG is complete (it is
    renamed into place whole), and one the manifest records too is left alone (one it
    does not is recorded, not drawn). With `force`, nothing is there. Returns the jobs
    with anything left to do, and how many views are already there."""
    from dataclasses import replace

    if force:
        return jobs, 0
    recorded = manifest.recorded_views()
    todo, found = [], 0
    for job in jobs:
        skip, record_only = set(), set()
        for suffix in job.suffixes():
            path = job.image(suffix)
            if not all(there(output) for output in job.outputs(suffix)):
                continue
            key = (str(job.source), path.relative_to(job.out_dir).as_posix())
            (skip if key in recorded else record_only).add(suffix)
        found += len(skip) + len(record_only)
        if len(skip) < len(job.suffixes()):  # all there and recorded: not even loaded
            todo.append(replace(job, skip=frozenset(skip), record_only=frozenset(record_only)))
    return todo, found


@dataclass
class Tally:
    """What a batch did, for its summary line and exit status."""

    total: int
    manifest: Manifest | None = None  # where failures are recorded
    done: int = 0  # files whose result came back
    written: int = 0  # PNGs
    meshes: int = 0  # files rendered, at least one view of each
    there: int = 0  # views already in the output folder: not rendered again
    failed: int = 0  # files skipped: unreadable, unwritable, or lost with a worker
    failed_views: int = 0  # the views those files did not get
    stopped: bool = False  # --strict stopped at the first bad file

    def add(self, job: Job, result: Result, bar: Any) -> None:
        """Count one file's result; a failed file's views count as done on the bar."""
        from tqdm import tqdm

        self.done += 1
        self.written += len(result.written)
        if result.error:
            self.failed += 1
            self.failed_views += job.view_count - len(result.written)
            bar.update(job.view_count - len(result.written))
            tqdm.write(format_error(result.error), file=sys.stderr)
            self.record_failure(job, result.error)
        elif result.written:
            self.meshes += 1

    def record_failure(self, job: Job, error: str) -> None:
        if self.manifest is not None:
            error = " ".join(error.split())  # one line
            self.manifest.write({"type": "failure", "mesh": str(job.source), "error": error})

    def summary(self, out: Path) -> str:
        text = (
            f"orbitview: rendered {counted(self.written, 'view')} of "
            f"{counted(self.meshes, 'mesh')} into {out}"
        )
        if self.there:
            text += f"; {counted(self.there, 'view')} already there"
        if self.failed:
            text += (
                f"; {counted(self.failed, 'file')} skipped "
                f"({counted(self.failed_views, 'view')} failed)"
            )
        if self.stopped:
            left = self.total - self.done
            text += "; stopped at the first bad file (--strict)"
            text += f": {counted(left, 'file')} not rendered" if left else ""
        return text


def _collect(
    results: Iterator[tuple[Job, Result]], tally: Tally, bar: Any, strict: bool, stop: Any
) -> Tally:
    """Count each result as it comes back. With `strict`, the first bad file sets `stop`:
    no new mesh is started, and those already in hand finish, as `make` does without -k."""
    for job, result in results:
        tally.add(job, result, bar)
        if result.error and strict and not tally.stopped:
            tally.stopped = True
            stop.set()
    return tally


def _in_process(jobs: list[Job], on_view: OnView, stop: Any) -> Iterator[tuple[Job, Result]]:
    """The jobs one after the other in this process (--jobs 1 without --timeout)."""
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
) -> Tally:
    """Render the jobs with a progress bar of views: on the Ray cluster at `ray` if given,
    else on `workers` processes (or in this process for one and no time limit; None: one
    per core); each view's record goes into `manifest` as it comes back, and `publish`
    (uploading it) is called at most every PUBLISH_SECONDS."""
    import threading

    from orbitview.dataset.workers import run_in_workers
    from orbitview.io.progress import progress_bar

    total = sum(job.view_count for job in jobs)
    bar = progress_bar(None, total, "orbitview render", "view")
    tally = Tally(len(jobs), manifest)
    stop = threading.Event()

    published = [time.monotonic()]

    def on_view(record: dict[str, Any], rendered: bool) -> None:
        if manifest is not None:
            manifest.write(record)
        if publish is not None and time.monotonic() - published[0] > PUBLISH_SECONDS:
            publish()
            published[0] = time.monotonic()
        if rendered:
            bar.update(1)

    if ray is not None:
        from orbitview.dataset.onray import run_on_ray

        results = run_on_ray(jobs, ray, workers, on_view, stop, timeout)
    elif workers == 1 and not timeout:
        results = _in_process(jobs, on_view, stop)
    else:
        results = run_in_workers(jobs, workers or default_jobs(len(jobs)), on_view, stop, timeout)
    try:
        return _collect(results, tally, bar, strict, stop)
    finally:
        bar.close()
        # the hidden files a worker stopped mid-write leaves (see io/image.partial_name)
        for partial in out.glob(PARTIAL_PATTERN.format(stem="*", suffix="*")):
            partial.unlink(missing_ok=True)


def _output_folder(args: argparse.Namespace) -> Any:
    """Make the output folder; for a URL, a local staging folder holding its manifest,
    and the remote.OutputFolder it stands for (else None). Sets args.out and args.out_url."""
    from orbitview.dataset.remote import OutputFolder, is_url

    output = None
    args.out_url = None
    if is_url(args.out):
        output = OutputFolder(args.out)
        args.out_url, args.out = output.url, output.staging
        output.fetch(MANIFEST_NAME)
        return output
    args.out = Path(args.out)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot make the output folder: {exc.strerror or exc}",
            args.out,
            "give a folder that can be created or written",
        ) from None
    return output


def _write_table(manifest: Manifest, path: Path) -> None:
    from orbitview.dataset.manifest import write_parquet

    try:
        write_parquet(manifest.records(), path)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot write the Parquet manifest: {exc.strerror or exc}", path
        ) from None


def main(argv: list[str]) -> int:
    """Entry point of `orbitview render`: 0 if every file was rendered, else 2."""
    args = build_parser().parse_args(argv)
    check_options(args)
    inputs = list(args.inputs)
    for name in args.lists:
        inputs.extend(read_list(name))
    if not args.inputs and not args.lists:
        raise OrbitviewError("give mesh files or folders to render, or --from LIST")
    sources = collect_sources(inputs, args.recursive)
    if not sources:
        from orbitview.io.files import supported_formats

        names = ", ".join(str(p) for p in inputs) or ", ".join(args.lists)
        raise OrbitviewError(
            f"no mesh files found in {names} (looked for the extensions "
            f"{', '.join(supported_formats())})"
        )
    output = _output_folder(args)
    try:
        manifest = Manifest(args.out)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot read the manifest: {exc.strerror or exc}", args.out / MANIFEST_NAME
        ) from None
    exists = Path.is_file
    if output is not None:
        names = output.names()
        exists = lambda path: path.relative_to(args.out).as_posix() in names  # noqa: E731
    jobs, there = plan_resume(make_jobs(args, sources), manifest, args.force, exists)
    redo = [
        (str(job.source), job.image(suffix).relative_to(job.out_dir).as_posix())
        for job in jobs
        for suffix in job.suffixes()
        if suffix not in job.skip and suffix not in job.record_only
    ]
    try:
        manifest.open(redo, retried=[str(job.source) for job in jobs])
    except OSError as exc:
        raise OrbitviewError(
            f"cannot write the manifest: {exc.strerror or exc}", manifest.path
        ) from None
    publish = None if output is None else lambda: output.put(MANIFEST_NAME)
    try:
        tally = run_jobs(
            jobs, args.jobs, args.strict, args.out, manifest, args.timeout, args.ray, publish
        )
    finally:
        manifest.close()
        if output is not None:
            output.put(MANIFEST_NAME)
            output.close()
    if args.manifest is not None:
        _write_table(manifest, args.manifest)
    tally.there = there
    print(tally.summary(args.out_url or args.out), file=sys.stderr)
    return EXIT_BAD_INPUT if tally.failed else EXIT_OK
