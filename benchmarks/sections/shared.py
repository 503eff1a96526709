"""What every section shares: where the meshes are and how a row names them, the table
printer, and the targets a row is judged by against f3d."""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).parent.parent  # benchmarks/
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
