"""The first view of any model: elevated three-quarter, so that nothing flat is edge-on;
the model's box filling the picture; the up axis the file itself says."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from orbitview.io.probe import probe

DATA = Path(__file__).parent / "data"


def file_up_axis(path: Path) -> str:
    """The up axis the probe finds in a file."""
    return probe(path).up


def screenshot(source: Path, out: Path, *options: str) -> np.ndarray:
    result = subprocess.run(
        [sys.executable, "-m", "orbitview", str(source), "--screenshot", str(out), *options],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def model_mask(image: np.ndarray) -> np.ndarray:
    """Pixels that are not the background gradient (each of its rows is one colour)."""
    background = np.median(image[:, :8], axis=1, keepdims=True)
    return np.abs(image - background).max(axis=2) > 12


@pytest.mark.parametrize("suffix", [".ply", ".obj"])
def test_a_flat_plate_is_seen_as_a_surface_not_edge_on(tmp_path, suffix):
    plate = trimesh.creation.box((10.0, 0.05, 10.0))  # lying flat in a y-up file
    plate.export(tmp_path / f"plate{suffix}")
    mask = model_mask(screenshot(tmp_path / f"plate{suffix}", tmp_path / "out.png"))
    assert mask.mean() > 0.2  # edge-on, from the front, it is a line: under 1%


def test_a_single_flat_polygon_in_a_y_up_obj_is_not_a_blank_picture(tmp_path):
    (tmp_path / "floor.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nf 1 2 3 4\n")
    mask = model_mask(screenshot(tmp_path / "floor.obj", tmp_path / "out.png"))
    assert mask.mean() > 0.1


def test_the_model_fills_the_picture(tmp_path):
    mask = model_mask(screenshot(DATA / "bunny.ply", tmp_path / "out.png", "--size", "640x360"))
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    height, width = (rows[-1] - rows[0]) / mask.shape[0], (columns[-1] - columns[0]) / mask.shape[1]
    assert max(height, width) > 0.6  # the bounding sphere left the bunny 0.37 of the width


def test_the_command_line_and_the_python_api_open_on_the_same_view(tmp_path):
    from orbitview import render

    cli = screenshot(DATA / "fandisk.obj", tmp_path / "cli.png", "--size", "320x240")
    api = render(DATA / "fandisk.obj", size=(320, 240)).astype(int)
    assert np.abs(cli - api).max() <= 2


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("name", "head", "up"),
    [
        ("part.obj", "# Blender v2.82 OBJ File\nv 0 0 0\n", "y"),
        ("part.obj", "# Exported from FreeCAD 0.21\nv 0 0 0\n", "z"),
        ("part.obj", "v 0 0 0\n", "y"),
        ("scan.ply", "ply\nformat ascii 1.0\ncomment Created by Blender 3.6\n", "z"),
        ("scan.ply", "ply\nformat ascii 1.0\ncomment VCGLIB generated\n", "y"),
        ("scene.dae", "<COLLADA><asset><up_axis>Z_UP</up_axis></asset>", "z"),
        ("scene.dae", "<COLLADA><asset><up_axis>Y_UP</up_axis></asset>", "y"),
        ("part.stl", "solid part\n", "z"),
        ("plate.3mf", "PK", "z"),
        ("model.gltf", "{}", "y"),
    ],
)
def test_the_up_axis_is_what_the_file_says(tmp_path, name, head, up):
    assert file_up_axis(write(tmp_path / name, head)) == up


def test_a_z_up_exporters_obj_stands_up(tmp_path):
    tower = trimesh.creation.box((1.0, 1.0, 6.0))  # tall along z, as a z-up CAD tool writes it
    text = trimesh.exchange.obj.export_obj(tower)
    (tmp_path / "tower.obj").write_text("# Exported from FreeCAD 0.21\n" + text)
    mask = model_mask(screenshot(tmp_path / "tower.obj", tmp_path / "out.png", "--view", "front"))
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    assert rows[-1] - rows[0] > 3 * (columns[-1] - columns[0])  # drawn standing, not lying


def test_the_title_says_where_in_the_list_the_rotation_mode_and_the_up_axis(egl_viewer):
    viewer = egl_viewer(files=(DATA / "bunny.ply", DATA / "20mm-xyz-cube.stl"))
    assert viewer.title().startswith("bunny.ply (1/2) - ")
    assert "trackball, y-up" in viewer.title()
    viewer.step_file(+1)
    assert viewer.title().startswith("20mm-xyz-cube.stl (2/2) - ")
    assert "trackball, z-up" in viewer.title()
