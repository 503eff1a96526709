"""`orbitview render`: many views of many meshes, for datasets and thumbnails.

Each worker process keeps one EGL context and uploads each mesh once, then renders its
N views. Bad files are reported (one line each) and skipped; a summary ends the run.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pyglm import glm

from orbitview.camera.camera import Camera
from orbitview.camera.views import UP_AXES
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

DEFAULT_ELEVATION_DEG = 25.0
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


def _style(background: tuple[float, float, float] | None) -> Any:
    from orbitview.gl.renderer import RenderStyle

    return RenderStyle() if background is None else RenderStyle().with_background(background)


def render_job(job: Job) -> Result:
    """Render one mesh's views; errors come back as text, never as an exception."""
    from orbitview.camera.views import resolve_up
    from orbitview.io.image import save_png
    from orbitview.io.loader import load
    from orbitview.io.timelimit import within

    try:
        model = within(
            lambda: load(job.source, max_unpacked=job.max_unpacked), job.load_timeout, job.source
        )
        offscreen = _renderer(job.size)
        offscreen.style = _style(job.background)
        offscreen.set_model(model)
        up = resolve_up(job.up, job.source)
        aspect = job.size[0] / job.size[1]
        written = []
        for k, orientation in enumerate(ring_orientations(job.views, job.elevation, up)):
            camera = Camera(orientation=orientation).fit(model.bounds, aspect=aspect)
            path = job.out_dir / f"{job.label}_{k:03d}.png"
            try:
                save_png(offscreen.render(camera), path)
            except OSError as error:  # the output's fault, not the mesh's: say so
                reason = error.strerror or str(error)
                return Result(job.source, written, f"{path}: cannot write the image: {reason}")
            written.append(path)
        return Result(job.source, written)
    except OrbitviewError as error:
        return Result(job.source, [], str(error))
    except Exception as error:  # one bad mesh must not stop the batch
        return Result(job.source, [], f"{job.source}: {type(error).__name__}: {error}")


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


def start_worker(parent: int) -> None:
    """In each worker process: Ctrl-C is the parent's to handle (it stops the workers),
    and the worker ends when the parent does, however it ends (SIGKILL included), instead
    of rendering on under PID 1 with its EGL context."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the parent stops a worker at once
    if sys.platform.startswith("linux"):
        import contextlib
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent was gone before prctl took effect
        os._exit(1)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End the workers now, mid-mesh (`shutdown` would let them finish what is queued)."""
    stop = getattr(pool, "terminate_workers", None)  # Python 3.14
    if stop is not None:
        stop()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


def build_parser() -> argparse.ArgumentParser:
    from orbitview.cli.options import (
        Parser,
        add_loading_options,
        finite_number,
        parse_color,
        parse_size,
    )

    parser = Parser(
        prog="orbitview render",
        description="Render N views around each mesh into a folder of PNGs.",
    )
    parser.add_argument("inputs", nargs="+", type=Path, metavar="DIR_OR_FILE")
    parser.add_argument("--views", type=int, default=8, help="views per mesh (default 8)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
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
        default=DEFAULT_ELEVATION_DEG,
        metavar="DEG",
        help="camera height above the equator (default 25)",
    )
    parser.add_argument(
        "--background",
        type=parse_color,
        metavar="COLOR",
        help="solid background: a name, #rrggbb or r,g,b (default: gradient)",
    )
    add_loading_options(parser)
    return parser


def main(argv: list[str]) -> int:
    """Entry point of `orbitview render`."""
    from tqdm import tqdm

    from orbitview.io.progress import progress_bar

    args = build_parser().parse_args(argv)
    if args.views < 1 or (args.jobs is not None and args.jobs < 1):
        print_error("--views and --jobs must be at least 1")
        return EXIT_BAD_INPUT
    sources = collect_sources(args.inputs)
    if not sources:
        from orbitview.io.files import supported_formats

        names = ", ".join(str(p) for p in args.inputs)
        print_error(
            f"no mesh files found in {names} (looked for the extensions "
            f"{', '.join(supported_formats())})"
        )
        return EXIT_BAD_INPUT
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot make the output folder: {exc.strerror or exc}",
            args.out,
            "give a folder that can be created or written",
        ) from None
    jobs = [
        Job(
            s,
            label,
            args.out,
            args.views,
            args.size,
            args.up,
            args.elevation,
            args.background,
            args.load_timeout,
            args.max_unpacked,
        )
        for s, label in zip(sources, unique_labels(sources), strict=False)
    ]
    workers = args.jobs if args.jobs is not None else default_jobs(len(jobs))
    pool = (
        None
        if workers == 1
        else ProcessPoolExecutor(
            max_workers=workers, initializer=start_worker, initargs=(os.getpid(),)
        )
    )
    results = map(render_job, jobs) if pool is None else pool.map(render_job, jobs)
    failed, written, done = [], 0, 0
    try:
        for result in progress_bar(results, len(jobs), "orbitview render", "mesh"):
            done += 1
            if result.error:
                failed.append(result)
                tqdm.write(format_error(result.error), file=sys.stderr)
            written += len(result.written)
    except BrokenProcessPool:  # a worker was killed (the OOM killer?): the rest is lost
        failed += [Result(job.source, [], "not rendered") for job in jobs[done:]]
        print_error(
            f"a worker process died (out of memory?): "
            f"{counted(len(jobs) - done, 'mesh')} not rendered (try fewer --jobs)"
        )
    except KeyboardInterrupt:
        if pool is not None:  # the workers ignore Ctrl-C: the parent stops them, at once
            _stop_workers(pool)
        raise
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        # the hidden file a worker stopped mid-write leaves (see io/image.partial_name)
        for partial in args.out.glob(PARTIAL_PATTERN.format(stem="*", suffix=".png")):
            partial.unlink(missing_ok=True)
    ok = len(jobs) - len(failed)
    print(
        f"orbitview: rendered {counted(written, 'view')} of {counted(ok, 'mesh')} into "
        f"{args.out}" + (f"; {counted(len(failed), 'file')} skipped" if failed else ""),
        file=sys.stderr,
    )
    return EXIT_BAD_INPUT if failed else EXIT_OK
