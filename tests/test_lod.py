"""The reduced level of detail drawn while the camera moves: smaller, and looks the same."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from imagecompare import difference_fraction
from orbitview.camera.camera import Camera
from orbitview.io.loader import POINTS, TRIANGLES, Model, Primitive, load
from orbitview.mesh.lod import needs_lod, reduce_model, unique_triangles


@pytest.fixture(autouse=True)
def both_kernel_paths(kernel_path):
    """Every test here on numpy's path and on the compiled kernels' (conftest.py)."""
    return kernel_path


@pytest.fixture(scope="module")
def big_sphere():
    return load(trimesh.creation.icosphere(subdivisions=7))  # 327,680 triangles


def test_big_models_get_a_reduced_copy_near_the_target(big_sphere):
    assert needs_lod(big_sphere)
    reduced = reduce_model(big_sphere, target=50_000)
    assert 20_000 < reduced.count(TRIANGLES) < 75_000
    normals = reduced.primitives[0].normals
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)


def test_small_models_are_left_alone(data_dir):
    model = load(data_dir / "bunny.ply")
    assert not needs_lod(model)
    assert reduce_model(model).count(TRIANGLES) == model.count(TRIANGLES)


@pytest.mark.egl
def test_reduced_copy_renders_like_the_full_model(fresh, big_sphere):
    fresh.resize((256, 256))
    fresh.set_model(big_sphere)
    camera = Camera().fit(big_sphere.bounds)
    full = fresh.render(camera)
    fresh.renderer.set_reduced_model(reduce_model(big_sphere))
    reduced = fresh.render(camera, reduced_detail=True)
    assert difference_fraction(reduced, full) < 0.02


def _subdivided_cube(times: int) -> trimesh.Trimesh:
    box = trimesh.creation.box()
    vertices, faces = box.vertices, box.faces
    for _ in range(times):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    return trimesh.Trimesh(vertices, faces, process=False)


def test_reduced_copy_keeps_the_crease_angle():
    cube = load(_subdivided_cube(7))  # 196,608 triangles

    def corners_along_an_axis(crease_deg: float) -> float:
        (prim,) = reduce_model(cube, target=5_000, crease_deg=crease_deg).primitives
        normals = prim.normals[prim.indices.astype(np.int64)]
        return float(np.mean(np.abs(normals).max(axis=1) > np.cos(np.radians(3))))

    # Smoothing across the cube's edges (or bevelling them by merging vertices of two
    # faces) gives normals 45 degrees (edges) or 55 (corners) off the axes.
    assert corners_along_an_axis(35.0) == 1.0
    assert corners_along_an_axis(180.0) < 0.9


def test_textured_meshes_are_reduced_and_keep_their_texture():
    sphere = trimesh.creation.icosphere(subdivisions=7)
    direction = sphere.vertices / np.linalg.norm(sphere.vertices, axis=1, keepdims=True)
    uvs = np.column_stack(
        [
            np.arctan2(direction[:, 1], direction[:, 0]) / (2 * np.pi) + 0.5,
            np.arccos(np.clip(direction[:, 2], -1, 1)) / np.pi,
        ]
    )
    texture = np.zeros((2, 2, 4), np.uint8)
    prim = Primitive(
        TRIANGLES,
        sphere.vertices.astype(np.float32),
        sphere.faces.astype(np.uint32).ravel(),
        normals=direction.astype(np.float32),
        uvs=uvs.astype(np.float32),
        texture=texture,
    )
    model = Model([prim], np.array([[-1.0] * 3, [1.0] * 3]))
    assert needs_lod(model)
    (reduced,) = reduce_model(model, target=20_000).primitives
    assert reduced.element_count < 60_000
    assert reduced.texture is texture and reduced.uvs is not None
    assert len(reduced.uvs) == len(reduced.positions)
    # Each reduced vertex's UV is near the UV of its direction (no averaging across seams).
    d = reduced.positions / np.linalg.norm(reduced.positions, axis=1, keepdims=True)
    u = np.arctan2(d[:, 1], d[:, 0]) / (2 * np.pi) + 0.5
    assert np.median(np.abs(reduced.uvs[:, 0] - u)) < 0.01


def test_point_clouds_are_thinned_with_their_colours():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(2_000_000, 3)).astype(np.float32)
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    colors = np.zeros((len(points), 4), np.uint8)
    colors[:, 0] = 200
    colors[:, 3] = 255
    model = Model([Primitive(POINTS, points, colors=colors)], np.array([[-1.0] * 3, [1.0] * 3]))
    assert needs_lod(model)
    (thin,) = reduce_model(model).primitives
    assert thin.mode == POINTS
    assert 100_000 < thin.element_count < 500_000
    assert (thin.colors[:, 0] == 200).all() and (thin.colors[:, 1] == 0).all()


def test_duplicate_triangles_are_found_past_two_million_cells():
    # The old packing (a * n + b) * n + c overflowed int64 for n past about 2 million.
    n = 3_000_000
    faces = np.array([[n, n + 1, n + 2], [n + 2, n, n + 1], [1, 2, 3], [n + 2, n + 1, 5]])
    np.testing.assert_array_equal(unique_triangles(faces), [0, 2, 3])


def test_a_grid_far_off_the_target_is_corrected_more_than_once(monkeypatch, big_sphere):
    """cad_1m.stl (benchmarks) clustered to 6,353 triangles on the first grid and 79,060 on
    the corrected one, for a target of 30,000: dragging it ran at 20 frames/s. A third
    grid, between the two, lands near the target."""
    import orbitview.mesh.lod as lod

    counts = iter([6_353, 79_060, 20_662])
    grids = []

    def cluster(primitive, cells, crease_deg):
        grids.append(cells)
        kept = next(counts)
        return Primitive(TRIANGLES, primitive.positions, indices=np.zeros(3 * kept, np.uint32))

    monkeypatch.setattr(lod, "cluster", cluster)
    reduced = lod._reduced(big_sphere.primitives[0], 30_000, 35.0)
    assert reduced.element_count == 20_662
    assert grids[0] < grids[2] < grids[1]
