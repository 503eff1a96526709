"""Closed solids (closed.py) and the back-face culling they allow: found exactly, and
culling them changes no visible pixel, whatever the view, while culling an open mesh would."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from pyglm import glm

from orbitview.camera.camera import ORTHOGRAPHIC, Camera
from orbitview.gl.frame import Frame
from orbitview.io.loader import load
from orbitview.mesh.closed import (
    INWARD,
    NOT_SOLID,
    OUTWARD,
    find_solids,
    primitive_orientation,
    solid_orientation,
)
from orbitview.mesh.weld import position_ids


@pytest.fixture(autouse=True)
def both_kernel_paths(kernel_path):
    """Every test here on numpy's path and on the compiled kernels' (conftest.py)."""
    return kernel_path


def orientation(vertices, faces) -> int:
    vertices = np.asarray(vertices, dtype=np.float32)
    return primitive_orientation(vertices, np.asarray(faces, dtype=np.uint32).ravel())


def cube(offset=(0.0, 0.0, 0.0)):
    box = trimesh.creation.box()
    return box.vertices + offset, box.faces


def test_a_cube_is_an_outward_solid_and_flipped_an_inward_one():
    vertices, faces = cube()
    assert orientation(vertices, faces) == OUTWARD
    assert orientation(vertices, faces[:, ::-1]) == INWARD


@pytest.mark.parametrize("damage", ["hole", "one face flipped", "face twice"])
def test_a_damaged_cube_is_not_solid(damage):
    vertices, faces = cube()
    faces = {
        "hole": faces[1:],
        "one face flipped": np.vstack([faces[:1, ::-1], faces[1:]]),
        "face twice": np.vstack([faces, faces[:1]]),
    }[damage]
    assert orientation(vertices, faces) == NOT_SOLID


def test_every_piece_must_face_the_same_way():
    (a, fa), (b, fb) = cube(), cube((5.0, 0.0, 0.0))
    vertices = np.vstack([a, b])
    assert orientation(vertices, np.vstack([fa, fb + len(a)])) == OUTWARD
    # One shell wound inwards: culling would show its inside, so it is not a solid.
    assert orientation(vertices, np.vstack([fa, fb[:, ::-1] + len(a)])) == NOT_SOLID


def test_shells_touching_at_a_corner_are_two_pieces():
    """An inside-out cube touching an outward one at a corner: one piece by vertices, with
    a positive volume, but two by edges, facing opposite ways."""
    big, faces = cube()
    big = big + 0.5  # (0, 0, 0) to (1, 1, 1)
    small = cube()[0] * 0.5 + 1.25  # (1, 1, 1) to (1.5, 1.5, 1.5)
    vertices = np.vstack([big, small])
    assert orientation(vertices, np.vstack([faces, faces + len(big)])) == OUTWARD
    assert orientation(vertices, np.vstack([faces, faces[:, ::-1] + len(big)])) == NOT_SOLID


def test_a_primitive_without_whole_triangles_is_not_solid():
    vertices, faces = cube()
    positions = np.asarray(vertices, dtype=np.float32)
    assert primitive_orientation(positions, faces.astype(np.uint32).ravel()[:-1]) == NOT_SOLID
    assert primitive_orientation(positions[:7], None) == NOT_SOLID
    assert primitive_orientation(positions[:0], None) == NOT_SOLID


def test_a_small_solid_far_from_the_others_keeps_its_orientation():
    """Volumes about the primitive's centre in float64: a 1-unit cube 10,000 units away
    from another sums to the right sign (in float32 its terms would cancel to noise)."""
    (a, fa), (b, fb) = cube(), cube((1e4, 1e4, 1e4))
    vertices = np.vstack([a, b])
    assert orientation(vertices, np.vstack([fa, fb + len(a)])) == OUTWARD
    assert orientation(vertices, np.vstack([fa, fb + len(a)])[:, ::-1]) == INWARD


def test_a_two_sided_sheet_is_closed_but_flat_so_not_solid():
    vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    faces = [[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]]
    assert orientation(vertices, faces) == NOT_SOLID


def test_degenerate_triangles_are_left_out():
    vertices, faces = cube()
    sliver = np.array([[0, 0, 1], [2, 3, 3]])  # zero-area, they draw nothing
    assert orientation(vertices, np.vstack([faces, sliver])) == OUTWARD


def test_a_soup_is_welded_by_position_first():
    vertices, faces = cube()
    soup = vertices[faces].reshape(-1, 3).astype(np.float32)
    assert solid_orientation(position_ids(soup), soup, None) == OUTWARD
    assert orientation(soup, np.arange(len(soup))) == OUTWARD


@pytest.mark.parametrize(
    "name",
    [
        "fandisk.obj",
        "ballA.off",
        "Duck.glb",
        "fuze.obj",
        "20mm-xyz-cube.stl",
        "bunny.ply",
        "cycloidal.ply",
        "monkey.glb",
        "HalfDonut.stl",
        "cube_quads.ply",
    ],
)
def test_solids_are_what_trimesh_calls_watertight_consistent_volumes(data_dir, name):
    """The loaded primitives (crease- and seam-split vertices) agree with trimesh on the
    plain mesh welded by position: watertight, consistently wound, positive volume."""
    mesh = trimesh.load(data_dir / name, force="mesh", process=False)
    welded = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    welded.merge_vertices(merge_tex=True, merge_norm=True)
    pieces = welded.split(only_watertight=False)
    expected = (
        welded.is_watertight
        and welded.is_winding_consistent
        and all(piece.volume > 0 for piece in pieces)
    )
    model = load(data_dir / name)
    find_solids(model)
    found = {p.solid for p in model.primitives if p.mode == "triangles"}
    assert found == ({OUTWARD} if expected else {NOT_SOLID})


def test_removing_any_face_of_a_sphere_opens_it():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    rng = np.random.default_rng(7)
    assert orientation(sphere.vertices, sphere.faces) == OUTWARD
    for _ in range(5):
        keep = np.ones(len(sphere.faces), dtype=bool)
        keep[rng.integers(len(sphere.faces))] = False
        assert orientation(sphere.vertices, sphere.faces[keep]) == NOT_SOLID


# --- rendering ------------------------------------------------------------------------
SIZE = (320, 240)


def pictures(fresh, model, cameras, solid):
    """Each camera's picture with every surface of `model` marked `solid`."""
    for primitive in model.primitives:
        primitive.solid = solid
    fresh.resize(SIZE)
    fresh.renderer.set_model(model)
    frames = [Frame(camera, fresh.style) for camera in cameras]
    return [fresh.target.draw(fresh.renderer, frame) or fresh.target.read() for frame in frames]


def cameras_around(model, inside: bool = False):
    base = Camera().fit(model.bounds, aspect=SIZE[0] / SIZE[1])
    turns = [
        glm.angleAxis(angle, glm.normalize(glm.vec3(0.3, 1.0, 0.2)))
        for angle in (0.0, 1.3, 2.9, 4.4)
    ]
    cameras = [replace(base, orientation=turn) for turn in turns]
    cameras.append(replace(base, projection=ORTHOGRAPHIC, orientation=turns[1]))
    if inside:  # zoomed so far in that the near plane cuts the model open
        cameras += [replace(camera, distance=base.distance * 0.05) for camera in cameras[:2]]
    return cameras


def assert_same_pictures(first, second):
    """Equal but for rounding, and for at most 0.05% of the pixels (38 here; about 5 do):
    where a silhouette edge crosses a sample, the back face beside it can win the tie with
    the front face. Culling the open bunny wrongly changes 1,000 (the test below)."""
    for view, (a, b) in enumerate(zip(first, second, strict=False)):
        differ = int((np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 1).sum())
        assert differ <= 0.0005 * a.shape[0] * a.shape[1], f"view {view}: {differ} differ"


def assert_culling_changes_nothing(fresh, model, expected: int) -> None:
    """`model` is found to be an `expected` solid, and culled it looks as drawn in full,
    from outside and from inside (the near plane cutting it open)."""
    find_solids(model)
    assert model.primitives[0].solid == expected
    cameras = cameras_around(model, inside=True)
    assert_same_pictures(
        pictures(fresh, model, cameras, expected), pictures(fresh, model, cameras, NOT_SOLID)
    )


@pytest.mark.parametrize("name", ["fandisk.obj", "ballA.off", "Duck.glb"])
def test_culling_a_closed_solid_changes_no_pixel(fresh, data_dir, name):
    assert_culling_changes_nothing(fresh, load(data_dir / name), OUTWARD)


def test_culling_an_inward_solid_changes_no_pixel(fresh, data_dir):
    mesh = trimesh.load(data_dir / "fandisk.obj", process=False)
    mesh.faces = mesh.faces[:, ::-1]
    assert_culling_changes_nothing(fresh, load(mesh), INWARD)


def test_nothing_is_culled_under_the_wireframe_overlay(fresh, data_dir):
    """Back faces hide some samples of the lines near silhouettes: they stay drawn."""
    model = load(data_dir / "fandisk.obj")
    fresh.style = replace(fresh.style, wireframe=True)
    cameras = cameras_around(model)[:2]
    for a, b in zip(
        pictures(fresh, model, cameras, OUTWARD),
        pictures(fresh, model, cameras, NOT_SOLID),
        strict=False,
    ):
        assert np.array_equal(a, b)


def test_the_solid_mark_drives_culling(fresh, data_dir):
    """The open bunny wrongly marked solid loses the back faces seen through its holes:
    so the tests above compare culled pictures with unculled ones."""
    model = load(data_dir / "bunny.ply")
    from_below = [
        replace(
            Camera().fit(model.bounds, aspect=SIZE[0] / SIZE[1]),
            orientation=glm.angleAxis(-1.4, glm.vec3(1.0, 0.0, 0.0)),
        )
    ]
    (culled,), (plain,) = (
        pictures(fresh, model, from_below, mark) for mark in (OUTWARD, NOT_SOLID)
    )
    assert (np.abs(culled.astype(int) - plain.astype(int)).max(axis=2) > 24).sum() > 50


def test_offscreen_renderer_finds_solids_from_the_second_view_on(fresh, data_dir):
    model = fresh.set_model(data_dir / "fandisk.obj")
    fresh.render()
    assert model.primitives[0].solid is None  # one picture: not worth the check
    fresh.render()
    assert model.primitives[0].solid == OUTWARD


def test_offscreen_renderer_looks_again_at_a_model_set_again(fresh, data_dir):
    """A model edited in place (here: opened) and set again is checked again."""
    model = fresh.set_model(data_dir / "fandisk.obj")
    fresh.render()
    fresh.render()
    assert model.primitives[0].solid == OUTWARD
    model.primitives[0].indices = model.primitives[0].indices[3:]
    fresh.set_model(model)
    fresh.render()
    assert model.primitives[0].solid is None
    fresh.render()
    assert model.primitives[0].solid == NOT_SOLID


def test_a_reduced_copy_is_looked_at_on_its_own():
    from orbitview.mesh.lod import reduce_model

    model = load(trimesh.creation.icosphere(subdivisions=6))  # 81,920 triangles
    find_solids(model)
    assert model.primitives[0].solid == OUTWARD
    reduced = reduce_model(model, target=2000)
    assert reduced.primitives[0].element_count < 10_000
    assert reduced.primitives[0].solid is None  # not the full mesh's answer


def test_viewer_finds_solids_of_the_model_it_shows(egl_viewer, data_dir):
    viewer = egl_viewer(files=(data_dir / "fandisk.obj",))
    assert viewer.model.primitives[0].solid == OUTWARD
