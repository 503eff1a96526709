"""Rendered images of real meshes against committed baselines (see imagecompare.py)."""

from __future__ import annotations

import pytest

from imagecompare import assert_matches_baseline
from orbitview.camera.camera import ORTHOGRAPHIC, PERSPECTIVE, Camera
from orbitview.camera.views import standard_orientation
from orbitview.gl.renderer import RenderStyle
from orbitview.io.loader import load

pytestmark = pytest.mark.egl

SIZE = (320, 240)

CASES = [
    # (baseline name, file, view, up axis, threshold override and why)
    ("bunny_front", "bunny.ply", "front", "y", None),
    ("fandisk_iso", "fandisk.obj", "iso", "y", None),
    ("duck_textured", "Duck.glb", "front", "y", None),
    ("cycloidal_vertex_colours", "cycloidal.ply", "iso", "z", None),
    # 2048x2048 texture minified ~20x: mipmap filtering differs a little between drivers.
    ("milk_truck_scene", "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", "iso", "y", 0.02),
    ("pond_points", "pond.0.ply", "top", "y", None),
    ("teapot_stl_z_up", "teapot.stl", "iso", "z", None),
]


@pytest.mark.parametrize(("name", "filename", "view", "up", "threshold"), CASES,
                         ids=[c[0] for c in CASES])
def test_mesh_matches_baseline(fresh, data_dir, name, filename, view, up, threshold):
    fresh.resize(SIZE)
    model = fresh.set_model(load(data_dir / filename))
    camera = Camera(orientation=standard_orientation(view, up)).fit(
        model.bounds, aspect=SIZE[0] / SIZE[1])
    image = fresh.render(camera)
    if threshold is None:
        assert_matches_baseline(name, image)
    else:
        assert_matches_baseline(name, image, threshold)


STYLE_CASES = [
    # (baseline name, file, view, projection, style): each way of drawing has its own
    # compiled shader variant, so each gets a picture.
    ("fandisk_flat", "fandisk.obj", "iso", PERSPECTIVE, RenderStyle(flat_shading=True)),
    ("bunny_orthographic", "bunny.ply", "front", ORTHOGRAPHIC, RenderStyle()),
    ("fandisk_flat_orthographic", "fandisk.obj", "iso", ORTHOGRAPHIC,
     RenderStyle(flat_shading=True)),
    ("fandisk_wireframe", "fandisk.obj", "iso", PERSPECTIVE, RenderStyle(wireframe=True)),
    ("duck_textured_flat", "Duck.glb", "front", PERSPECTIVE, RenderStyle(flat_shading=True)),
]


@pytest.mark.parametrize(("name", "filename", "view", "projection", "style"), STYLE_CASES,
                         ids=[c[0] for c in STYLE_CASES])
def test_style_matches_baseline(fresh, data_dir, name, filename, view, projection, style):
    fresh.resize(SIZE)
    fresh.style = style
    model = fresh.set_model(load(data_dir / filename))
    camera = Camera(orientation=standard_orientation(view, "y"), projection=projection).fit(
        model.bounds, aspect=SIZE[0] / SIZE[1])
    assert_matches_baseline(name, fresh.render(camera))
