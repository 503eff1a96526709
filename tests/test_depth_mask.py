"""Depth and mask images of headless views (real EGL, real meshes), and their writers."""

from __future__ import annotations

import os

import numpy as np
import pytest
import trimesh
from PIL import Image

from orbitview.camera.camera import ORTHOGRAPHIC, PERSPECTIVE, Camera
from orbitview.camera.views import start_camera
from orbitview.gl.frame import RenderStyle
from orbitview.io.image import (
    DEPTH_PNG_MAX,
    partial_name,
    save_depth_png,
    save_mask_png,
    save_npy,
)
from orbitview.mesh.model import LINES, Model, Primitive

SIZE = (320, 240)
MAGENTA = (1.0, 0.0, 1.0)  # a background no lit grey model comes near


def model_pixels(image: np.ndarray) -> np.ndarray:
    """The pixels of a picture on a solid magenta background that are not background."""
    return np.abs(image.astype(int) - [255, 0, 255]).max(axis=2) > 12


def edge_band(mask: np.ndarray) -> np.ndarray:
    """The pixels within one pixel (8-neighbourhood) of where `mask` changes."""
    padded = np.pad(mask, 1, mode="edge")
    height, width = mask.shape
    shifted = [
        padded[1 + dy : 1 + dy + height, 1 + dx : 1 + dx + width]
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
    ]
    return np.any(shifted, axis=0) & ~np.all(shifted, axis=0)


def read_depth_png(path) -> tuple[np.ndarray, dict]:
    """Steps as int64 (Pillow gives uint16, or int32 in some versions) and the PNG text."""
    with Image.open(path) as image:
        return np.asarray(image).astype(np.int64), dict(image.text)


@pytest.fixture()
def solid(fresh):
    """The shared renderer at SIZE on a solid magenta background."""
    fresh.resize(SIZE)
    fresh.style = RenderStyle().with_background(MAGENTA)
    return fresh


@pytest.mark.egl
@pytest.mark.parametrize("projection", [PERSPECTIVE, ORTHOGRAPHIC])
def test_box_face_depth_is_the_distance_less_half_the_box(solid, projection):
    solid.set_model(trimesh.creation.box((1.0, 1.0, 0.8)))
    depth = solid.render_depth(Camera(distance=3.0, projection=projection))
    assert depth.dtype == np.float32 and depth.shape == (SIZE[1], SIZE[0])
    # The front face, 0.4 in front of the target, is the whole silhouette: flat at 2.6.
    face = depth[depth > 0]
    assert face.size > 0.05 * depth.size
    assert float(depth[SIZE[1] // 2, SIZE[0] // 2]) == pytest.approx(2.6, rel=1e-3)
    assert np.allclose(face, 2.6, rtol=1e-3)
    assert depth[0, 0] == depth[-1, -1] == depth[0, -1] == depth[-1, 0] == 0.0


@pytest.mark.egl
@pytest.mark.parametrize("projection", [PERSPECTIVE, ORTHOGRAPHIC])
def test_mask_is_the_model_pixels_of_the_picture(solid, data_dir, projection):
    model = solid.set_model(data_dir / "bunny.ply")
    camera = start_camera(model.bounds, "front", "y", SIZE[0] / SIZE[1])
    camera = Camera(camera.target, camera.distance, camera.orientation, projection=projection)
    picture = model_pixels(solid.render(camera))
    mask = solid.render_mask(camera)
    depth = solid.render_depth(camera)
    assert mask.dtype == bool and mask.shape == picture.shape
    assert np.array_equal(mask, depth > 0)
    # The bunny is no mirror image of itself upside down: a flipped mask would fail this.
    assert (mask & picture).sum() / (mask | picture).sum() >= 0.98
    # Anti-aliasing only moves the outline, by at most a pixel.
    assert not ((mask != picture) & ~edge_band(mask)).any()


@pytest.mark.egl
def test_sphere_depth_grows_from_the_centre_to_the_rim(solid):
    solid.set_model(trimesh.creation.icosphere(subdivisions=4, radius=1.0))
    depth = solid.render_depth(Camera(distance=3.0))
    centre_row = depth[SIZE[1] // 2, SIZE[0] // 2 :]
    row = centre_row[centre_row > 0]
    assert len(row) > 20
    assert float(row[0]) == pytest.approx(2.0, rel=1e-3)  # the near pole
    assert (np.diff(row) > 0).all()
    assert row[-1] > 2.3  # towards the rim, where the surface turns away


@pytest.mark.egl
def test_points_and_lines_give_depth(solid, data_dir):
    model = solid.set_model(data_dir / "points_bin.ply")
    camera = solid.default_camera()
    mask = solid.render_mask(camera)
    assert mask.sum() >= 5  # five points, each a few pixels across
    assert not (mask & ~model_pixels(solid.render(camera))).any()
    depths = [camera.depth_of(p) for p in model.primitives[0].positions]
    seen = solid.render_depth(camera)[mask]
    assert min(depths) * 0.999 <= seen.min() and seen.max() <= max(depths) * 1.001

    positions = np.float32([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]])
    cross = Model([Primitive(LINES, positions)], np.float64([[-1, -1, 0], [1, 1, 0]]))
    solid.set_model(cross)
    depth = solid.render_depth(Camera(distance=4.0))
    assert (depth > 0).sum() > SIZE[1]  # two lines across the picture
    assert np.allclose(depth[depth > 0], 4.0, rtol=1e-3)


@pytest.mark.egl
def test_depth_leaves_out_the_overlays_and_keeps_the_style(solid, data_dir):
    model = solid.set_model(data_dir / "bunny.ply")
    camera = start_camera(model.bounds, "iso", "y", SIZE[0] / SIZE[1])
    plain = solid.render_depth(camera)
    solid.style = RenderStyle(show_axes=True, show_grid=True, wireframe=True)
    assert np.array_equal(solid.render_depth(camera), plain)
    assert solid.style == RenderStyle(show_axes=True, show_grid=True, wireframe=True)


@pytest.mark.egl
def test_depth_calls_change_no_picture_and_follow_the_size(solid, data_dir):
    model = solid.set_model(data_dir / "bunny.ply")
    camera = start_camera(model.bounds, "front", "y", SIZE[0] / SIZE[1])
    before = solid.render(camera)
    solid.render_depth(camera)
    solid.render_mask(camera)
    assert np.array_equal(solid.render(camera), before)
    solid.resize((200, 100))
    assert solid.render_depth("front").shape == (100, 200)
    assert solid.render_mask("front").shape == (100, 200)


@pytest.mark.egl
def test_rendered_depth_survives_a_16_bit_png(solid, data_dir, tmp_path):
    model = solid.set_model(data_dir / "bunny.ply")
    depth = solid.render_depth(start_camera(model.bounds, "iso", "y", SIZE[0] / SIZE[1]))
    path = tmp_path / "views" / "depth.png"
    scale = save_depth_png(depth, path)
    steps, text = read_depth_png(path)
    assert scale == pytest.approx(float(depth.max()) / DEPTH_PNG_MAX)
    assert float(text["depth_scale"]) == scale
    assert steps.max() == DEPTH_PNG_MAX
    assert np.array_equal(steps == 0, depth == 0)
    assert np.abs(steps * scale - depth).max() <= scale / 2 * 1.0001
    assert os.listdir(path.parent) == ["depth.png"]


def test_depth_png_of_an_empty_picture_and_of_tiny_depths(tmp_path):
    assert save_depth_png(np.zeros((4, 5), np.float32), tmp_path / "empty.png") == 1.0
    assert read_depth_png(tmp_path / "empty.png")[0].max() == 0
    depth = np.float32([[0.0, 1e-9, 1000.0]])
    scale = save_depth_png(depth, tmp_path / "tiny.png")
    assert read_depth_png(tmp_path / "tiny.png")[0].tolist() == [[0, 1, DEPTH_PNG_MAX]]
    assert scale == pytest.approx(1000.0 / DEPTH_PNG_MAX)


@pytest.mark.parametrize("bad", [np.float32([[1.0, -0.5]]), np.float32([[np.nan, 1.0]])])
def test_depth_png_refuses_negative_and_non_finite_depth(tmp_path, bad):
    with pytest.raises(ValueError, match="depth"):
        save_depth_png(bad, tmp_path / "d.png")
    assert list(tmp_path.iterdir()) == []


def test_mask_png_is_255_where_true(tmp_path):
    mask = np.zeros((6, 7), bool)
    mask[1:3, 2:6] = True
    save_mask_png(mask, tmp_path / "mask.png")
    with Image.open(tmp_path / "mask.png") as image:
        assert image.mode == "L"
        values = np.asarray(image)
    assert np.array_equal(values, np.where(mask, 255, 0))
    assert sorted(os.listdir(tmp_path)) == ["mask.png"]


def test_npy_round_trip_is_exact_and_atomic(tmp_path):
    depth = np.random.default_rng(1).uniform(0.5, 9.0, (24, 32)).astype(np.float32)
    path = tmp_path / "depth.npy"
    save_npy(depth, path)
    loaded = np.load(path)
    assert loaded.dtype == np.float32 and np.array_equal(loaded, depth)
    assert sorted(os.listdir(tmp_path)) == ["depth.npy"]  # no partial, no "depth.npy.npy"

    with pytest.raises(ValueError):  # pickles are refused, mid-write
        save_npy(np.array([object()]), path)
    assert np.array_equal(np.load(path), depth)  # the old file as it was
    assert not partial_name(path).exists()
