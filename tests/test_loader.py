"""Loading: trimesh objects and real files -> centred, GPU-ready arrays (no GL here)."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from orbitview.errors import LoadError
from orbitview.io.loader import LINES, POINTS, TRIANGLES, load
from orbitview.mesh.normals import crease_normals
from orbitview.mesh.weld import position_ids, weld


def test_cube_keeps_its_sharp_edges():
    model = load(trimesh.creation.box())
    (cube,) = model.primitives
    assert len(cube.positions) == 24  # 8 corners x 3 faces meeting at each
    assert cube.element_count == 12
    dots = np.abs(cube.normals @ np.array([1.0, 0.0, 0.0]))
    assert set(np.round(dots, 5)) == {0.0, 1.0}  # every normal is a face's normal


def test_sphere_is_smooth_and_keeps_one_vertex_per_position():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    (prim,) = load(sphere).primitives
    assert len(prim.positions) == len(sphere.vertices)
    radial = prim.positions / np.linalg.norm(prim.positions, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", radial, prim.normals).min() > 0.99


def test_crease_angle_controls_splitting():
    box = trimesh.creation.box()
    pid = position_ids(box.vertices)[box.faces.ravel()]
    smooth = crease_normals(box.vertices, box.faces, crease_deg=180.0).per_corner(pid)
    assert len(np.unique(np.round(smooth, 5), axis=0)) == 8  # one normal per corner
    flat = crease_normals(box.vertices, box.faces, crease_deg=0.0).per_corner(pid)
    assert len(np.unique(np.round(flat, 5), axis=0)) == 6


def test_triangle_soup_is_smoothed_across_duplicate_vertices():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    soup = trimesh.Trimesh(
        sphere.vertices[sphere.faces].reshape(-1, 3),
        np.arange(len(sphere.faces) * 3).reshape(-1, 3),
        process=False,
    )
    (prim,) = load(soup).primitives
    assert len(prim.positions) == len(sphere.vertices)


def test_geometry_far_from_origin_is_centred_in_float64():
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    box.apply_translation((1e7, -2e7, 3e7))
    model = load(box)
    np.testing.assert_allclose(model.offset, (1e7, -2e7, 3e7))
    np.testing.assert_allclose(model.bounds, [[-0.5, -1, -1.5], [0.5, 1, 1.5]], atol=1e-6)
    assert model.primitives[0].positions.dtype == np.float32
    np.testing.assert_allclose(
        np.abs(model.primitives[0].positions), [[0.5, 1, 1.5]] * 24, atol=1e-6
    )


def test_scene_graph_transforms_are_applied(data_dir):
    model = load(data_dir / "nested.glb")
    assert len(model.primitives) == 3
    centres = [p.positions.mean(axis=0) for p in model.primitives]
    assert min(np.linalg.norm(a - b) for i, a in enumerate(centres) for b in centres[i + 1 :]) > 0.5


def test_mirroring_transform_keeps_normals_outward():
    box = trimesh.creation.box()
    scene = trimesh.Scene()
    scene.add_geometry(box, transform=np.diag([-1.0, 1.0, 1.0, 1.0]))
    model = load(scene)
    prim = model.primitives[0]
    tri = prim.positions[prim.indices.reshape(-1, 3)]
    geometric = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    outward = np.einsum("ij,ij->i", geometric, tri.mean(axis=1))
    assert (outward > 0).all()


@pytest.mark.parametrize(
    ("name", "check"),
    [
        ("cycloidal.ply", lambda p: p.colors is not None and p.texture is None),
        ("cube_with_vertexcolors.obj", lambda p: p.colors is not None),
        ("Duck.glb", lambda p: p.texture is not None and p.uvs is not None),
        ("fuze.obj", lambda p: p.texture is not None and p.texture.shape == (1024, 1024, 4)),
        ("BoxTextured-embedded.gltf", lambda p: p.texture is not None),
        ("blue_cube.dae", lambda p: p.base_color[2] > p.base_color[0]),
    ],
)
def test_colours_and_textures_are_kept(data_dir, name, check):
    model = load(data_dir / name)
    assert any(check(p) for p in model.primitives)


def test_face_colours_split_vertices():
    box = trimesh.creation.box()
    box.visual.face_colors = np.tile([[255, 0, 0, 255], [0, 0, 255, 255]], (6, 1))
    (prim,) = load(box).primitives
    tri_colors = prim.colors[prim.indices.reshape(-1, 3)]
    assert (tri_colors == tri_colors[:, :1]).all()  # each triangle one colour
    assert {tuple(c) for c in prim.colors[:, :3]} == {(255, 0, 0), (0, 0, 255)}


def test_point_clouds_and_drawings_are_drawable(data_dir):
    assert load(data_dir / "pond.0.ply").primitives[0].mode == POINTS
    assert load(data_dir / "points_bin.ply").count(POINTS) == 5
    wrench = load(data_dir / "wrench.dxf")
    assert wrench.primitives[0].mode == LINES and wrench.count(LINES) > 50


def test_non_finite_vertices_drop_their_faces_with_a_warning():
    box = trimesh.creation.box()
    vertices = box.vertices.copy()
    vertices[0] = np.nan
    model = load((vertices, box.faces))
    assert model.count(TRIANGLES) == 12 - int((box.faces == 0).any(axis=1).sum())
    assert any("non-finite" in w for w in model.warnings)


def test_out_of_range_faces_are_dropped_with_a_warning():
    box = trimesh.creation.box()
    faces = np.vstack([box.faces, [[0, 1, 99]]])
    model = load((box.vertices, faces))
    assert model.count(TRIANGLES) == 12
    assert any("out-of-range" in w for w in model.warnings)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("empty.stl", "contains no geometry"),
        ("malformed.obj", "could not be read as .obj"),
    ],
)
def test_unusable_files_raise_load_error(data_dir, name, message):
    with pytest.raises(LoadError, match=message):
        load(data_dir / name)


def test_all_non_finite_is_an_error():
    with pytest.raises(LoadError, match="NaN or infinite"):
        load((np.full((3, 3), np.inf), [[0, 1, 2]]))


def test_single_point_is_an_error():
    with pytest.raises(LoadError, match="single point"):
        load((np.ones((3, 3)), [[0, 1, 2]]))


def test_flat_plane_loads():
    model = load(([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]))
    assert model.count(TRIANGLES) == 1 and model.radius > 0


def test_common_formats_are_all_really_supported_by_trimesh():
    from orbitview.io.probe import COMMON_FORMATS, supported_formats

    assert set(supported_formats()) >= COMMON_FORMATS


@pytest.mark.parametrize("name", ["teapot.stl", "20mm-xyz-cube.stl"])
def test_binary_stl_fast_path_matches_the_trimesh_path(data_dir, name):
    from orbitview.io.loader import from_trimesh

    fast = load(data_dir / name)
    plain = from_trimesh(trimesh.load(data_dir / name, process=False), name=name)
    np.testing.assert_allclose(fast.bounds, plain.bounds, atol=1e-5)
    (a,), (b,) = fast.primitives, plain.primitives
    assert len(a.positions) == len(b.positions) and a.element_count == b.element_count
    np.testing.assert_allclose(
        np.sort(a.positions, axis=0), np.sort(b.positions, axis=0), atol=1e-5
    )
    np.testing.assert_allclose(np.sort(a.normals, axis=0), np.sort(b.normals, axis=0), atol=1e-5)


def _write_obj(path, vertices, faces, header="# made by a test\no sphere\ns off\n"):
    with open(path, "w") as handle:
        handle.write(header)
        np.savetxt(handle, vertices, fmt="v %.6f %.6f %.6f")
        handle.write("g surface\n")
        np.savetxt(handle, faces + 1, fmt="f %d %d %d")


def test_plain_obj_fast_path_matches_the_trimesh_path(tmp_path):
    from orbitview.io import objfast
    from orbitview.io.loader import from_trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    path = tmp_path / "sphere.obj"
    _write_obj(path, sphere.vertices, sphere.faces)
    vertices, faces, _ = objfast.read_simple(path)
    plain = trimesh.load(path, process=False)
    np.testing.assert_allclose(vertices, plain.vertices, atol=1e-6)
    np.testing.assert_array_equal(faces, plain.faces)
    fast_model, plain_model = load(path), from_trimesh(plain, name="sphere.obj")
    (a,), (b,) = fast_model.primitives, plain_model.primitives
    assert a.element_count == b.element_count and len(a.positions) == len(b.positions)
    np.testing.assert_allclose(a.normals, b.normals, atol=1e-5)


@pytest.mark.parametrize(
    "text",
    [
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n",  # a quad
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1 2 3\n",  # UVs
        "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1 0 0 0\nf 1 2 3\n",  # 6, 3, 9 numbers a line
        "v 0 0 0 1 0 0 1\nv 1 0 0 0 1 0 1\nv 0 1 0 0 0 1 1\nf 1 2 3\n",  # seven a vertex
        "v 0 0 0 1 0 0\nvn 0 0 1 0\nv 1 0 0 1 0\nv 0 1 0 1 0 0\nf 1 2 3\n",  # a 4 and a 5
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n",  # relative indices
        "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",  # materials
        "v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n",  # faces before vertices
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2.5\n",  # an index that is not a whole number
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3e0\n",  # nor written as one
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",  # a normal per face
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2 3\n",  # corners with and without
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/1 2/1/2 3/1/3\n",  # UVs and normals
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//2 3//3\nvn 0 0 1\n",  # normals after faces
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3///3\n",  # three slashes
        "v 0 n 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\n",  # an n of no vn line
    ],
)
def test_other_objs_take_the_trimesh_path(tmp_path, text):
    from orbitview.io import objfast

    path = tmp_path / "odd.obj"
    path.write_text(text)
    assert objfast.read_simple(path) is None


def test_obj_fast_path_reads_per_vertex_normals_files_as_trimesh_does(data_dir, tmp_path):
    """MeshLab's OBJ (the bundled fandisk): vn lines between the v lines and `a//a`
    corners. Read without trimesh, to the same arrays; the file's normals are skipped."""
    from orbitview.io import objfast

    path = data_dir / "fandisk.obj"
    assert b"vn " in path.read_bytes() and b"//" in path.read_bytes()
    vertices, faces, _ = objfast.read_simple(path)
    plain = trimesh.load(path, process=False)
    np.testing.assert_array_equal(vertices, plain.vertices)
    np.testing.assert_array_equal(faces, plain.faces)
    shifted = tmp_path / "comment.obj"  # a slash in a comment is no face's
    shifted.write_bytes(
        b"# from a/b\nv 0 0 0\nvn 0 0 1\nv 1 0 0\nvn 0 0 1\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//3\n"
    )
    vertices, faces, _ = objfast.read_simple(shifted)
    np.testing.assert_array_equal(vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(faces, [[0, 1, 2]])


@pytest.mark.parametrize(
    "text",
    [
        "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n",
        # MeshLab's layout: a normal before each coloured vertex, `a//a` corners
        "vn 0 0 1\nv 0 0 0 0.2 0.4 0.6\nvn 0 0 1\nv 1 0 0 0.5 0.5 0.5\nvn 0 0 1\n"
        "v 0 1 0 1 1 1\nf 1//1 2//2 3//3\n",
        # out of 0..1 (clipped as trimesh does), a Windows line end, an unused vertex
        "# colours\nv 0 0 0 1.5 -0.2 1e-3\nv 1 0 0 0.1234 0.5 0.998\r\nv 0 1 0 0 0 1\n"
        "v 5 5 5 1 1 1\ng part\nf 1 2 3\n",
    ],
)
def test_obj_vertex_colours_take_the_fast_path_and_draw_as_trimesh_does(tmp_path, text):
    from both_paths import assert_drawn_alike
    from orbitview.io import objfast

    path = tmp_path / "coloured.obj"
    path.write_text(text)
    assert objfast.read_simple(path)[2] is not None
    assert assert_drawn_alike(path).colors is not None


@pytest.mark.parametrize("index_bits", [None, 60, 63])
def test_position_ids_group_exactly_equal_positions(index_bits):
    """Same grouping as np.unique, also when few hash bits are left beside the index
    (many runs of one hash holding several positions)."""
    rng = np.random.default_rng(7)
    distinct = rng.normal(size=(700, 3)).astype(np.float32)
    distinct[1] = distinct[0] * [1, 1, -1]  # differs from row 0 in one sign bit only
    distinct[2] = [0.0, 0.0, 0.0]
    positions = distinct[rng.integers(0, len(distinct), 6000)]
    positions[:5] = [-0.0, 0.0, -0.0]  # the same place as row 2
    ids, first = weld(positions, index_bits=index_bits)
    np.testing.assert_array_equal(ids, position_ids(positions, index_bits=index_bits))
    _, expected = np.unique(positions + np.float32(0.0), axis=0, return_inverse=True)
    assert ids.min() == 0 and ids.max() == expected.max()  # dense
    assert (
        len(set(zip(ids.tolist(), expected.ravel().tolist(), strict=False))) == expected.max() + 1
    )
    _, lowest = np.unique(ids, return_index=True)
    np.testing.assert_array_equal(first, lowest)  # each id's first vertex
    if index_bits is None:  # no hash collisions here: numbered in order of first use
        _, first_use = np.unique(ids, return_index=True)
        assert (np.diff(first_use) > 0).all()


def test_obj_fast_path_leaves_unparsable_numbers_to_trimesh(tmp_path):
    path = tmp_path / "stray_sign.obj"
    path.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 +")
    from orbitview.io import objfast

    assert objfast.read_simple(path) is None


def test_an_unused_infinite_vertex_leaves_a_huge_part_its_normals():
    box = trimesh.creation.box()
    box.apply_scale(1e30)  # cross products of its edges overflow float32 unless rescaled
    vertices = np.vstack([box.vertices, [[np.inf, 0.0, 0.0]]])
    (prim,) = load((vertices, box.faces)).primitives
    assert set(np.round(np.abs(prim.normals).max(axis=1), 5)) == {1.0}
    assert len(prim.positions) == 24  # still a cube with sharp edges


def test_obj_fast_path_skips_a_bare_object_line_without_eating_the_next(tmp_path):
    from orbitview.io import objfast

    path = tmp_path / "bare_o.obj"
    path.write_bytes(b"# comment\no\nv 0 0 0\ng\nv 1 0 0\ns 1\nv 0 1 0\nf 1 2 3\n")
    vertices, faces, _ = objfast.read_simple(path)
    np.testing.assert_array_equal(vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(faces, [[0, 1, 2]])


def test_obj_fast_path_holds_the_text_at_most_twice(tmp_path):
    """A big OBJ's text is bigger than its arrays: it is edited in one buffer, and only
    copied once for the number parser (the regex pass over a copy held it three times)."""
    import tracemalloc

    from orbitview.io import objfast

    sphere = trimesh.creation.icosphere(subdivisions=6)  # 40,962 vertices, 81,920 faces
    path = tmp_path / "sphere.obj"
    _write_obj(path, sphere.vertices, sphere.faces, header="# made by a test\no sphere\n")
    tracemalloc.start()
    try:
        vertices, faces, _ = objfast.read_simple(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(vertices) == len(sphere.vertices) and len(faces) == len(sphere.faces)
    size = path.stat().st_size
    assert peak <= 2.2 * size, peak / size


def test_messages_escape_control_characters_a_parser_quotes():
    from orbitview.io.files import first_line

    assert (
        first_line(ValueError("bad group code b'\x1b[2J\x07x'\nmore"))
        == "bad group code b'\\x1b[2J\\x07x'"
    )


def test_counted_messages():
    from orbitview.errors import counted

    assert [counted(1, "view"), counted(2, "view"), counted(0, "mesh"), counted(1200, "file")] == [
        "1 view",
        "2 views",
        "0 meshes",
        "1,200 files",
    ]


def test_the_supported_list_names_extensions_only():
    from orbitview.io.files import supported_formats

    assert "stl" in supported_formats() and "stl_ascii" not in supported_formats()


@pytest.mark.parametrize(
    ("source", "name", "message"),
    [
        (
            "Duck.glb",
            "duck.stl",
            "duck.stl: is really a binary glTF file, not .stl (rename it to .glb)",
        ),
        ("bunny.ply", "bunny.off", "is really a PLY file, not .off (rename it to .ply)"),
        ("teapot.stl", "teapot.ply", "is really a binary STL file, not .ply (rename it to .stl)"),
        ("pyramids.3mf", "p.stl", "is really a zip archive, not .stl (rename it to .zip or .3mf)"),
        ("fuze uv.jpg", "fuze.obj", "is really a JPEG image, not .obj (that is not a mesh"),
        (
            "Duck.glb",
            "duck",
            "duck: no file extension, but its first bytes say it is a binary "
            "glTF file (rename it to .glb)",
        ),
        ("teapot.stl", "teapot", "its first bytes say it is a binary STL file (rename it to .stl)"),
    ],
)
def test_a_file_of_another_format_is_named_for_what_it_is(
    data_dir, tmp_path, source, name, message
):
    path = tmp_path / name
    path.write_bytes((data_dir / source).read_bytes())
    with pytest.raises(LoadError) as caught:
        load(path)
    assert message in str(caught.value)


def test_a_valid_binary_stl_whose_header_starts_like_another_format_still_loads(tmp_path):
    box = trimesh.creation.box()
    data = bytearray(box.export(file_type="stl"))
    data[:4] = b"glTF"  # the 80-byte header is free text
    path = tmp_path / "box.stl"
    path.write_bytes(bytes(data))
    assert len(load(path).primitives[0].indices) == 36


def _cut(data_dir, tmp_path, name: str, fraction: float):
    data = (data_dir / name).read_bytes()
    path = tmp_path / name
    path.write_bytes(data[: int(len(data) * fraction)])
    return path


def test_a_truncated_ascii_stl_is_called_truncated(data_dir, tmp_path):
    with pytest.raises(LoadError, match="truncated ASCII STL: it does not end with 'endsolid'"):
        load(_cut(data_dir, tmp_path, "HalfDonut.stl", 0.5))


@pytest.mark.parametrize(
    ("name", "says"),
    [
        ("bunny.ply", "header says 8,171 vertices and 16,301 faces, a line each, but only"),
        ("ballA.off", "header says 1,900 vertices and 3,796 faces, at least 20,884 numbers, but"),
    ],
)
def test_a_truncated_text_ply_or_off_warns_or_says_why_it_is_empty(data_dir, tmp_path, name, says):
    assert not load(data_dir / name).warnings  # the whole file: no warning
    model = load(_cut(data_dir, tmp_path, name, 0.9))  # most of it: read, with a warning
    assert any(says in w and "looks truncated" in w for w in model.warnings)
    if name == "bunny.ply":  # half of it: trimesh reads nothing, and the error says why
        with pytest.raises(LoadError, match=f"contains no geometry.*{says}"):
            load(_cut(data_dir, tmp_path, name, 0.5))


@pytest.mark.parametrize(
    ("source", "message"),
    [
        (42, "cannot draw an object of type int"),
        (
            (np.eye(3), [[0, 1, 5]]),
            "contains no geometry to draw (1 face with out-of-range vertex indices skipped)",
        ),
        ((np.eye(3)[:, :2], [[0, 1, 2]]), "vertices have shape (3, 2), not (N, 3)"),
        ((np.eye(3), [[0.5, 1, 2]]), "faces are float64 of shape (1, 3), not (M, 3) whole numbers"),
        (([[0, 0, "x"]], [[0, 0, 0]]), "could not convert string to float"),
    ],
)
def test_bad_python_sources_say_what_is_wrong(source, message):
    with pytest.raises(LoadError) as caught:
        load(source)
    assert message in str(caught.value)


def test_whole_number_float_faces_and_quads_load():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    assert len(load((square, np.array([[0.0, 1.0, 2.0]]))).primitives[0].indices) == 3
    assert len(load((square, [[0, 1, 2, 3]])).primitives[0].indices) == 6


def test_an_off_file_with_cr_line_ends_does_not_look_truncated(tmp_path):
    box = trimesh.creation.box()
    vertices = [" ".join(f"{c:g}" for c in v) for v in box.vertices]
    faces = ["3 " + " ".join(str(i) for i in f) for f in box.faces]
    text = "\r".join(["OFF", f"{len(vertices)} {len(faces)} 0", *vertices, *faces]) + "\r"
    path = tmp_path / "box.off"
    path.write_text(text, newline="")
    model = load(path)
    assert model.warnings == [] and len(model.primitives[0].indices) == 36


def test_an_unrelated_note_does_not_replace_the_error_hint(tmp_path):
    import struct

    nan = struct.pack("<12f", *([float("nan")] * 12))
    data = b"\0" * 80 + struct.pack("<I", 2) + (nan + b"\0\0") * 2 + b"x" * 10  # stray bytes
    path = tmp_path / "nan.stl"
    path.write_bytes(data)
    with pytest.raises(LoadError) as caught:
        load(path)
    assert "all vertices are NaN or infinite (the file is corrupt)" in str(caught.value)


HUGE_PAGES_AFTER_LOAD = """
import numpy as np, trimesh
from orbitview.io.loader import load
load(trimesh.creation.box())
core = getattr(np, "_core", None) or np.core
print(core.multiarray._set_madvise_hugepage(True))  # returns the setting it replaces
"""


GIVE_BACK = """
import sys, numpy as np
from orbitview.mesh.pages import give_back_free_memory
def rss():
    return int(open("/proc/self/statm").read().split()[1]) * 4096 / 2**20
blocks = [np.ones(8000) for _ in range(4000)]  # 64 kB each: the C heap, not mmap
pin = np.ones(8000)  # keeps the heap's top in use: free() alone cannot shrink it
del blocks
before = rss()
assert give_back_free_memory()
print(before - rss())
"""


@pytest.mark.skipif(
    not sys.platform.startswith("linux") or platform.libc_ver()[0] != "glibc",
    reason="malloc_trim is glibc's",
)
def test_freed_heap_memory_is_given_back_before_a_picture_is_drawn():
    """After a big load the heap keeps freed arrays' pages; a screenshot returns them."""
    result = subprocess.run(
        [sys.executable, "-c", GIVE_BACK], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert float(result.stdout) > 150, result.stdout  # of the 250 MiB freed


@pytest.mark.parametrize(("user_setting", "expected"), [(None, "False"), ("1", "True")])
def test_loading_turns_numpys_huge_pages_off_unless_the_user_chose(user_setting, expected):
    """Huge pages cost ~10 s per fresh GiB on lazily backed VMs (orbitview.mesh.pages)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    if user_setting is not None:
        env["NUMPY_MADVISE_HUGEPAGE"] = user_setting
    run = subprocess.run(
        [sys.executable, "-c", HUGE_PAGES_AFTER_LOAD], env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == expected


@pytest.mark.parametrize("soup", [False, True])
def test_a_noisy_scans_gpu_vertices_carry_each_corners_crease_normal(soup, tmp_path):
    """Nearly every vertex of a noisy scan is bent: every corner is in a smoothing group,
    and each group becomes one GPU vertex (`surface._group_vertices`); as an indexed mesh
    and as the triangle soup of a binary STL."""
    from test_normals import noisy_patch

    vertices, faces = noisy_patch(300, seed=2)
    source = (vertices, faces)
    if soup:
        source = tmp_path / "scan.stl"
        trimesh.Trimesh(vertices, faces, process=False).export(source)
    model = load(source)
    (prim,) = model.primitives
    drawn = prim.indices.astype(np.int64)
    assert len(drawn) == faces.size
    corners = vertices[faces].reshape(-1, 3)
    np.testing.assert_allclose(prim.positions[drawn] + model.offset, corners, atol=1e-6)
    f32 = np.asarray(vertices, np.float32)
    expected = crease_normals(f32, faces).per_corner(position_ids(f32)[faces.ravel()])
    np.testing.assert_allclose(prim.normals[drawn], expected, atol=1e-4)  # centred: 1e-5 off
    assert len(prim.positions) < 0.7 * len(corners)  # corners of one group share a vertex


@pytest.mark.parametrize("ext", ["ply", "obj"])
def test_a_fast_path_lets_its_float64_vertices_go_before_the_normals(tmp_path, monkeypatch, ext):
    """The normals are the peak of a load: the float64 vertices a fast reader returned
    must be freed by then (their centred float32 copy is what the surface uses)."""
    import weakref

    from orbitview.io import loader, objfast, plyfast

    sphere = trimesh.creation.icosphere(subdivisions=3)
    path = tmp_path / f"sphere.{ext}"
    if ext == "ply":
        sphere.export(path, encoding="binary")
    else:
        lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in sphere.vertices.tolist()]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in sphere.faces.tolist()]
        path.write_text("\n".join(lines) + "\n")
    reader = {"ply": plyfast, "obj": objfast}[ext]
    read, read_vertices = reader.read_simple, []

    def reading(source):
        got = read(source)
        read_vertices.append(weakref.ref(got.vertices if ext == "ply" else got[0]))
        return got

    surface, freed_before_surface = loader.surface, []

    def watched_surface(*args, **kwargs):
        freed_before_surface.append(read_vertices[0]() is None)
        return surface(*args, **kwargs)

    monkeypatch.setattr(reader, "read_simple", reading)
    monkeypatch.setattr(loader, "surface", watched_surface)
    load(path)
    assert freed_before_surface == [True]
