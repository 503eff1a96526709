"""The reduced level of detail drawn while the camera moves: smaller, and looks the same."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from imagecompare import difference_fraction
from orbitview.camera import Camera
from orbitview.loader import TRIANGLES, load
from orbitview.lod import needs_lod, reduce_model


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
    fresh.renderer.reduced_detail = True
    try:
        reduced = fresh.render(camera)
    finally:
        fresh.renderer.reduced_detail = False
    assert difference_fraction(reduced, full) < 0.02
