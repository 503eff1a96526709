"""Distances to a surface against known answers (spheres, a bumped plane, an asymmetric
pair), the compiled search against the numpy oracle, and the colormap."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from orbitview.mesh import distance, kernels
from orbitview.mesh.distance import closest_points, compare, diverging_colors

needs_kernels = pytest.mark.skipif(
    kernels._distance is None, reason="the compiled distance search is not built"
)
PATHS = ["numpy", pytest.param("compiled", marks=needs_kernels)]


@pytest.fixture(params=PATHS)
def path(request, monkeypatch) -> str:
    monkeypatch.setenv("ORBITVIEW_KERNELS", request.param)
    return request.param


def sphere(radius: float) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=radius)


def plane(n: int, size: float = 1.0, bump_at: tuple[int, int] | None = None, height=0.0):
    """An n x n grid of squares (two triangles each) over [0, size]^2 at z = 0, with one
    vertex raised by `height` where `bump_at` says."""
    x, y = np.meshgrid(np.linspace(0, size, n + 1), np.linspace(0, size, n + 1), indexing="ij")
    z = np.zeros_like(x)
    if bump_at is not None:
        z[bump_at] = height
    vertices = np.stack([x, y, z], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v = (i * (n + 1) + j).ravel()
    faces = np.concatenate(
        [np.stack([v, v + n + 1, v + 1], 1), np.stack([v + 1, v + n + 1, v + n + 2], 1)]
    )
    return vertices, faces


@pytest.mark.parametrize("radius", [1.01, 0.99])
def test_sphere_against_a_bigger_and_a_smaller_one(path, radius):
    a, b = sphere(1.0), sphere(radius)
    found = closest_points(b.vertices, a.vertices, a.faces)
    # A's facets lie inside the unit sphere by at most its sag (about 1.1e-3 here): the
    # tolerance; outside (radius 1.01) B's vertices face A's vertices, so exactly 0.01.
    sag = 1.0 - np.linalg.norm(a.triangles_center, axis=1).min()
    expected = radius - 1.0
    assert sag < 1.2e-3
    assert np.abs(found.distance - expected).max() <= (1e-6 if radius > 1 else sag)
    assert np.sign(found.distance).tolist() == [np.sign(expected)] * len(b.vertices)
    np.testing.assert_allclose(np.linalg.norm(found.points, axis=1), 1.0, atol=sag)
    assert found.faces.min() >= 0 and found.faces.max() < len(a.faces)


def test_a_plane_with_one_bump(path):
    flat = plane(20)
    bumped = plane(20, bump_at=(10, 10), height=0.2)
    found = closest_points(bumped[0], *flat)
    far = np.flatnonzero(np.abs(found.distance) > 1e-6)
    assert far.tolist() == [10 * 21 + 10]
    assert found.distance[far[0]] == pytest.approx(0.2, rel=1e-6)  # the plane faces +z


def test_hausdorff_both_ways_on_an_asymmetric_pair(path):
    big = plane(10, size=2.0)
    small_v, small_f = plane(4, size=1.0, bump_at=(2, 2), height=0.5)  # a spike at (0.5, 0.5)
    result = compare((big[0], big[1]), (small_v + np.array([0.5, 0.5, 0.0]), small_f))
    # B (the small plane) to A: its spike, 0.5 above A. A to B: A's corner (0, 0) to B's
    # corner (0.5, 0.5), or (2, 2) to (1.5, 1.5): sqrt(0.5).
    assert result.summary.hausdorff_ba == pytest.approx(0.5, rel=1e-6)
    assert result.summary.hausdorff_ab == pytest.approx(np.sqrt(0.5), rel=1e-6)
    assert result.summary.max_abs == pytest.approx(0.5, rel=1e-6)
    assert result.summary.mean == pytest.approx(0.5 / 25, rel=1e-6)
    assert "Hausdorff A->B 0.7071, B->A 0.5 mm" in result.summary.text("mm")


def test_no_faces_gives_infinite_distances(path):
    found = closest_points(np.zeros((3, 3)), np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    assert np.isinf(found.distance).all() and (found.faces == -1).all()


@needs_kernels
@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    phases=[Phase.explicit, Phase.reuse, Phase.generate],  # shrinking these takes minutes
)
@given(st.integers(0, 2**32 - 1), st.integers(1, 400), st.integers(1, 600))
def test_compiled_equals_the_numpy_oracle(monkeypatch, seed, n_faces, n_points):
    rng = np.random.default_rng(seed)
    positions = rng.random((max(3, n_faces // 2), 3)) * rng.choice([1.0, 1e-3, 1e3])
    positions[:, 2] *= rng.choice([1.0, 0.0])  # flat meshes too: a grid one cell thick
    faces = rng.integers(0, len(positions), (n_faces, 3))
    scale = np.ptp(positions, axis=0).max()
    points = positions.min(0) + (rng.random((n_points, 3)) * 1.6 - 0.3) * scale
    both = {}
    for name in ("compiled", "numpy"):
        monkeypatch.setenv("ORBITVIEW_KERNELS", name)
        both[name] = closest_points(points, positions, faces)
    ours, oracle = both["compiled"], both["numpy"]
    np.testing.assert_allclose(
        np.abs(ours.distance), np.abs(oracle.distance), rtol=1e-5, atol=1e-6 * scale
    )
    np.testing.assert_allclose(ours.points, oracle.points, atol=1e-5 * scale)
    same = ours.faces == oracle.faces  # elsewhere: faces that tie (the same distance)
    np.testing.assert_array_equal(np.sign(ours.distance[same]), np.sign(oracle.distance[same]))


def test_grid_of_a_flat_mesh_is_one_cell_thick():
    h, dims = distance.grid_shape(np.zeros(3), np.array([1.0, 1.0, 0.0]), 0.01)
    assert dims[2] == 1 and h == pytest.approx(distance.CELL_SIZE * 0.01)


def test_diverging_colors():
    colors = diverging_colors(np.array([-2.0, -1.0, 0.0, 0.5, 1.0, np.nan]), 1.0)
    assert colors[:, 3].tolist() == [255] * 6
    assert colors[0, :3].tolist() == colors[1, :3].tolist() == list(distance.BLUE)
    assert colors[2, :3].tolist() == list(distance.WHITE) == colors[5, :3].tolist()
    assert colors[4, :3].tolist() == list(distance.RED)
    assert colors[3, 0] > colors[3, 2]  # half way to red
