"""Write the benchmark meshes (deterministic, no downloads): the kinds of mesh users open.

    python benchmarks/make_meshes.py                 # every kind at 1M and 4M triangles
    python benchmarks/make_meshes.py --sizes 100k    # small versions, for a quick run
    python benchmarks/make_meshes.py --huge          # also the 16M-triangle scan (800 MB STL)
    python benchmarks/make_meshes.py --list          # what would be written, and where

Kinds (each as binary STL, binary PLY and OBJ, named KIND_SIZE.EXT in benchmarks/data/):
- smooth:  an analytic bumpy torus, smooth curvature everywhere (the easy case);
- scan:    a closed tube around a torus knot with bumps and random per-vertex displacement
           of 0.4% of its size (every 3D scan is noisy: almost every vertex has a bent face);
- partial: an open height-field scan with holes and a ragged border;
- cad:     a triangle soup of many faceted solids (boxes, hex prisms, 48-sided cylinders
           with fan caps) on a plate: sharp edges everywhere, high-valence cap centres;
and cloud_10m.ply, a 10M-point coloured point cloud (binary PLY).
Files already written are kept; delete benchmarks/data/ to make them again.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np

OUT = Path(__file__).parent / "data"
SIZES = {"100k": 100_000, "1m": 1_000_000, "4m": 4_000_000, "16m": 16_000_000}
FORMATS = ("stl", "ply", "obj")

Mesh = tuple[np.ndarray, np.ndarray]  # (vertices float64 (n, 3), faces int64 (m, 3))


def grid_faces(n_u: int, n_v: int, wrap_u: bool, wrap_v: bool) -> np.ndarray:
    """Two triangles per quad of an n_u x n_v vertex grid (wrapping where asked)."""
    i, j = np.meshgrid(
        np.arange(n_u if wrap_u else n_u - 1), np.arange(n_v if wrap_v else n_v - 1), indexing="ij"
    )
    a = i * n_v + j
    b = ((i + 1) % n_u) * n_v + j
    c = ((i + 1) % n_u) * n_v + (j + 1) % n_v
    d = i * n_v + (j + 1) % n_v
    return np.concatenate(
        [
            np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
            np.column_stack([a.ravel(), c.ravel(), d.ravel()]),
        ]
    )


def smooth_torus(triangles: int) -> Mesh:
    """A closed, ridged torus: smooth curvature everywhere."""
    n_v = max(int(np.sqrt(triangles / 4)), 8)
    n_u = max(triangles // (2 * n_v), 8)
    u = np.linspace(0, 2 * np.pi, n_u, endpoint=False)
    v = np.linspace(0, 2 * np.pi, n_v, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    r = 0.35 + 0.04 * np.sin(7 * uu) * np.cos(5 * vv)
    x = (1 + r * np.cos(vv)) * np.cos(uu)
    y = (1 + r * np.cos(vv)) * np.sin(uu)
    z = r * np.sin(vv) + 0.1 * np.sin(3 * uu)
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()]), grid_faces(n_u, n_v, True, True)


def noisy_knot(triangles: int, seed: int = 1) -> Mesh:
    """A closed tube around a (2, 3) torus knot, bumpy, with per-vertex noise of 0.4% of
    its size along the tube's radius (like a scanner's depth noise)."""
    n_v = max(int(np.sqrt(triangles / 28)), 8)  # about square quads: the knot is long
    n_u = max(triangles // (2 * n_v), 8)
    t = np.linspace(0, 2 * np.pi, n_u, endpoint=False)[:, None]
    s = np.linspace(0, 2 * np.pi, n_v, endpoint=False)[None, :]
    centre = np.stack(
        [(2 + np.cos(3 * t)) * np.cos(2 * t), (2 + np.cos(3 * t)) * np.sin(2 * t), np.sin(3 * t)],
        -1,
    )
    # The knot lies on a torus: that torus's normal is perpendicular to the knot's tangent,
    # periodic, and gives a twist-free frame for the tube.
    normal = np.stack(
        [np.cos(3 * t) * np.cos(2 * t), np.cos(3 * t) * np.sin(2 * t), np.sin(3 * t)], -1
    )
    tangent = np.gradient(centre, axis=0)
    binormal = np.cross(tangent, normal)
    binormal /= np.linalg.norm(binormal, axis=-1, keepdims=True)
    rng = np.random.default_rng(seed)
    radius = 0.45 + 0.05 * np.sin(40 * t) * np.cos(6 * s)
    radius = radius + rng.normal(0.0, 0.004 * 6.0, (n_u, n_v))  # the knot is ~6 units wide
    points = centre + radius[..., None] * (
        np.cos(s)[..., None] * normal + np.sin(s)[..., None] * binormal
    )
    return points.reshape(-1, 3), grid_faces(n_u, n_v, True, True)


def partial_scan(triangles: int, seed: int = 2) -> Mesh:
    """An open height field seen from one side: noisy, with holes and a ragged border."""
    n = max(int(np.sqrt(triangles / 0.95)), 16)  # the border and holes drop half the faces
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n), indexing="ij")
    rng = np.random.default_rng(seed)
    z = 0.3 * np.exp(-3 * (x * x + y * y)) + 0.05 * np.sin(9 * x) * np.cos(7 * y)
    z += rng.normal(0.0, 0.004 * 2.0, z.shape)
    vertices = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    faces = grid_faces(n, n, False, False)
    middle = vertices[faces].mean(axis=1)
    angle = np.arctan2(middle[:, 1], middle[:, 0])
    border = 0.85 + 0.08 * np.sin(7 * angle) + 0.04 * np.sin(23 * angle + 1.0)
    keep = np.hypot(middle[:, 0], middle[:, 1]) < border
    for cx, cy, r in rng.uniform([-0.6, -0.6, 0.03], [0.6, 0.6, 0.12], (25, 3)):
        keep &= np.hypot(middle[:, 0] - cx, middle[:, 1] - cy) > r
    return compact(vertices, faces[keep])


def compact(vertices: np.ndarray, faces: np.ndarray) -> Mesh:
    """Drop the vertices no face uses (a scanner's holes leave none behind)."""
    used, new_index = np.unique(faces, return_inverse=True)
    return vertices[used], new_index.reshape(-1, 3)


def _prism(sections: int) -> Mesh:
    """A unit prism (radius 1, z from 0 to 1) with `sections` sides and fan caps."""
    angle = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    ring = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(sections)])
    vertices = np.vstack([ring, ring + np.array([0, 0, 1.0]), [[0, 0, 0], [0, 0, 1]]])
    k = np.arange(sections)
    k1 = (k + 1) % sections
    bottom, top = 2 * sections, 2 * sections + 1
    faces = np.concatenate(
        [
            np.column_stack([k, k1, k1 + sections]),
            np.column_stack([k, k1 + sections, k + sections]),
            np.column_stack([np.full(sections, bottom), k1, k]),
            np.column_stack([np.full(sections, top), k + sections, k1 + sections]),
        ]
    )
    return vertices, faces


def _box() -> Mesh:
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (0, 1)], float)
    faces = np.array(
        [
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
        ]
    )
    return corners, faces


def cad_parts(triangles: int, seed: int = 3) -> list[Mesh]:
    """Many faceted solids on a plate, each its own indexed mesh (as a CAD export is)."""
    templates = [_box(), _prism(6), _prism(48)]
    rng = np.random.default_rng(seed)
    kinds = rng.choice(3, size=max(triangles // 80, 1), p=[0.35, 0.3, 0.35])
    # Trim the count of solids until the total is close to the target.
    sizes = np.array([len(templates[k][1]) for k in kinds])
    kinds = kinds[np.cumsum(sizes) <= triangles - 12] if sizes.sum() > triangles else kinds
    side = int(np.ceil(np.sqrt(len(kinds))))
    parts = [
        (
            np.array(
                [
                    [-1, -1, -0.2],
                    [1, -1, -0.2],
                    [1, 1, -0.2],
                    [-1, 1, -0.2],
                    [-1, -1, 0],
                    [1, -1, 0],
                    [1, 1, 0],
                    [-1, 1, 0],
                ]
            )
            * [side, side, 1],
            np.array(
                [
                    [0, 2, 1],
                    [0, 3, 2],
                    [4, 5, 6],
                    [4, 6, 7],
                    [0, 1, 5],
                    [0, 5, 4],
                    [1, 2, 6],
                    [1, 6, 5],
                    [2, 3, 7],
                    [2, 7, 6],
                    [3, 0, 4],
                    [3, 4, 7],
                ]
            ),
        )
    ]
    cells = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1)
    cells = cells.reshape(-1, 2)[: len(kinds)] * 2.0 - side + 1.0
    scale = rng.uniform([0.3, 0.3, 0.3], [0.9, 0.9, 2.5], (len(kinds), 3))
    turn = rng.uniform(0, np.pi, len(kinds))
    for kind in range(3):
        chosen = np.flatnonzero(kinds == kind)
        vertices, faces = templates[kind]
        c, s = np.cos(turn[chosen])[:, None], np.sin(turn[chosen])[:, None]
        local = vertices[None] * scale[chosen][:, None]
        x = c * local[..., 0] - s * local[..., 1] + cells[chosen, 0][:, None]
        y = s * local[..., 0] + c * local[..., 1] + cells[chosen, 1][:, None]
        placed = np.stack([x, y, local[..., 2]], -1)
        offsets = np.arange(len(chosen))[:, None, None] * len(vertices)
        parts.append((placed.reshape(-1, 3), (faces[None] + offsets).reshape(-1, 3)))
    return parts


def cad_soup(triangles: int) -> Mesh:
    parts = cad_parts(triangles)
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    return (
        np.vstack([v for v, _ in parts]),
        np.vstack([f + o for (_, f), o in zip(parts, offsets, strict=False)]),
    )


KINDS: dict[str, Callable[[int], Mesh]] = {
    "smooth": smooth_torus,
    "scan": noisy_knot,
    "partial": partial_scan,
    "cad": cad_soup,
}


def write_binary_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    record = np.zeros(len(faces), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    for part in range(0, len(faces), 1 << 20):  # chunks: a 16M soup in float64 is 1 GB
        tri = vertices[faces[part : part + (1 << 20)]].astype(np.float32)
        normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
        record["n"][part : part + len(tri)], record["v"][part : part + len(tri)] = normals, tri
    with open(path, "wb") as handle:
        handle.write(b"orbitview benchmark mesh".ljust(80, b" "))
        handle.write(np.uint32(len(faces)).tobytes())
        handle.write(record.tobytes())


def write_binary_ply(
    path: Path, vertices: np.ndarray, faces: np.ndarray | None, colors: np.ndarray | None = None
) -> None:
    """Little-endian binary PLY: float vertices (with uchar colours if given), and faces
    as a uchar count and three int indices."""
    vertex_type = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        vertex_type += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertices)}"]
    header += [f"property {'float' if t == '<f4' else 'uchar'} {name}" for name, t in vertex_type]
    if faces is not None:
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    record = np.empty(len(vertices), dtype=vertex_type)
    for axis, name in enumerate("xyz"):
        record[name] = vertices[:, axis]
    if colors is not None:
        for channel, name in enumerate(("red", "green", "blue")):
            record[name] = colors[:, channel]
    with open(path, "wb") as handle:
        handle.write(("\n".join([*header, "end_header"]) + "\n").encode())
        handle.write(record.tobytes())
        if faces is not None:
            face = np.empty(len(faces), dtype=[("n", "u1"), ("i", "<i4", 3)])
            face["n"], face["i"] = 3, faces
            handle.write(face.tobytes())


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    with open(path, "w") as handle:
        handle.write("# orbitview benchmark mesh\n")
        np.savetxt(handle, vertices, fmt="v %.6f %.6f %.6f")
        np.savetxt(handle, faces + 1, fmt="f %d %d %d")


WRITERS = {"stl": write_binary_stl, "ply": write_binary_ply, "obj": write_obj}


def point_cloud(points: int, seed: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Points on a noisy knot tube, coloured by position (like a coloured lidar scan)."""
    vertices, _ = noisy_knot(2 * points, seed)
    vertices = vertices[:points]
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    colors = np.clip((vertices - lo) / (hi - lo) * 255, 0, 255).astype(np.uint8)
    return vertices, colors


def plan(sizes: list[str], huge: bool) -> list[tuple[Path, Callable[[Path], None]]]:
    """(file, how to write it) for every benchmark file."""
    jobs: list[tuple[Path, Callable[[Path], None]]] = []
    for size in sizes:
        for kind, make in KINDS.items():
            for ext in FORMATS:

                def write(path: Path, make=make, size=size, ext=ext) -> None:
                    WRITERS[ext](path, *make(SIZES[size]))

                jobs.append((OUT / f"{kind}_{size}.{ext}", write))
    if huge:
        jobs.append(
            (OUT / "scan_16m.stl", lambda path: write_binary_stl(path, *noisy_knot(SIZES["16m"])))
        )
    jobs.append(
        (OUT / "cloud_10m.ply", lambda path: write_binary_ply(path, *_cloud_parts(10_000_000)))
    )
    return jobs


def _cloud_parts(points: int) -> tuple[np.ndarray, None, np.ndarray]:
    vertices, colors = point_cloud(points)
    return vertices, None, colors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sizes", default="1m,4m", help="comma-separated sizes from " + ", ".join(SIZES)
    )
    parser.add_argument("--huge", action="store_true", help="also scan_16m.stl (800 MB)")
    parser.add_argument("--list", action="store_true", help="print the files, write nothing")
    args = parser.parse_args()
    sizes = [s for s in args.sizes.split(",") if s]
    unknown = [s for s in sizes if s not in SIZES]
    if unknown:
        parser.error(f"unknown size {unknown[0]!r}; choose from {', '.join(SIZES)}")
    OUT.mkdir(exist_ok=True)
    for path, write in plan(sizes, args.huge):
        if args.list:
            print(path)
        elif not path.exists():
            partial = path.with_name(path.name + ".partial")
            write(partial)
            partial.replace(path)  # an interrupted run leaves no half-written mesh
            print(f"wrote {path} ({path.stat().st_size / 2**20:.0f} MiB)")


if __name__ == "__main__":
    main()
