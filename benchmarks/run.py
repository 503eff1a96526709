"""orbitview's benchmarks: printed tables, side by side with baselines measured in the same run.

    python benchmarks/make_meshes.py [--huge]   # once: writes benchmarks/data/
    python benchmarks/run.py                    # everything, medians of 5 runs
    python benchmarks/run.py --runs 3 --only whole --sizes 1m --kinds scan,cad
    python benchmarks/run.py --peer-python /path/to/venv/bin/python   # f3d / pyrender there
    python benchmarks/run.py --only whole --files scan.ply part.stl  # your own files

Every mesh kind that make_meshes.py writes is measured (smooth, scan, partial, cad; STL,
PLY and OBJ; 1M and 4M triangles; the 16M scan and the 10M-point cloud when present),
and the whole-run table says on each row whether orbitview wins or loses against f3d.

Sections, in the order they run:
- kernels: the steps the compiled kernels do (weld, crease normals, level of detail, closed
  check), on the numpy path (ORBITVIEW_KERNELS=numpy, the baseline) and compiled;
- whole: `orbitview FILE --screenshot out.png --size 1280x720`, process start to file, with
  peak memory; beside it the naive trimesh.load + moderngl path and, when their Python
  packages are importable by --peer-python, f3d and pyrender doing the same job (the
  programs take turns run by run, so a machine that drifts weighs on all alike);
- window: frame times of the real window under Xvfb during an xdotool drag (started once
  the background work is done), the first full frame, and full frames at rest;
- many: views per second of `OffscreenRenderer.render` vs pyrender's OffscreenRenderer, of
  an open mesh and of a closed one (culled), taking turns round by round;
- phases: import, load, EGL context, upload, first frame, PNG, in one process.
Timings on shared machines are noisy: compare the ratios within one run.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")
HERE = Path(__file__).parent
DATA = HERE / "data"
SIZE = "1280x720"
#: `--sizes small`: the files a user opens most, small and real (tests/data, licences there):
#: the bundled model (MeshLab's OBJ with normals), a scan, a CAD part, an STL of the 3D
#: printing kind, textured OBJ and glTF (read through trimesh), a point cloud.
SMALL = [
    HERE.parent / "assets" / "fandisk.obj",
    *(
        HERE.parent / "tests" / "data" / name
        for name in (
            "bunny.ply",
            "cycloidal.ply",
            "20mm-xyz-cube.stl",
            "teapot.stl",
            "fuze.obj",
            "Duck.glb",
            "points_bin.ply",
        )
    ),
]

NAIVE = textwrap.dedent("""
    import sys, numpy as np, trimesh, moderngl
    from PIL import Image
    mesh = trimesh.load(sys.argv[1], force="mesh")
    ctx = moderngl.create_standalone_context(backend="egl")
    prog = ctx.program(vertex_shader='''#version 330
    uniform float s; in vec3 p; in vec3 n; out vec3 v;
    void main(){ v = n; gl_Position = vec4(p * s, 1.0); }''',
    fragment_shader='''#version 330
    in vec3 v; out vec4 c; void main(){ c = vec4(vec3(abs(normalize(v).z)), 1.0); }''')
    v = (mesh.vertices - mesh.bounds.mean(axis=0)).astype("f4")
    data = np.hstack([v, mesh.vertex_normals.astype("f4")])
    vao = ctx.vertex_array(prog, [(ctx.buffer(data), "3f 3f", "p", "n")],
                           index_buffer=ctx.buffer(mesh.faces.astype("u4")))
    prog["s"] = 1.0 / float(np.abs(v).max())
    fbo = ctx.simple_framebuffer((1280, 720)); fbo.use(); fbo.clear()
    ctx.enable(moderngl.DEPTH_TEST)
    vao.render()
    Image.frombytes("RGB", fbo.size, fbo.read()).save(sys.argv[2])
""")

F3D = textwrap.dedent("""
    import sys, f3d
    engine = f3d.Engine.create_egl()
    engine.window.size = 1280, 720
    engine.scene.add(sys.argv[1])
    engine.window.render_to_image().save(sys.argv[2])
""")

PYRENDER_SHOT = textwrap.dedent("""
    import os, sys; os.environ["PYOPENGL_PLATFORM"] = "egl"
    import numpy as np, trimesh, pyrender
    from PIL import Image
    mesh = trimesh.load(sys.argv[1], force="mesh")
    scene = pyrender.Scene.from_trimesh_scene(trimesh.Scene(mesh))
    pose = np.eye(4); pose[:3, 3] = mesh.bounds.mean(axis=0) + [0, 0, 2.5 * mesh.scale]
    scene.add(pyrender.PerspectiveCamera(yfov=np.pi / 4), pose=pose)
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
    color, _ = pyrender.OffscreenRenderer(1280, 720).render(scene)
    Image.fromarray(color).save(sys.argv[2])
""")

PYRENDER_MANY = textwrap.dedent("""
    import os, sys, time; os.environ["PYOPENGL_PLATFORM"] = "egl"
    import numpy as np, trimesh, pyrender
    mesh = trimesh.load(sys.argv[1], force="mesh"); n = int(sys.argv[2])
    scene = pyrender.Scene(); scene.add(pyrender.Mesh.from_trimesh(mesh))
    node = scene.add(pyrender.PerspectiveCamera(yfov=np.pi / 4), pose=np.eye(4))
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=np.eye(4))
    r = pyrender.OffscreenRenderer(512, 512); r.render(scene)
    t = time.perf_counter()
    for k in range(n):
        rot = trimesh.transformations.rotation_matrix(2 * np.pi * k / n, [0, 1, 0])
        move = trimesh.transformations.translation_matrix(
            mesh.bounds.mean(axis=0) + [0, 0, 2.5 * mesh.scale])
        scene.set_pose(node, rot @ move); r.render(scene)
    print(n / (time.perf_counter() - t))
""")

ORBITVIEW_MANY = textwrap.dedent("""
    import sys, time, math
    from pyglm import glm
    import orbitview
    from orbitview import Camera, OffscreenRenderer
    path, n, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if mode == "function":  # orbitview.render(path, camera) in a loop
        model = orbitview.load(path)
        draw = lambda camera: orbitview.render(path, camera, size=(512, 512))
    else:
        r = OffscreenRenderer((512, 512), antialias=mode)
        model = r.set_model(path); draw = r.render
    base = Camera().fit(model.bounds); draw(base)
    t = time.perf_counter()
    for k in range(n):
        draw(base.with_orientation(glm.angleAxis(2 * math.pi * k / n, glm.vec3(0, 1, 0))))
    print(n / (time.perf_counter() - t))
""")


def timed_run(command: list[str]) -> tuple[float, float, bool]:
    """(seconds, peak RSS MiB, ok) of one process, from start to exit."""
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    elapsed = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        sys.stderr.write(process.stderr.read().decode(errors="replace")[-400:])
    return elapsed, usage.ru_maxrss / 1024.0, process.returncode == 0


def take_turns(
    commands: dict[str, list[str]], runs: int, run_one: Callable[[list[str]], T]
) -> dict[str, list[T]]:
    """`run_one(command)` `runs` times for each command, the commands taking turns run by
    run (in alternating order), so that a machine that slows down or warms up during the
    benchmark weighs on all of them alike."""
    results: dict[str, list[T]] = {name: [] for name in commands}
    names = list(commands)
    for run in range(runs):
        for name in names if run % 2 == 0 else names[::-1]:
            results[name].append(run_one(commands[name]))
    return results


def interleaved_runs(
    commands: dict[str, list[str]],
    runs: int,
) -> dict[str, tuple[float, float] | None]:
    """Median seconds and peak MiB of each command, taking turns (`take_turns`)."""
    results = take_turns(commands, runs, timed_run)
    summary: dict[str, tuple[float, float] | None] = {}
    for name, values in results.items():
        ok = all(good for _, _, good in values)
        summary[name] = (
            (statistics.median(v[0] for v in values), max(v[1] for v in values)) if ok else None
        )
    return summary


def has_modules(python: str, *modules: str) -> bool:
    code = "import " + ", ".join(modules)
    return subprocess.run([python, "-c", code], capture_output=True).returncode == 0


def script(tmp: Path, name: str, text: str) -> str:
    path = tmp / name
    path.write_text(text)
    return str(path)


def print_table(title: str, header: list[str], rows: list[list[str]]) -> None:
    print(f"\n### {title}\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |")


def fmt(result: tuple[float, float] | None, baseline: tuple[float, float] | None = None) -> str:
    if result is None:
        return "failed"
    text = f"{result[0]:.2f} s, {result[1]:.0f} MiB"
    if baseline is not None:
        text += f" ({result[0] / baseline[0]:.2f}x time, {result[1] / baseline[1]:.2f}x mem)"
    return text


def triangles_label(mesh: Path) -> str:
    """'scan, 4m, STL' from scan_4m.stl; a small real file, or one of --files, by its name."""
    if mesh in SMALL:
        return f"{mesh.name} ({'bundled' if mesh.parent.name == 'assets' else 'tests/data'})"
    if mesh.parent != DATA:
        size = mesh.stat().st_size
        return (
            f"{mesh.name} ({size / 2**20:.1f} MiB)"
            if size >= 2**20
            else f"{mesh.name} ({size / 1024:.0f} KiB)"
        )
    kind, _, size = mesh.stem.partition("_")
    return f"{kind}, {size.upper()}, {mesh.suffix[1:].upper()}"


#: The targets against f3d (issue 25): a generated mesh in at most 0.8x f3d's time, a small
#: real file in at most 1.0x; peak memory at most 1.0x; a window's first picture of a big
#: mesh in at most 0.6x f3d's whole run to PNG.
TIME_TARGET, SMALL_TIME_TARGET, MEMORY_TARGET, FIRST_PICTURE_TARGET = 0.8, 1.0, 1.0, 0.6


def verdict(
    ours: tuple[float, float] | None,
    theirs: tuple[float, float] | None,
    time_target: float = TIME_TARGET,
) -> str:
    """'wins' where both targets hold, else '**loses**' and which."""
    if ours is None or theirs is None:
        return ""
    time_ratio, memory_ratio = ours[0] / theirs[0], ours[1] / theirs[1]
    lost = [
        what
        for what, ratio, target in (
            ("time", time_ratio, time_target),
            ("memory", memory_ratio, MEMORY_TARGET),
        )
        if ratio > target
    ]
    return "wins" if not lost else "**loses** (" + ", ".join(lost) + ")"


def whole_runs(
    meshes: list[Path], runs: int, peer: str, tmp: Path, small_peers_up_to: int = 1_000_000
) -> None:
    out = str(tmp / "out.png")
    have_f3d = has_modules(peer, "f3d")
    have_pyrender = has_modules(peer, "pyrender", "trimesh")
    header = ["mesh (kind, triangles, format)", "orbitview"]
    if have_f3d:
        header += ["f3d (python module)", "orbitview vs f3d"]
    if have_pyrender:
        header.append("pyrender")
    header.append("trimesh.load + moderngl")
    rows = []
    for mesh in meshes:
        small = mesh_size(mesh) <= small_peers_up_to  # the slow peers only on small meshes
        commands = {
            "ours": [
                sys.executable,
                "-m",
                "orbitview",
                str(mesh),
                "--screenshot",
                out,
                "--size",
                SIZE,
            ]
        }
        if have_f3d:
            commands["f3d"] = [peer, script(tmp, "shot_with_f3d.py", F3D), str(mesh), out]
        if have_pyrender and small:
            commands["pyrender"] = [
                peer,
                script(tmp, "shot_with_pyrender.py", PYRENDER_SHOT),
                str(mesh),
                out,
            ]
        if small:
            commands["naive"] = [
                sys.executable,
                script(tmp, "shot_naive.py", NAIVE),
                str(mesh),
                out,
            ]
        result = interleaved_runs(commands, runs)
        row = [triangles_label(mesh), fmt(result["ours"], result.get("f3d"))]
        if have_f3d:
            target = SMALL_TIME_TARGET if mesh in SMALL else TIME_TARGET
            row += [fmt(result["f3d"]), verdict(result["ours"], result["f3d"], target)]
        if have_pyrender:
            row.append(fmt(result["pyrender"]) if "pyrender" in result else "(not run)")
        row.append(fmt(result["naive"]) if "naive" in result else "(not run)")
        rows.append(row)
        print(" | ".join(row), file=sys.stderr)  # progress: one mesh at a time
    print_table(
        f"Whole runs: process start to {SIZE} PNG, median of {runs}, the programs "
        "taking turns (pyrender and the naive path only up to "
        f"{small_peers_up_to:,} triangles)",
        header,
        rows,
    )


def mesh_size(mesh: Path) -> int:
    """Triangles (or points) the file name promises: scan_4m.stl -> 4,000,000; for
    another file, a guess from its size (50 bytes a triangle, as in a binary STL)."""
    if mesh in SMALL:
        return 0
    size = mesh.stem.partition("_")[2]
    unit = {"k": 1e3, "m": 1e6}.get(size[-1:])
    if mesh.parent == DATA and unit:
        return int(float(size[:-1]) * unit)
    return mesh.stat().st_size // 50


KERNEL_STEPS = ("weld", "crease normals", "level of detail", "closed check")


def kernel_steps(mesh: Path, runs: int) -> None:
    """The steps the compiled kernels took over, each timed on both paths in one process
    (ORBITVIEW_KERNELS=numpy is the baseline), medians of `runs`: welding by position,
    crease normals (35 degrees), the level of detail, the closed-solid check."""
    import numpy as np

    from orbitview.io.loader import load
    from orbitview.mesh import kernels
    from orbitview.mesh.closed import primitive_orientation
    from orbitview.mesh.lod import reduce_model
    from orbitview.mesh.normals import crease_normals
    from orbitview.mesh.weld import weld

    if kernels.compiled() is None:
        print(f"\n(kernels: skipped, {kernels.description()})")
        return
    model = load(mesh)
    triangles = next(p for p in model.primitives if p.indices is not None)
    soup = triangles.positions[triangles.indices.astype(np.int64)]  # as a file stores it
    steps = {
        "weld": lambda: weld(soup),
        "crease normals": lambda: crease_normals(soup, None, 35.0),
        "level of detail": lambda: reduce_model(model),
        "closed check": lambda: primitive_orientation(triangles.positions, triangles.indices),
    }
    rows = []
    for label in KERNEL_STEPS:
        seconds = {}
        for path in ("numpy", "compiled"):
            os.environ["ORBITVIEW_KERNELS"] = path
            times = []
            for _ in range(runs):
                start = time.perf_counter()
                steps[label]()
                times.append(time.perf_counter() - start)
            seconds[path] = statistics.median(times)
        os.environ.pop("ORBITVIEW_KERNELS")
        numpy_ms, compiled_ms = seconds["numpy"] * 1000, seconds["compiled"] * 1000
        speedup = f"{numpy_ms / compiled_ms:.1f}x"
        rows.append([label, f"{numpy_ms:.0f} ms", f"{compiled_ms:.0f} ms", speedup])
    title = f"Kernels for {triangles_label(mesh)}: numpy vs compiled, median of {runs}"
    print_table(title, ["step", "numpy (baseline)", "compiled", "speed-up"], rows)


def phases(mesh: Path) -> None:
    """Where one whole run's time goes, in one process: import, read, weld, normals, GPU
    arrays, EGL context, upload, draw, PNG."""
    timings = []
    start = time.perf_counter()

    def mark(label: str) -> None:
        nonlocal start
        now = time.perf_counter()
        timings.append([label, f"{(now - start) * 1000:.0f} ms"])
        start = now

    import orbitview.gl.offscreen as headless
    from orbitview.gl.context import create_context
    from orbitview.io import files, loader, objfast, plyfast, stl
    from orbitview.io.image import save_png
    from orbitview.mesh import surface

    mark("import orbitview.gl.offscreen")
    steps = {
        "read the file": [
            _timing(stl, "read_binary"),
            _timing(objfast, "read_simple"),
            _timing(plyfast, "read_simple"),
            _timing(files, "read_file"),
        ],
        "weld (one id per position)": [_timing(surface, "weld")],
        "crease normals": [_timing(surface, "crease_normals")],
        "GPU vertices (sharing)": [_timing(surface, "_share_vertices")],
    }
    loader.read_file = files.read_file  # the loader imported its own name
    model = loader.load(mesh)
    total = time.perf_counter() - start
    for label, durations in steps.items():
        spent = sum(sum(d) for d in durations)
        timings.append([label, f"{spent * 1000:.0f} ms"])
        total -= spent
    timings.append(["the rest of the load (centring, checks, scene)", f"{total * 1000:.0f} ms"])
    start = time.perf_counter()
    ctx = create_context()
    mark("EGL context")
    offscreen = headless.OffscreenRenderer((1280, 720), ctx=ctx)
    offscreen.set_model(model)
    ctx.finish()
    mark("upload")
    image = offscreen.render()
    mark("first frame + read-back")
    save_png(image, Path(tempfile.gettempdir()) / "orbitview-phases.png")
    mark("PNG")
    print_table(f"Phases for {triangles_label(mesh)} (one process)", ["phase", "time"], timings)


def _timing(module: object, name: str) -> list[float]:
    """Wrap module.name so that each call appends its duration (s) to the returned list."""
    function, durations = getattr(module, name), []

    def timed(*args: object, **kwargs: object) -> object:
        begin = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            durations.append(time.perf_counter() - begin)
            setattr(module, name, function)

    setattr(module, name, timed)
    return durations


def render_many(mesh: Path, views: int, peer: str, tmp: Path, rounds: int = 3) -> None:
    """Views per second, median of `rounds`, the renderers taking turns round by round
    (this machine's speed drifts by 30% within minutes)."""
    ours = script(tmp, "many_with_orbitview.py", ORBITVIEW_MANY)
    commands = {
        "orbitview OffscreenRenderer (2x2 supersampling)": [
            sys.executable,
            ours,
            str(mesh),
            str(views),
            "auto",
        ],
        "orbitview OffscreenRenderer, antialias='none'": [
            sys.executable,
            ours,
            str(mesh),
            str(views),
            "none",
        ],
        "orbitview.render(path, camera) in a loop (2x2 supersampling)": [
            sys.executable,
            ours,
            str(mesh),
            str(views),
            "function",
        ],
    }
    baseline = "pyrender OffscreenRenderer (4x MSAA)"
    if has_modules(peer, "pyrender"):
        commands[baseline] = [
            peer,
            script(tmp, "many_with_pyrender.py", PYRENDER_MANY),
            str(mesh),
            str(views),
        ]
    rates = take_turns(commands, rounds, lambda command: float(subprocess.check_output(command)))
    median = {label: statistics.median(values) for label, values in rates.items()}
    theirs = median.get(baseline)
    rows = [
        [label, f"{rate:.1f}", f"{rate / theirs:.2f}x pyrender" if theirs else ""]
        for label, rate in median.items()
    ]
    print_table(
        f"Render many: {views} views of {mesh.name} at 512x512, median of {rounds}",
        ["renderer", "views/s", "ratio"],
        rows,
    )


def start_xvfb(display: str) -> tuple[subprocess.Popen, dict]:
    """A virtual screen for the window benchmarks, and the environment that uses it."""
    xvfb = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", "1600x1000x24"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return xvfb, {**os.environ, "DISPLAY": display}


def window_frames(meshes: list[Path], tmp: Path) -> None:
    """Frame times in the real window under Xvfb while xdotool drags, and at rest."""
    import shutil

    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        print("\n(window: skipped, needs Xvfb and xdotool)")
        return
    xvfb, env = start_xvfb(":77")
    rows = []
    try:
        time.sleep(1.0)
        for mesh in meshes:
            rows.append([mesh.name, *_drag_in_window(mesh, env, tmp)])
    finally:
        xvfb.terminate()
    print_table(
        "Window at 1280x800 under Xvfb: a 3 s left drag, then rest",
        [
            "mesh",
            "reduced detail",
            "moving: frames/s (render + present)",
            "first full frame",
            "full frame at rest (back faces culled if closed)",
        ],
        rows,
    )


def _drag_in_window(mesh: Path, env: dict, tmp: Path) -> list[str]:
    log = tmp / f"{mesh.stem}.frames"
    log.unlink(missing_ok=True)
    app = subprocess.Popen(
        [sys.executable, "-m", "orbitview", str(mesh), "--size", "1280x800", "--no-inertia"],
        env={**env, "ORBITVIEW_FRAME_LOG": str(log)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def lines() -> list[list[str]]:
        return [line.split() for line in log.read_text().splitlines()] if log.exists() else []

    try:
        deadline = time.monotonic() + 300
        # The drag starts when the background work is done: the reduced level of detail,
        # then the check for closed solids (whose back faces are culled from then on).
        while time.monotonic() < deadline and not {"reduced-detail", "solids"} <= {
            r[1] for r in lines()
        }:
            time.sleep(0.2)
        window = subprocess.check_output(
            ["xdotool", "search", "--sync", "--pid", str(app.pid)], env=env, text=True
        ).split()[0]
        # One xdotool process for the whole drag: 300 moves 10 ms apart (about 3 s).
        xdo = ["xdotool", "mousemove", "--window", window, "300", "300", "mousedown", "1"]
        for step in range(1, 301):
            xdo += [
                "mousemove",
                "--window",
                window,
                str(300 + step),
                str(300 + step // 3),
                "sleep",
                "0.01",
            ]
        subprocess.run([*xdo, "mouseup", "1"], env=env, check=False)
        time.sleep(3.0)
    finally:
        app.terminate()
        app.wait(timeout=30)
    rows = lines()
    reduced = next((r[2] for r in rows if r[1] == "reduced-detail"), "none")
    # Each drawn frame logs its render ("moving"/"rest") then its present (render, copy to
    # the window, swap): pair them up.
    moving_present, rest_render = [], []
    shown = next((k for k, r in enumerate(rows) if r[1] == "model"), 0)
    rows = rows[shown:]  # from the first frame of the model on
    for previous, row in itertools.pairwise(rows):
        if row[1] == "present" and previous[1] == "moving":
            moving_present.append(float(row[2]))
        if previous[1] == "rest":
            rest_render.append(float(previous[3]))
    stamps = [float(r[0]) for r in rows if r[1] == "moving"]
    gaps = [b - a for a, b in itertools.pairwise(stamps) if b - a < 0.5]
    moving = "n/a"
    if moving_present and gaps:
        cost = statistics.median(moving_present)
        drawn = 1.0 / statistics.median(gaps)
        moving = f"{1.0 / cost:.0f} ({cost * 1000:.0f} ms a frame; {drawn:.0f} drawn/s)"
    return [
        f"{int(reduced):,} triangles" if reduced != "none" else reduced,
        moving,
        f"{rest_render[0] * 1000:.0f} ms" if rest_render else "n/a",
        f"{rest_render[-1] * 1000:.0f} ms" if rest_render else "n/a",
    ]


def first_pictures(meshes: list[Path], runs: int, peer: str, tmp: Path) -> None:
    """Seconds from starting `orbitview FILE` in a window to the first picture of the
    model, and to its refined picture (crease normals), beside f3d writing the PNG."""
    import shutil

    if not shutil.which("Xvfb"):
        print("\n(first pictures: skipped, needs Xvfb)")
        return
    xvfb, env = start_xvfb(":78")
    have_f3d = has_modules(peer, "f3d")
    rows = []
    try:
        time.sleep(1.0)
        for mesh in meshes:
            firsts, refined, theirs = [], [], []
            for _ in range(runs):
                first, done = _first_picture(mesh, env, tmp)
                firsts.append(first)
                refined.append(done)
                if have_f3d:
                    theirs.append(
                        timed_run(
                            [
                                peer,
                                script(tmp, "shot_with_f3d.py", F3D),
                                str(mesh),
                                str(tmp / "f3d.png"),
                            ]
                        )[0]
                    )
            first, done = statistics.median(firsts), statistics.median(refined)
            row = [triangles_label(mesh), f"{first:.2f} s", f"{done:.2f} s"]
            if theirs:
                f3d = statistics.median(theirs)
                ratio = first / f3d
                big = mesh_size(mesh) >= 3_000_000  # the target is for big meshes
                lost = " (**loses**)" if big and ratio > FIRST_PICTURE_TARGET else ""
                row += [f"{f3d:.2f} s", f"{ratio:.2f}x{lost}"]
            rows.append(row)
            print(" | ".join(row), file=sys.stderr)
    finally:
        xvfb.terminate()
    print_table(
        f"Window: process start to the first picture of the model, median of {runs}",
        [
            "mesh",
            "first picture",
            "refined (crease normals, reduced detail)",
            "f3d: process start to PNG",
            f"first picture vs f3d (target at 4M: <= {FIRST_PICTURE_TARGET}x)",
        ],
        rows,
    )


def _first_picture(mesh: Path, env: dict, tmp: Path) -> tuple[float, float]:
    """(first picture, all background work done), in seconds from the start."""
    log = tmp / f"{mesh.stem}.first"
    log.unlink(missing_ok=True)
    start = time.monotonic()
    app = subprocess.Popen(
        [sys.executable, "-m", "orbitview", str(mesh), "--size", "1280x720"],
        env={**env, "ORBITVIEW_FRAME_LOG": str(log)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    first = done = float("nan")
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            rows = [line.split() for line in log.read_text().splitlines()] if log.exists() else []
            names = [r[1] for r in rows]
            if "model" in names and first != first:
                after = names.index("model")
                frame = next((r for r in rows[after:] if r[1] in ("rest", "moving")), None)
                if frame is not None:
                    first = float(frame[0]) - start
            if first == first and "solids" in names:
                done = float(rows[names.index("solids")][0]) - start
                break
            time.sleep(0.05)
    finally:
        app.terminate()
        app.wait(timeout=30)
    return first, done


def compile_bytecode() -> None:
    """Write orbitview's .pyc files, as `pip install` does: under PYTHONDONTWRITEBYTECODE
    (set on this project's machines) an editable install would otherwise compile every
    module at every start, some 70-100 ms a run that no user's install pays."""
    import compileall
    import importlib.util

    spec = importlib.util.find_spec("orbitview")
    if spec is not None and spec.submodule_search_locations:
        for folder in spec.submodule_search_locations:
            compileall.compile_dir(folder, quiet=1)


def files_of(path: Path) -> list[Path]:
    """A file itself; a folder's mesh files (any extension orbitview knows, below it too,
    sorted). Checked without importing trimesh, which the phases section times."""
    from orbitview.io.files import COMMON_FORMATS

    if not path.is_dir():
        return [path]
    return sorted(
        p for p in path.rglob("*") if p.is_file() and p.suffix[1:].lower() in COMMON_FORMATS
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument(
        "--only",
        choices=("kernels", "phases", "whole", "many", "window", "first"),
        action="append",
    )
    parser.add_argument(
        "--peer-python",
        default=sys.executable,
        help="a Python with f3d / pyrender installed (optional)",
    )
    parser.add_argument(
        "--sizes",
        help="sizes to measure (default: small,1m,4m,16m,10m, all that make_meshes.py "
        "wrote; small: real files; none: only --files)",
    )
    parser.add_argument(
        "--files",
        nargs="+",
        type=Path,
        default=[],
        help="mesh files or folders of your own, measured first (then only these, unless "
        "--sizes is given)",
    )
    parser.add_argument("--kinds", default="smooth,scan,partial,cad,cloud")
    parser.add_argument("--formats", default="stl,ply,obj")
    parser.add_argument(
        "--phases-of",
        action="append",
        default=[],
        help="file names for the phase table (default: one of each kind)",
    )
    args = parser.parse_args()
    sections = set(args.only or ("kernels", "phases", "whole", "first", "many", "window"))
    args.files = [found for path in args.files for found in files_of(path)]
    missing = [str(path) for path in args.files if not path.is_file()]
    if missing:
        sys.exit("no such file: " + ", ".join(missing))
    sizes = (args.sizes or ("none" if args.files else "small,1m,4m,16m,10m")).split(",")
    meshes = [
        DATA / f"{kind}_{size}.{ext}"
        for size in sizes
        for kind in args.kinds.split(",")
        for ext in args.formats.split(",")
    ]
    meshes = [m for m in meshes if m.exists()]
    if "small" in sizes:
        meshes = SMALL + meshes
    meshes = [path.resolve() for path in args.files if path.resolve() not in meshes] + meshes
    if not meshes:
        sys.exit("no benchmark meshes: run python benchmarks/make_meshes.py first")
    compile_bytecode()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        if "whole" in sections:
            whole_runs(meshes, args.runs, args.peer_python, tmp)
        # The window sections: --files, and the generated STLs up to 4M (and for the first
        # picture, the bundled model and the bunny).
        files = [path.resolve() for path in args.files]
        stls = [m for m in meshes if m.parent == DATA and m.suffix == ".stl"]
        stls = [m for m in stls if mesh_size(m) <= 4e6]
        if "first" in sections:
            small = [m for m in meshes if m in SMALL[:2]]
            first_pictures(files + small + stls, args.runs, args.peer_python, tmp)
        if "window" in sections:
            window_frames(files + stls, tmp)
        if "many" in sections:
            # An open scan (back faces drawn) and a closed CAD part (culled from view 2 on).
            for name in ("bunny.ply", "fandisk.obj"):
                render_many(HERE.parent / "tests" / "data" / name, 100, args.peer_python, tmp)
        # Last: it loads the meshes into this process, and a child forked after that would
        # report this process's peak memory as its own (Linux keeps ru_maxrss across exec).
        chosen = [Path(n) if Path(n).is_file() else DATA / n for n in args.phases_of] or [
            m for m in meshes if m.suffix == ".stl" and "4m" in m.stem
        ]
        if "kernels" in sections:
            for mesh in chosen:
                kernel_steps(mesh, min(args.runs, 3))
        if "phases" in sections:
            for mesh in chosen:
                phases(mesh)


if __name__ == "__main__":
    main()
