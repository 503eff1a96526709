"""Write the benchmark meshes (deterministic): a bumpy torus as binary STL and OBJ.

    python benchmarks/make_meshes.py            # 1M-triangle STL + OBJ, 4M STL
    python benchmarks/make_meshes.py --small    # 100k-triangle versions, for a quick run

A (u, v) grid of n_u x n_v quads gives 2 * n_u * n_v triangles; the surface has smooth
curvature everywhere and ridges, so normals and shading do real work.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

OUT = Path(__file__).parent / "data"


def bumpy_torus(n_u: int, n_v: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (float64) and triangle indices of a closed, ridged torus."""
    u = np.linspace(0, 2 * np.pi, n_u, endpoint=False)
    v = np.linspace(0, 2 * np.pi, n_v, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    r = 0.35 + 0.04 * np.sin(7 * uu) * np.cos(5 * vv)
    x = (1 + r * np.cos(vv)) * np.cos(uu)
    y = (1 + r * np.cos(vv)) * np.sin(uu)
    z = r * np.sin(vv) + 0.1 * np.sin(3 * uu)
    vertices = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    a = i * n_v + j
    b = ((i + 1) % n_u) * n_v + j
    c = ((i + 1) % n_u) * n_v + (j + 1) % n_v
    d = i * n_v + (j + 1) % n_v
    faces = np.concatenate([np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
                            np.column_stack([a.ravel(), c.ravel(), d.ravel()])])
    return vertices, faces


def write_binary_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    tri = vertices[faces].astype(np.float32)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    record = np.zeros(len(faces), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["n"], record["v"] = normals, tri
    with open(path, "wb") as handle:
        handle.write(b"orbitview benchmark mesh".ljust(80, b" "))
        handle.write(np.uint32(len(faces)).tobytes())
        handle.write(record.tobytes())


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    with open(path, "w") as handle:
        np.savetxt(handle, vertices, fmt="v %.6f %.6f %.6f")
        np.savetxt(handle, faces + 1, fmt="f %d %d %d")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="100k-triangle meshes only")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    plans = [("100k", 500, 100)] if args.small else [("1m", 1000, 500), ("4m", 2000, 1000)]
    for label, n_u, n_v in plans:
        vertices, faces = bumpy_torus(n_u, n_v)
        stl = OUT / f"torus_{label}.stl"
        if not stl.exists():
            write_binary_stl(stl, vertices, faces)
            print(f"wrote {stl} ({len(faces):,} triangles)")
        if label != "4m":
            obj = OUT / f"torus_{label}.obj"
            if not obj.exists():
                write_obj(obj, vertices, faces)
                print(f"wrote {obj}")


if __name__ == "__main__":
    main()
