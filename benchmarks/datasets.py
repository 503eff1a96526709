"""Views per second of `orbitview render` on datasets: the local worker processes, `--ray`
(a local Ray on this machine), Ray actors against Ray tasks over batches of meshes, and a
plain `multiprocessing` loop over the public `orbitview.render`, all on the same meshes.

    python benchmarks/datasets.py                 # 200 small meshes, then 20 1M-triangle ones
    python benchmarks/datasets.py --small 50 --big 0 --views 4

The small set is copies of the shared test meshes (teapot, bunny, fandisk, ...: 1k-70k
triangles); the big set is copies of benchmarks/data's 1M-triangle scan, CAD and smooth
meshes in STL, PLY and OBJ (run make_meshes.py first). Every mode writes the same PNGs
(8 views at 256x256 by default) into a fresh folder. Needs the ray extra for the Ray rows.
"""

from __future__ import annotations

import argparse
import logging
import multiprocessing
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SMALL = ["teapot.stl", "bunny.ply", "fandisk.obj", "HalfDonut.stl", "cycloidal.ply",
         "20mm-xyz-cube.stl", "ballA.off", "Duck.glb", "monkey.glb", "fuze.obj"]  # fmt: skip
BIG_KINDS = ["scan_1m.stl", "cad_1m.stl", "smooth_1m.ply", "partial_1m.ply", "scan_1m.obj"]


def make_dataset(folder: Path, names: list[str], source: Path, count: int) -> Path:
    """`count` files cycling through `names`, each a hard link (or copy) with its own name."""
    folder.mkdir(parents=True)
    for k in range(count):
        name = names[k % len(names)]
        target = folder / f"m{k:04d}_{name}"
        if name.endswith(".obj"):  # its .mtl and textures, named after it
            for sidecar in source.glob(Path(name).stem + "*"):
                if sidecar.is_file() and sidecar.name != name:
                    shutil.copy(sidecar, folder / sidecar.name)
        try:
            os.link(source / name, target)
        except OSError:
            shutil.copy(source / name, target)
    return folder


def cli(meshes: Path, out: Path, views: int, size: str, *extra: str) -> float:
    command = [sys.executable, "-m", "orbitview", "render", str(meshes), "--views", str(views),
               "--size", size, "--out", str(out), *extra]  # fmt: skip
    start = time.perf_counter()
    subprocess.run(command, check=True, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def _plain_worker(args: tuple[str, str, int, tuple[int, int]]) -> int:
    """What a user would write around the public API: load, frame a ring, render, save."""
    from PIL import Image

    import orbitview
    from orbitview.camera.camera import Camera
    from orbitview.dataset.jobs import ring_orientations

    path, out, views, size = args
    model = orbitview.load(path)
    stem = Path(path).stem
    for k, orientation in enumerate(ring_orientations(views)):
        camera = Camera(orientation=orientation).fit(model.bounds, aspect=size[0] / size[1])
        Image.fromarray(orbitview.render(model, camera, size)).save(f"{out}/{stem}_{k:03d}.png")
    return views


def plain_multiprocessing(meshes: Path, out: Path, views: int, size: str) -> float:
    """The loop in its own process, as a user's script runs: process start to last PNG."""
    command = [sys.executable, __file__, "--plain", str(meshes), str(out), str(views), size]
    start = time.perf_counter()
    subprocess.run(command, check=True, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def _plain_loop(meshes: str, out: str, views: str, size: str) -> None:
    from orbitview.io.files import mesh_files_in

    Path(out).mkdir()
    shape = tuple(int(v) for v in size.split("x"))
    files = [(str(p), out, int(views), shape) for p in mesh_files_in(Path(meshes), False)]
    with multiprocessing.get_context("fork").Pool(2) as pool:
        pool.map(_plain_worker, files, chunksize=1)


def _jobs(meshes: Path, out: Path, views: int, size: tuple[int, int]) -> list:
    from orbitview.dataset.jobs import Job
    from orbitview.dataset.sources import unique_labels
    from orbitview.io.files import mesh_files_in

    out.mkdir()
    sources = mesh_files_in(meshes, recursive=False)
    labels = unique_labels(sources)
    pairs = zip(sources, labels, strict=True)
    return [Job(s, label, out, views, size, "auto", 25.0) for s, label in pairs]


def ray_actors(ray, meshes: Path, out: Path, views: int, size: tuple[int, int]) -> float:
    """orbitview's Ray path (dataset/onray.py: an actor per CPU, a mesh at a time), Ray started."""
    import threading

    from orbitview.dataset.onray import run_on_ray

    jobs = _jobs(meshes, out, views, size)
    start = time.perf_counter()
    for _ in run_on_ray(jobs, "auto", None, lambda record, rendered: None, threading.Event()):
        pass
    return time.perf_counter() - start


def ray_tasks(ray, meshes: Path, out: Path, views: int, size: tuple[int, int], batch: int) -> float:
    """The other way: Ray tasks of `batch` meshes each (a Ray worker process keeps its EGL
    context between tasks, as render_job's renderer is per process)."""
    from orbitview.dataset.jobs import render_job

    @ray.remote(num_cpus=1)
    def render_batch(jobs: list) -> int:
        return sum(len(render_job(job).written) for job in jobs)

    jobs = _jobs(meshes, out, views, size)
    start = time.perf_counter()
    refs = [render_batch.remote(jobs[k : k + batch]) for k in range(0, len(jobs), batch)]
    ray.get(refs)
    return time.perf_counter() - start


def measure(label: str, meshes: Path, work: Path, args: argparse.Namespace) -> list[tuple]:
    size = tuple(int(v) for v in args.size.split("x"))
    count = len([p for p in meshes.iterdir() if not p.name.endswith((".mtl", ".jpg", ".png"))])
    total = count * args.views
    rows = []

    def row(name: str, seconds: float, note: str = "") -> None:
        rows.append((label, name, seconds, total / seconds, note))
        print(f"  {label:<24} {name:<46} {seconds:7.1f} s {total / seconds:7.1f} views/s {note}")

    row("orbitview render (2 worker processes)", cli(meshes, work / "local", args.views, args.size))
    row("plain multiprocessing.Pool(2) over orbitview.render",
        plain_multiprocessing(meshes, work / "plain", args.views, args.size))  # fmt: skip
    try:
        import ray
    except ImportError:
        print("  (ray is not installed: the Ray rows are left out)")
        return rows
    on_ray = cli(meshes, work / "ray_cli", args.views, args.size, "--ray")
    row("orbitview render --ray (starts a local Ray)", on_ray, "Ray start included")
    batch = max(1, count // 8)
    views = args.views
    modes = [
        ("Ray actors, a mesh at a time (orbitview's)",
         lambda out: ray_actors(ray, meshes, out, views, size)),
        (f"Ray tasks, {batch} meshes a task",
         lambda out: ray_tasks(ray, meshes, out, views, size, batch)),
        ("Ray tasks, 1 mesh a task", lambda out: ray_tasks(ray, meshes, out, views, size, 1)),
    ]  # fmt: skip
    for k, (name, work_on) in enumerate(modes):  # each on a fresh Ray, as a run would be
        start = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
        started = time.perf_counter() - start
        try:
            row(
                name,
                work_on(work / f"ray{k}"),
                f"a fresh Ray, {started:.1f} s to start, not counted",
            )
        finally:
            ray.shutdown()
    return rows


def main() -> None:
    if sys.argv[1:2] == ["--plain"]:
        _plain_loop(*sys.argv[2:6])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", type=int, default=200, help="small meshes (default 200)")
    parser.add_argument("--big", type=int, default=20, help="1M-triangle meshes (default 20)")
    parser.add_argument("--views", type=int, default=8)
    parser.add_argument("--size", default="256x256")
    args = parser.parse_args()
    print(f"machine: {platform.platform()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {args.views} views a mesh at {args.size}")  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="orbitview-bench-") as folder:
        work = Path(folder)
        if args.small:
            meshes = make_dataset(work / "small", SMALL, HERE.parent / "tests" / "data", args.small)
            print(f"\n{args.small} small meshes (the shared test meshes, 1k-70k triangles):")
            measure(f"{args.small} small", meshes, work / "s", args)
        big = [n for n in BIG_KINDS if (HERE / "data" / n).exists()]
        if args.big and big:
            meshes = make_dataset(work / "big", big, HERE / "data", args.big)
            print(f"\n{args.big} meshes of 1M triangles ({', '.join(big)}):")
            measure(f"{args.big} x 1M", meshes, work / "b", args)
        elif args.big:
            print("\n(no 1M meshes in benchmarks/data: run benchmarks/make_meshes.py)")


if __name__ == "__main__":
    main()
