"""The distance heatmap section: `orbitview A B --diff`'s closest-point query on 100k, 1M
and 4M pairs (B's vertices against A's triangles), beside the numpy fallback, trimesh's
`proximity.closest_point` (needs rtree) and, as a lower bound no surface query reaches,
scipy's k-d tree nearest vertex."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

from sections.shared import print_table

#: The pairs: (label, A's triangles, B's vertices), about.
PAIRS = (("100k", 100_000, 100_000), ("1M", 1_000_000, 1_000_000), ("4M", 4_000_000, 4_000_000))


def _bumpy_sphere(rows: int, wobble: float):
    """A UV sphere of about 4 rows^2 triangles and 2 rows^2 vertices, its radius waved by
    `wobble`: two such spheres differ everywhere by a little, as two scans of a part do."""
    import numpy as np
    import trimesh

    sphere = trimesh.creation.uv_sphere(radius=1.0, count=[rows, rows])
    v = sphere.vertices
    radius = 1.0 + wobble * np.sin(7 * v[:, 0]) * np.cos(5 * v[:, 1])
    return (v * radius[:, None]).astype(np.float32), sphere.faces


def _median(work: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def distance_heatmap(runs: int) -> None:
    """Seconds for each pair, medians of `runs` (the slow baselines: one run, 100k only)."""
    import numpy as np

    from orbitview.mesh import kernels

    rows = []
    for label, n_faces, n_points in PAIRS:
        a = _bumpy_sphere(round(np.sqrt(n_faces / 4)), 0.01)
        b = _bumpy_sphere(round(np.sqrt(n_points / 2)), -0.01)
        rows.append(_row(label, a, b, runs))
    path = "compiled" if kernels.compiled_distance() is not None else "numpy (not built)"
    print_table(
        f"Distance heatmap: closest points on the surface ({path}), median of {runs}",
        [
            "pair",
            "B on A",
            "both ways (the summary)",
            "numpy fallback",
            "trimesh.proximity",
            "cKDTree nearest vertex (lower bound)",
        ],
        rows,
    )


def _row(label: str, a, b, runs: int) -> list[str]:
    from scipy.spatial import cKDTree

    from orbitview.mesh import distance

    one_way = _median(lambda: distance.closest_points(b[0], *a), runs)
    both = _median(lambda: distance.compare(a, b), runs)
    line = [f"{label}: {len(b[0]):,} vertices vs {len(a[1]):,} triangles"]
    line += [f"{one_way:.2f} s", f"{both:.2f} s"]
    if label == "100k":
        os.environ["ORBITVIEW_KERNELS"] = "numpy"
        line.append(f"{_median(lambda: distance.closest_points(b[0], *a), 1):.2f} s")
        os.environ.pop("ORBITVIEW_KERNELS")
        line.append(_trimesh_seconds(a, b[0]))
    else:
        line += ["-", "-"]
    tree_seconds = _median(lambda: cKDTree(a[0]).query(b[0], workers=-1), runs)
    return [*line, f"{tree_seconds:.2f} s"]


def _trimesh_seconds(a, points) -> str:
    import trimesh

    try:
        import rtree  # noqa: F401  (trimesh's triangle index)
    except ImportError:
        return "not installed (needs rtree)"
    mesh = trimesh.Trimesh(a[0], a[1], process=False)
    start = time.perf_counter()
    trimesh.proximity.closest_point(mesh, points)
    return f"{time.perf_counter() - start:.2f} s"
