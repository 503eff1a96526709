"""The phases section: where one whole run's time goes, in one process."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from sections.shared import print_table, triangles_label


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
