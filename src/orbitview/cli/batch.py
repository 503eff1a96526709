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
import concurrent.futures
import math
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pyglm import glm

from orbitview.camera.camera import Camera
from orbitview.camera.views import UP_AXES, VIEW_NAMES
from orbitview.cli.manifest import MANIFEST_NAME, Manifest, file_sha256, matrix_rows
from orbitview.errors import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    OrbitviewError,
    counted,
    format_error,
    print_error,
)
from orbitview.io.headers import MAX_UNPACKED_BYTES
from orbitview.io.image import PARTIAL_PATTERN
from orbitview.mesh.normals import DEFAULT_CREASE_DEG

DEFAULT_ELEVATION_DEG = 25.0
DEFAULT_VIEWS = 8
#: Worker processes by default: one per core, but each holds a context and a mesh.
MAX_DEFAULT_JOBS = 8


def ring_orientations(
    count: int, elevation_deg: float = DEFAULT_ELEVATION_DEG, up: str = "y"
) -> list[glm.quat]:
    """`count` views evenly around the up axis, looking down at `elevation_deg`: the
    turntable's yaw and pitch, with the model's up axis turned to +y first."""
    from orbitview.camera.trackball import turntable_quat
    from orbitview.camera.views import up_rotation

    pitch = math.radians(elevation_deg)
    return [
        glm.normalize(turntable_quat(-2.0 * math.pi * k / count, pitch) * up_rotation(up))
        for k in range(count)
    ]


@dataclass
class Job:
    source: Path
    label: str  # unique among the batch's files: names its PNGs
    out_dir: Path
    views: int
    size: tuple[int, int]
    up: str
    elevation: float
    background: tuple[float, float, float] | None = None  # None: the default gradient
    load_timeout: float | None = None  # seconds; None or 0: no limit
    max_unpacked: int | None = MAX_UNPACKED_BYTES  # bytes a 3MF may unpack to; None: any
    standard_views: tuple[str, ...] = ()  # --view names: these instead of the ring
    flat: bool = False
    wireframe: bool = False
    crease_deg: float = DEFAULT_CREASE_DEG
    skip: frozenset[str] = frozenset()  # suffixes of views there and recorded: left alone
    record_only: frozenset[str] = frozenset()  # there but not recorded: recorded, not drawn

    def suffixes(self) -> list[str]:
        """The name suffix of each view, in order: the --view names, else 000, 001, ..."""
        return list(self.standard_views) or [f"{k:03d}" for k in range(self.views)]

    def image(self, suffix: str) -> Path:
        return self.out_dir / f"{self.label}_{suffix}.png"

    @property
    def view_count(self) -> int:
        """The PNGs this job writes: what the progress bar counts."""
        return len(self.suffixes()) - len(self.skip) - len(self.record_only)


@dataclass
class Result:
    source: Path
    written: list[Path]
    error: str | None = None


_worker_renderer = None


def _renderer(size: tuple[int, int]):
    global _worker_renderer
    from orbitview.gl.offscreen import OffscreenRenderer

    if _worker_renderer is None:
        _worker_renderer = OffscreenRenderer(size)
    _worker_renderer.resize(size)
    return _worker_renderer


def _style(job: Job) -> Any:
    from orbitview.gl.renderer import RenderStyle

    style = RenderStyle(wireframe=job.wireframe, flat_shading=job.flat)
    return style if job.background is None else style.with_background(job.background)


def _cameras(job: Job, bounds: Any, up: str) -> list[tuple[str, Camera]]:
    """(name suffix, camera) of each PNG: the --view names, else the ring of --views."""
    from orbitview.camera.views import start_camera

    aspect = job.size[0] / job.size[1]
    if job.standard_views:
        return [(name, start_camera(bounds, name, up, aspect)) for name in job.standard_views]
    return [
        (f"{k:03d}", Camera(orientation=orientation).fit(bounds, aspect=aspect))
        for k, orientation in enumerate(ring_orientations(job.views, job.elevation, up))
    ]


def _view_record(
    job: Job, index: int, path: Path, camera: Camera, offscreen: Any, digest: str
) -> dict[str, Any]:
    """The manifest's line for one view, with the clip planes the renderer really used."""
    near, far = offscreen.renderer.clip_planes(camera)
    projection = camera.projection_matrix(job.size[0] / job.size[1], near, far)
    return {
        "type": "view",
        "mesh": str(job.source),
        "sha256": digest,
        "view": index,
        "image": path.relative_to(job.out_dir).as_posix(),
        "camera": camera.to_dict(),
        "view_matrix": matrix_rows(camera.view_matrix()),
        "projection_matrix": matrix_rows(projection),
        "size": list(job.size),
        "seconds": None,
    }


#: Called with each view's manifest record and whether it was rendered (or only recorded).
OnView = Callable[[dict[str, Any], bool], None]


def render_job(job: Job, on_view: OnView | None = None) -> Result:
    """Render one mesh's views but those in `job.skip`, calling `on_view` with each one's
    manifest record after its PNG (the progress bar, the manifest); the views in
    `job.record_only` are recorded without drawing them. Errors come back as text, never
    as an exception."""
    from orbitview.camera.views import resolve_up
    from orbitview.io.image import save_png
    from orbitview.io.loader import load
    from orbitview.io.timelimit import within

    try:
        model = within(
            lambda: load(job.source, job.crease_deg, max_unpacked=job.max_unpacked),
            job.load_timeout,
            job.source,
        )
        offscreen = _renderer(job.size)
        offscreen.style = _style(job)
        offscreen.set_model(model)
        up = resolve_up(job.up, model.up)
        digest = file_sha256(job.source)
        written = []
        for index, (suffix, camera) in enumerate(_cameras(job, model.bounds, up)):
            if suffix in job.skip:
                continue
            path = job.image(suffix)
            record = _view_record(job, index, path, camera, offscreen, digest)
            rendered = suffix not in job.record_only
            if rendered:
                start = time.perf_counter()
                try:
                    save_png(offscreen.render(camera), path)
                except OSError as error:  # the output's fault, not the mesh's: say so
                    reason = error.strerror or str(error)
                    return Result(job.source, written, f"{path}: cannot write the image: {reason}")
                record["seconds"] = round(time.perf_counter() - start, 6)
                written.append(path)
            if on_view is not None:
                on_view(record, rendered)
        return Result(job.source, written)
    except OrbitviewError as error:
        return Result(job.source, [], str(error))
    except Exception as error:  # one bad mesh must not stop the batch
        return Result(job.source, [], f"{job.source}: {type(error).__name__}: {error}")


def read_list(name: str) -> list[Path]:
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
    return [Path(line) for line in lines if line and not line.startswith("#")]


def collect_sources(inputs: Iterable[Path]) -> list[Path]:
    """Files as given, plus every readable mesh file inside given folders (sorted)."""
    from orbitview.io.files import mesh_files_in

    sources: list[Path] = []
    for item in inputs:
        sources.extend(mesh_files_in(item) if item.is_dir() else [item])
    return sources


def unique_labels(sources: list[Path]) -> list[str]:
    """Output names: the file's stem, or stem plus extension and folders where two
    files would otherwise write the same PNGs (part.stl and part.obj, a/x.ply and b/x.ply)."""
    stems = [s.stem for s in sources]
    labels = []
    for source, stem in zip(sources, stems, strict=False):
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


#: In a worker process: the queue each written view is reported on (see `start_worker`).
_worker_views: Any = None


def start_worker(parent: int, views: Any = None) -> None:
    """In each worker process: Ctrl-C is the parent's to handle (it stops the workers),
    and the worker ends when the parent does, however it ends (SIGKILL included), instead
    of rendering on under PID 1 with its EGL context. Each view written is put on `views`
    (a multiprocessing SimpleQueue) for the parent's progress bar."""
    global _worker_views
    _worker_views = views
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the parent stops a worker at once
    if sys.platform.startswith("linux"):
        import contextlib
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent was gone before prctl took effect
        os._exit(1)


def _render_in_worker(job: Job) -> Result:
    """`render_job` in a worker process, reporting each view to the parent."""
    if _worker_views is None:
        return render_job(job)
    return render_job(job, lambda record, rendered: _worker_views.put((record, rendered)))


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End the workers now, mid-mesh (`shutdown` would let them finish what is queued)."""
    stop = getattr(pool, "terminate_workers", None)  # Python 3.14
    if stop is not None:
        stop()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


DESCRIPTION = """\
Render views around each mesh into a folder of PNGs: a ring of --views N around the up
axis (STEM_000.png, STEM_001.png, ...), or the standard views that --view names
(STEM_iso.png). A worker process per core; each loads a mesh once for all its views.
A rerun renders only the views missing from --out (--force: all of them again), and
OUT/manifest.jsonl records each view's mesh, camera and matrices as it is written."""

EPILOG = """\
examples:
  orbitview render meshes/ --out thumbs/    8 views of every mesh in meshes/ and below
  orbitview render part.stl scan.ply --views 36 --size 256x256 --out views/
  orbitview render meshes/ --view iso --out thumbs/
                                            one iso thumbnail per mesh
  orbitview render meshes/ --view front --view top --flat --wireframe --out sheets/
  orbitview render meshes/ --out thumbs/ --strict
                                            stop at the first file that fails
  orbitview render --from index.txt --views 24 --out dataset/
                                            the meshes a list names (- reads stdin);
                                            run it again to finish an interrupted run

exit status:
  0    every file was rendered
  2    a file was skipped (it could not be read, or its PNGs could not be written; the
       others are still rendered unless --strict stopped there), no mesh files were
       found, or an option is wrong; stderr says which
  1    an internal error (please report it; --debug shows the traceback)
  130  interrupted (Ctrl-C)
"""


def build_parser() -> argparse.ArgumentParser:
    from orbitview.cli.options import (
        Parser,
        add_loading_options,
        finite_number,
        number_between,
        parse_color,
        parse_size,
    )

    parser = Parser(
        prog="orbitview render",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "inputs",
        nargs="*",
        type=Path,
        metavar="DIR_OR_FILE",
        help="mesh files, and folders: a folder is searched recursively (its subfolders "
        "too) for files with an extension orbitview reads (.stl, .obj, .ply, .glb, .3mf, ...)",
    )
    parser.add_argument(
        "--from",
        dest="lists",
        action="append",
        default=[],
        metavar="LIST",
        help="also the files and folders this text file names, one a line (blank lines and "
        "lines starting with # skipped; relative paths from the current folder); - reads "
        "stdin; repeatable",
    )
    parser.add_argument(
        "--out", type=Path, required=True, metavar="DIR", help="output folder (made if missing)"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="render every view again (by default a PNG already in --out is kept: PNGs "
        "are written whole or not at all, so one there is complete)",
    )
    parser.add_argument(
        "--views",
        type=int,
        default=None,
        metavar="N",
        help=f"views per mesh, evenly around its up axis (default {DEFAULT_VIEWS})",
    )
    parser.add_argument(
        "--view",
        action="append",
        choices=VIEW_NAMES,
        metavar="NAME",
        help="render this standard view instead of the ring, framed as orbitview --view NAME "
        "frames it; repeat it for several (one of: " + ", ".join(VIEW_NAMES) + ")",
    )
    parser.add_argument(
        "--size",
        type=parse_size,
        default=(512, 512),
        metavar="WxH",
        help="image size (default 512x512)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help=f"worker processes (default: one per core, at most "
        f"{MAX_DEFAULT_JOBS} and one per mesh)",
    )
    parser.add_argument(
        "--up",
        choices=("auto", *UP_AXES),
        default="auto",
        help="the models' up axis (default auto: z for STL and 3MF, else y)",
    )
    parser.add_argument(
        "--elevation",
        type=finite_number,
        default=None,
        metavar="DEG",
        help=f"camera height of the ring above the equator (default {DEFAULT_ELEVATION_DEG:g})",
    )
    parser.add_argument(
        "--background",
        type=parse_color,
        metavar="COLOR",
        help="solid background: a name, #rrggbb or r,g,b (default: gradient)",
    )
    parser.add_argument(
        "--crease",
        type=number_between(0, 180, "degrees"),
        default=DEFAULT_CREASE_DEG,
        metavar="DEG",
        help=f"edges sharper than this stay sharp (default {DEFAULT_CREASE_DEG:g}; 180 = smooth)",
    )
    parser.add_argument("--flat", action="store_true", help="flat shading")
    parser.add_argument("--wireframe", action="store_true", help="draw the wireframe over it")
    parser.add_argument(
        "-k",
        "--keep-going",
        dest="strict",
        action="store_false",
        default=False,
        help="report a bad file and render the others (the default; the exit status is still 2)",
    )
    parser.add_argument(
        "--strict",
        dest="strict",
        action="store_true",
        help="stop at the first bad file (exit status 2); the last of the two given wins",
    )
    add_loading_options(parser)
    return parser


def _check_options(args: argparse.Namespace) -> None:
    """Refuse what would be ignored or meaningless; fill in the ring's defaults."""
    if args.view and (args.views is not None or args.elevation is not None):
        raise OrbitviewError(
            "--view renders standard views, in place of the ring of --views and --elevation",
            hint="give one or the other",
        )
    args.views = DEFAULT_VIEWS if args.views is None else args.views
    args.elevation = DEFAULT_ELEVATION_DEG if args.elevation is None else args.elevation
    if args.views < 1 or (args.jobs is not None and args.jobs < 1):
        raise OrbitviewError("--views and --jobs must be at least 1")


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
        )
        for source, label in zip(sources, unique_labels(sources), strict=False)
    ]


def plan_resume(jobs: list[Job], manifest: Manifest, force: bool) -> tuple[list[Job], int]:
    """Mark in each job the views already there: a final-named PNG is complete (it is
    renamed into place whole), and one the manifest records too is left alone (one it
    does not is recorded, not drawn). With `force`, nothing is there. Returns the jobs
    with anything left to do, and how many views are already there."""
    from dataclasses import replace

    if force:
        return jobs, 0
    recorded = manifest.recorded_views()
    todo, there = [], 0
    for job in jobs:
        skip, record_only = set(), set()
        for suffix in job.suffixes():
            path = job.image(suffix)
            if not path.is_file():
                continue
            key = (str(job.source), path.relative_to(job.out_dir).as_posix())
            (skip if key in recorded else record_only).add(suffix)
        there += len(skip) + len(record_only)
        if len(skip) < len(job.suffixes()):  # all there and recorded: not even loaded
            todo.append(replace(job, skip=frozenset(skip), record_only=frozenset(record_only)))
    return todo, there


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


#: How often the parent moves the progress bar while it waits for a worker (seconds).
_POLL_SECONDS = 0.1


def _count_views(views: Any, on_view: OnView) -> None:
    """Pass on the views the workers have reported so far."""
    while not views.empty():
        on_view(*views.get())


def _wait(future: Future, views: Any, on_view: OnView) -> Result:
    """A worker's result, passing on the views it and the others report meanwhile."""
    while True:
        try:
            result = future.result(timeout=_POLL_SECONDS)
        except concurrent.futures.TimeoutError:
            _count_views(views, on_view)
            continue
        _count_views(views, on_view)  # a worker reports a view before it returns
        return result


def _collect(
    results: Iterator[tuple[Job, Result]],
    jobs: list[Job],
    tally: Tally,
    bar: Any,
    strict: bool,
    stop: Callable[[], None],
) -> Tally:
    """Report each result in order. With `strict`, the first bad file calls `stop`: no
    new mesh is started, and those already in hand finish, as `make` does without -k."""
    seen: set[int] = set()
    try:
        for job, result in results:
            seen.add(id(job))
            tally.add(job, result, bar)
            if result.error and strict and not tally.stopped:
                tally.stopped = True
                stop()
    except BrokenProcessPool:  # a worker was killed (the OOM killer?): the rest is lost
        lost = [job for job in jobs if id(job) not in seen]
        tally.failed += len(lost)
        tally.failed_views += sum(job.view_count for job in lost)
        tally.done = tally.total
        message = "a worker process died (out of memory?)"
        for job in lost:
            tally.record_failure(job, f"{job.source}: {message}")
        print_error(f"{message}: {counted(len(lost), 'mesh')} not rendered (try fewer --jobs)")
    return tally


def _in_process(jobs: list[Job], tally: Tally, bar: Any, strict: bool, on_view: OnView) -> Tally:
    """The jobs one after the other in this process (--jobs 1)."""
    stopped: list[bool] = []

    def results() -> Iterator[tuple[Job, Result]]:
        for job in jobs:
            if stopped:
                return
            yield job, render_job(job, on_view)

    return _collect(results(), jobs, tally, bar, strict, lambda: stopped.append(True))


def _with_workers(
    jobs: list[Job], workers: int, tally: Tally, bar: Any, strict: bool, on_view: OnView
) -> Tally:
    """The jobs on a pool of worker processes, which report each view on a queue."""
    context = multiprocessing.get_context()
    views = context.SimpleQueue()
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=start_worker,
        initargs=(os.getpid(), views),
    )
    stop_now = True  # Ctrl-C: the workers ignore it; the parent stops them, at once
    try:
        futures = [(job, pool.submit(_render_in_worker, job)) for job in jobs]

        def results() -> Iterator[tuple[Job, Result]]:
            for job, future in futures:
                if not future.cancelled():  # --strict cancels those not started
                    yield job, _wait(future, views, on_view)

        def stop() -> None:
            for _, future in futures:
                future.cancel()

        tally = _collect(results(), jobs, tally, bar, strict, stop)
        stop_now = False
        return tally
    finally:
        if stop_now:
            _stop_workers(pool)
        pool.shutdown(cancel_futures=True)
        views.close()


def run_jobs(
    jobs: list[Job], workers: int, strict: bool, out: Path, manifest: Manifest | None = None
) -> Tally:
    """Render the jobs (in this process for one worker), with a progress bar of views;
    each view's record goes into `manifest` as it comes back."""
    from orbitview.io.progress import progress_bar

    total = sum(job.view_count for job in jobs)
    bar = progress_bar(None, total, "orbitview render", "view")
    tally = Tally(len(jobs), manifest)

    def on_view(record: dict[str, Any], rendered: bool) -> None:
        if manifest is not None:
            manifest.write(record)
        if rendered:
            bar.update(1)

    try:
        if workers == 1:
            return _in_process(jobs, tally, bar, strict, on_view)
        return _with_workers(jobs, workers, tally, bar, strict, on_view)
    finally:
        bar.close()
        # the hidden file a worker stopped mid-write leaves (see io/image.partial_name)
        for partial in out.glob(PARTIAL_PATTERN.format(stem="*", suffix=".png")):
            partial.unlink(missing_ok=True)


def main(argv: list[str]) -> int:
    """Entry point of `orbitview render`: 0 if every file was rendered, else 2."""
    args = build_parser().parse_args(argv)
    _check_options(args)
    inputs = list(args.inputs)
    for name in args.lists:
        inputs.extend(read_list(name))
    if not args.inputs and not args.lists:
        raise OrbitviewError("give mesh files or folders to render, or --from LIST")
    sources = collect_sources(inputs)
    if not sources:
        from orbitview.io.files import supported_formats

        names = ", ".join(str(p) for p in inputs) or ", ".join(args.lists)
        raise OrbitviewError(
            f"no mesh files found in {names} (looked for the extensions "
            f"{', '.join(supported_formats())})"
        )
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot make the output folder: {exc.strerror or exc}",
            args.out,
            "give a folder that can be created or written",
        ) from None
    try:
        manifest = Manifest(args.out)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot read the manifest: {exc.strerror or exc}", args.out / MANIFEST_NAME
        ) from None
    jobs, there = plan_resume(make_jobs(args, sources), manifest, args.force)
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
    workers = args.jobs if args.jobs is not None else default_jobs(len(jobs))
    try:
        tally = run_jobs(jobs, workers, args.strict, args.out, manifest)
    finally:
        manifest.close()
    tally.there = there
    print(tally.summary(args.out), file=sys.stderr)
    return EXIT_BAD_INPUT if tally.failed else EXIT_OK
