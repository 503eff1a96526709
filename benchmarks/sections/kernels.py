"""The kernels section: each step the compiled kernels do, beside the numpy path."""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

from sections.shared import print_table, triangles_label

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
