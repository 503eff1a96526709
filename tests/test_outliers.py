"""A few vertices far outside the rest (a flipped bit, a bad buffer view) must not frame
the real geometry down to nothing: the view frames the rest, and the user is told."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from orbitview.io.loader import load
from orbitview.mesh.lod import grid_cells
from orbitview.mesh.normals import face_normals

DATA = Path(__file__).parent / "data"


def write_binary_stl(path: Path, triangles: np.ndarray) -> None:
    records = np.zeros(len(triangles), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = triangles
    path.write_bytes(b"\0" * 80 + struct.pack("<I", len(triangles)) + records.tobytes())


def screenshot(source: Path, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orbitview", str(source), "--screenshot", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )


def model_pixels(png: Path) -> np.ndarray:
    """Where the picture is not the background gradient (whose rows are one colour)."""
    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    background = np.median(image[:, :40], axis=1, keepdims=True)
    return np.abs(image - background).max(axis=2) > 12


@pytest.mark.parametrize("far", [7e14, 7e20, 7e31])
def test_a_bit_flipped_stl_vertex_leaves_the_model_framed_and_warns(tmp_path, far):
    bunny = trimesh.load(DATA / "bunny.ply")
    triangles = bunny.vertices[bunny.faces].astype(np.float32)
    write_binary_stl(tmp_path / "clean.stl", triangles)
    triangles[100, 1, 0] = far
    write_binary_stl(tmp_path / "flipped.stl", triangles)
    clean, flipped = (
        screenshot(tmp_path / "clean.stl", tmp_path / "clean.png"),
        screenshot(tmp_path / "flipped.stl", tmp_path / "flipped.png"),
    )
    assert clean.returncode == 0 and flipped.returncode == 0, flipped.stderr
    assert "1 vertex lies far outside the rest" in flipped.stderr
    assert f"up to {far:.3g} units away" in flipped.stderr
    assert "the view frames the rest" in flipped.stderr
    assert "far outside" not in clean.stderr
    seen, expected = model_pixels(tmp_path / "flipped.png"), model_pixels(tmp_path / "clean.png")
    assert expected.mean() > 0.05  # the bunny fills a good part of the picture
    assert (seen & expected).sum() / expected.sum() > 0.97  # and still does


def test_a_far_vertex_in_an_indexed_mesh_is_left_out_of_the_bounds():
    bunny = trimesh.load(DATA / "bunny.ply")
    vertices = np.array(bunny.vertices)
    size = np.ptp(vertices, axis=0).max()
    vertices[5] = (2.1e9, 0.0, 0.0)
    model = load((vertices, bunny.faces))
    assert np.ptp(model.bounds, axis=0).max() == pytest.approx(size, rel=0.01)
    assert model.warnings == [
        "1 vertex lies far outside the rest (up to 2.1e+09 units away; a corrupt file?); "
        "the view frames the rest"
    ]


def test_parts_that_really_lie_apart_are_all_framed():
    box = trimesh.creation.box()
    far_box = box.copy()
    far_box.apply_translation((50.0, 0.0, 0.0))
    model = load(trimesh.util.concatenate([box, far_box]))
    assert model.warnings == []
    assert np.ptp(model.bounds, axis=0)[0] == pytest.approx(51.0)


def test_face_normals_of_the_rest_stay_right_beside_a_far_vertex():
    grid = trimesh.creation.icosphere(subdivisions=4)
    vertices = np.array(grid.vertices, dtype=np.float32)
    _, expected = face_normals(vertices, grid.faces)
    vertices[0] = (7e25, 0.0, 0.0)
    weighted, unit = face_normals(vertices, grid.faces)
    untouched = ~(grid.faces == 0).any(axis=1)
    assert np.isfinite(weighted).all() and np.isfinite(unit).all()
    np.testing.assert_allclose(unit[untouched], expected[untouched], atol=1e-5)


def test_the_reduced_copy_keeps_its_cells_beside_a_far_vertex():
    sphere = trimesh.creation.icosphere(subdivisions=6)
    positions = np.array(sphere.vertices)
    _, cells = grid_cells(positions, 64)
    positions[0] = (7e20, 0.0, 0.0)
    _, cells_with_outlier = grid_cells(positions, 64)
    assert cells_with_outlier == pytest.approx(cells, rel=0.01)
