"""Rendered images of real meshes against committed baselines (see imagecompare.py)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from pyglm import glm

from imagecompare import (
    assert_matches_baseline,
    comparison_failures,
    load_baseline,
    renderer_info,
    renderer_note,
    updating,
    write_renderer,
)
from orbitview.camera.camera import ORTHOGRAPHIC, PERSPECTIVE, Camera
from orbitview.camera.views import standard_orientation, up_vector
from orbitview.gl.frame import RenderStyle
from orbitview.gl.offscreen import OffscreenRenderer
from orbitview.gl.target import NONE
from orbitview.io.loader import load

pytestmark = pytest.mark.egl

SIZE = (320, 240)


@pytest.fixture(scope="module")
def renderer(offscreen):
    """The renderer drawing these pictures: recorded in tests/baselines/RENDERER.txt when
    the baselines are refreshed, otherwise compared with it (a warning, not a failure,
    when it differs; a failing comparison repeats it)."""
    info = renderer_info(offscreen.ctx, offscreen.target.antialias)
    if updating():
        write_renderer(info)
    else:
        note = renderer_note(info)
        if note:
            warnings.warn(note, stacklevel=1)
    return info


CASES = [
    # (baseline name, file, view, up axis, threshold override and why)
    ("bunny_front", "bunny.ply", "front", "y", None),
    ("fandisk_iso", "fandisk.obj", "iso", "y", None),
    ("duck_textured", "Duck.glb", "front", "y", None),
    ("cycloidal_vertex_colours", "cycloidal.ply", "iso", "z", None),
    ("milk_truck_scene", "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", "iso", "y", None),
    ("pond_points", "pond.0.ply", "top", "y", None),
    ("teapot_stl_z_up", "teapot.stl", "iso", "z", None),
]


def _render_case(renderer, data_dir, filename, view, up, crease_deg=None, turn_deg=0.0):
    """The picture a case's baseline holds; `crease_deg` and `turn_deg` (about the world's
    vertical axis) perturb it."""
    renderer.resize(SIZE)
    model = (
        load(data_dir / filename)
        if crease_deg is None
        else load(data_dir / filename, crease_deg=crease_deg)
    )
    model = renderer.set_model(model)
    orientation = standard_orientation(view, up)
    if turn_deg:
        orientation = orientation * glm.angleAxis(math.radians(turn_deg), up_vector(up))
    camera = Camera(orientation=orientation).fit(model.bounds, aspect=SIZE[0] / SIZE[1])
    return renderer.render(camera)


@pytest.mark.parametrize(
    ("name", "filename", "view", "up", "threshold"), CASES, ids=[c[0] for c in CASES]
)
def test_mesh_matches_baseline(fresh, renderer, data_dir, name, filename, view, up, threshold):
    image = _render_case(fresh, data_dir, filename, view, up)
    if threshold is None:
        assert_matches_baseline(name, image, renderer=renderer)
    else:
        assert_matches_baseline(name, image, threshold, renderer=renderer)


STYLE_CASES = [
    # (baseline name, file, view, projection, style): each way of drawing has its own
    # compiled shader variant, so each gets a picture.
    ("fandisk_flat", "fandisk.obj", "iso", PERSPECTIVE, RenderStyle(flat_shading=True)),
    ("bunny_orthographic", "bunny.ply", "front", ORTHOGRAPHIC, RenderStyle()),
    (
        "fandisk_flat_orthographic",
        "fandisk.obj",
        "iso",
        ORTHOGRAPHIC,
        RenderStyle(flat_shading=True),
    ),
    ("fandisk_wireframe", "fandisk.obj", "iso", PERSPECTIVE, RenderStyle(wireframe=True)),
    ("duck_textured_flat", "Duck.glb", "front", PERSPECTIVE, RenderStyle(flat_shading=True)),
]


@pytest.mark.parametrize(
    ("name", "filename", "view", "projection", "style"),
    STYLE_CASES,
    ids=[c[0] for c in STYLE_CASES],
)
def test_style_matches_baseline(fresh, renderer, data_dir, name, filename, view, projection, style):
    fresh.resize(SIZE)
    fresh.style = style
    model = fresh.set_model(load(data_dir / filename))
    camera = Camera(orientation=standard_orientation(view, "y"), projection=projection).fit(
        model.bounds, aspect=SIZE[0] / SIZE[1]
    )
    assert_matches_baseline(name, fresh.render(camera), renderer=renderer)


# The comparison must see small changes of the picture: each of these, applied to
# fandisk_iso (a CAD part: flat faces, sharp edges, gentle curves), must fail it.
FANDISK = ("fandisk.obj", "iso", "y")


def _darker(fresh, data_dir):
    image = _render_case(fresh, data_dir, *FANDISK)
    return np.round(image * 0.88).astype(np.uint8)


def _shifted_one_pixel(fresh, data_dir):
    image = _render_case(fresh, data_dir, *FANDISK)
    shifted = image.copy()
    shifted[:, 1:] = image[:, :-1]  # one pixel to the right, the left column repeated
    return shifted


def _turned_one_degree(fresh, data_dir):
    return _render_case(fresh, data_dir, *FANDISK, turn_deg=1.0)


def _without_antialiasing(fresh, data_dir):
    fresh.resize(SIZE)  # makes the shared context current for the renderer borrowing it
    plain = OffscreenRenderer(SIZE, ctx=fresh.ctx, antialias=NONE)
    try:
        return _render_case(plain, data_dir, *FANDISK)
    finally:
        plain.close()


def _crease_10_degrees(fresh, data_dir):
    return _render_case(fresh, data_dir, *FANDISK, crease_deg=10.0)


PERTURBATIONS = {
    "darker_12_percent": _darker,
    "shifted_1_pixel": _shifted_one_pixel,
    "turned_1_degree": _turned_one_degree,
    "antialiasing_off": _without_antialiasing,
    "crease_10_not_35": _crease_10_degrees,
}


def test_unperturbed_render_passes(fresh, data_dir):
    """The control for test_perturbed_render_fails: the same render, unchanged, matches."""
    image = _render_case(fresh, data_dir, *FANDISK)
    assert comparison_failures(image, load_baseline("fandisk_iso")) == []


@pytest.mark.parametrize("perturbation", list(PERTURBATIONS))
def test_perturbed_render_fails(fresh, data_dir, perturbation):
    image = PERTURBATIONS[perturbation](fresh, data_dir)
    assert comparison_failures(image, load_baseline("fandisk_iso")), (
        f"fandisk_iso {perturbation.replace('_', ' ')} still matches its baseline"
    )
