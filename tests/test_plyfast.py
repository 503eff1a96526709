"""The PLY fast path against trimesh: colours per vertex or face, point clouds, and the
files it must leave to trimesh. Every file here is drawn as both paths draw it: `load`
(the fast path where it applies) and `from_trimesh(read_file(...))` (trimesh always)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from both_paths import assert_drawn_alike
from orbitview.io import plyfast
from orbitview.io.loader import load

_PLY_TYPES = {"f4": "float", "f8": "double", "u1": "uchar", "i4": "int", "u4": "uint"}


def write_ply(
    path, vertex, faces=None, face_props=(), form="binary", face_element=True, count="uchar"
):
    """A PLY of vertex properties {name: (numpy type, values)}, triangles and face
    properties {name: (numpy type, values)} after the index list, binary or ASCII."""
    header = ["ply", f"format {'ascii' if form == 'ascii' else 'binary_little_endian'} 1.0"]
    n = len(next(iter(vertex.values()))[1])
    header.append(f"element vertex {n}")
    header += [f"property {_PLY_TYPES[t]} {name}" for name, (t, _) in vertex.items()]
    faces = np.zeros((0, 3), int) if faces is None else np.asarray(faces)
    face_props = dict(face_props)
    if face_element:
        header += [f"element face {len(faces)}", f"property list {count} int vertex_indices"]
        header += [f"property {_PLY_TYPES[t]} {name}" for name, (t, _) in face_props.items()]
    header.append("end_header")
    vertex_record = np.zeros(n, [(name, "<" + t) for name, (t, _) in vertex.items()])
    for name, (_, values) in vertex.items():
        vertex_record[name] = values
    face_fields = [("n", {"uchar": "u1", "int": "<i4"}[count]), ("i", "<i4", 3)]
    face_record = np.zeros(
        len(faces), face_fields + [(k, "<" + t) for k, (t, _) in face_props.items()]
    )
    face_record["n"], face_record["i"] = 3, faces
    for name, (_, values) in face_props.items():
        face_record[name] = values
    head = ("\n".join(header) + "\n").encode()
    if form == "ascii":
        lines = [" ".join(_text(v) for v in row) for row in vertex_record.tolist()]
        for row in face_record.tolist():
            lines.append(" ".join(["3", *(str(i) for i in row[1]), *(str(v) for v in row[2:])]))
        path.write_bytes(head + ("\n".join(lines) + "\n").encode())
    else:
        path.write_bytes(head + vertex_record.tobytes() + face_record.tobytes())
    return path


def _text(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


_BOX = trimesh.creation.box()
_RNG = np.random.default_rng(7)
_V = len(_BOX.vertices)
_F = len(_BOX.faces)


def _xyz(points=_BOX.vertices, kind="f4"):
    return {name: (kind, points[:, axis]) for axis, name in enumerate("xyz")}


def _bytes(n):
    return _RNG.integers(0, 256, n)


def _channels(names, n):
    return {name: ("u1", _bytes(n)) for name in names}


_CLOUD = _RNG.normal(size=(50, 3))
_CLOUD_NORMALS = {name: ("f4", _RNG.normal(size=50)) for name in ("nx", "ny", "nz")}

#: (what the file has, vertex properties, faces, face properties, face element written)
FAST_CASES = [
    ("vertex rgb", {**_xyz(), **_channels(["red", "green", "blue"], _V)}, _BOX.faces, {}, True),
    (
        "vertex rgba, other scalars",
        {
            **_xyz(),
            "quality": ("f4", np.arange(_V)),
            **_channels(["red", "green", "blue", "alpha"], _V),
        },
        _BOX.faces,
        {},
        True,
    ),
    ("face rgb", _xyz(), _BOX.faces, _channels(["red", "green", "blue"], _F), True),
    ("face abgr order", _xyz(), _BOX.faces, _channels(["alpha", "blue", "green", "red"], _F), True),
    (
        "vertex and face colours (trimesh keeps the vertex ones)",
        {**_xyz(), **_channels(["red", "green", "blue"], _V)},
        _BOX.faces,
        _channels(["red", "green", "blue", "alpha"], _F),
        True,
    ),
    (
        "an unused vertex",
        {
            **_xyz(np.vstack([_BOX.vertices, [9, 9, 9]])),
            **_channels(["red", "green", "blue"], _V + 1),
        },
        _BOX.faces,
        {},
        True,
    ),
    (
        "a mesh with diffuse colours (trimesh, and so orbitview, shows none)",
        {**_xyz(), **_channels(["diffuse_red", "diffuse_green", "diffuse_blue"], _V)},
        _BOX.faces,
        {},
        True,
    ),
    (
        "points, no face element",
        {**_xyz(_CLOUD), **_channels(["red", "green", "blue"], 50)},
        None,
        {},
        False,
    ),
    ("points, 0 faces, normals", {**_xyz(_CLOUD), **_CLOUD_NORMALS}, None, {}, True),
    (
        "points, diffuse colours and a size (MeshLab)",
        {
            **_xyz(_CLOUD, "f8"),
            **_CLOUD_NORMALS,
            **_channels(["diffuse_red", "diffuse_green", "diffuse_blue"], 50),
            "psz": ("f4", np.ones(50)),
        },
        None,
        {},
        True,
    ),
    (
        "points, a NaN and a zero normal",
        {
            "x": ("f4", [0.0, np.nan, 1.0, 2.0]),
            "y": ("f4", [0.0, 1.0, 1.0, 3.0]),
            "z": ("f4", [0.0, 0.0, 2.0, 1.0]),
            "nx": ("f4", [0.0, 1.0, 2.0, 0.0]),
            "ny": ("f4", [0.0, 0.0, 0.0, 0.0]),
            "nz": ("f4", [0.0, 0.0, 0.0, 5.0]),
            **_channels(["red", "green", "blue", "alpha"], 4),
        },
        None,
        {},
        False,
    ),
]


@pytest.mark.parametrize("form", ["binary", "ascii"])
@pytest.mark.parametrize("case", FAST_CASES, ids=[case[0] for case in FAST_CASES])
def test_coloured_meshes_and_point_clouds_take_the_fast_path_and_draw_as_trimesh_does(
    tmp_path, case, form
):
    _, vertex, faces, face_props, face_element = case
    path = write_ply(tmp_path / "case.ply", vertex, faces, face_props, form, face_element)
    assert plyfast.read_simple(path) is not None
    drawn = assert_drawn_alike(path)
    coloured = "red" in vertex or face_props or ("diffuse_red" in vertex and faces is None)
    assert (drawn.colors is not None) == bool(coloured)


#: (what the file has, vertex properties, face properties): trimesh reads these its way.
TRIMESH_CASES = [
    (
        "float colours",
        {**_xyz(), **{n: ("f4", np.full(_V, 0.5)) for n in ("red", "green", "blue")}},
        {},
    ),
    ("red, green, alpha: no blue", {**_xyz(), **_channels(["red", "green", "alpha"], _V)}, {}),
    ("an alpha alone", {**_xyz(), **_channels(["alpha"], _V)}, {}),
    ("texture coordinates", {**_xyz(), "s": ("f4", np.zeros(_V)), "t": ("f4", np.zeros(_V))}, {}),
    ("a face flag", _xyz(), {"flags": ("u1", np.zeros(_F))}),
    ("a float face colour", _xyz(), {n: ("f4", np.ones(_F)) for n in ("red", "green", "blue")}),
    ("face red and green only", _xyz(), _channels(["red", "green"], _F)),
]


@pytest.mark.parametrize("form", ["binary", "ascii"])
@pytest.mark.parametrize("case", TRIMESH_CASES, ids=[case[0] for case in TRIMESH_CASES])
def test_other_colours_and_properties_are_left_to_trimesh(tmp_path, case, form):
    _, vertex, face_props = case
    path = write_ply(tmp_path / "case.ply", vertex, _BOX.faces, face_props, form)
    assert plyfast.read_simple(path) is None
    assert len(load(path).primitives) == 1


@pytest.mark.parametrize(
    "kind, first_line",
    [
        ("f4", b"0 0 0 300 0 0"),  # a colour past 255
        ("f4", b"0 0 0 1.5 0 0"),  # a colour that is not a whole number
        ("i4", b"0 0.5 0 1 2 3"),  # an integer coordinate that is not a whole number
        ("i4", b"0 nan 0 1 2 3"),
        ("f4", b"1e39 0 0 1 2 3"),  # past a float32's range: the cast would overflow
    ],
)
def test_an_ascii_value_its_type_cannot_hold_is_left_to_trimesh(tmp_path, kind, first_line):
    """trimesh's cast would wrap, round or overflow such a value; the fast path does not
    guess (nor print numpy's warning)."""
    vertex = {**_xyz(_BOX.vertices.round(), kind), **_channels(["red", "green", "blue"], _V)}
    path = write_ply(tmp_path / "c.ply", vertex, _BOX.faces, form="ascii")
    head, body = path.read_bytes().split(b"end_header\n")
    lines = body.split(b"\n")
    assert plyfast.read_simple(path) is not None  # the file as written takes the fast path
    path.write_bytes(head + b"end_header\n" + b"\n".join([first_line, *lines[1:]]))
    assert plyfast.read_simple(path) is None


@pytest.mark.parametrize("name", ["cycloidal.ply", "points_bin.ply", "pond.0.ply", "bunny.ply"])
def test_the_real_plys_take_the_fast_path_and_draw_as_trimesh_does(data_dir, name):
    """MeshLab's coloured mesh (colours per vertex and per face), its point clouds (one
    with diffuse colours and normals) and the Stanford bunny (ASCII)."""
    path = data_dir / name
    assert plyfast.read_simple(path) is not None
    assert_drawn_alike(path)


# --- plain triangles ------------------------------------------------------------------
@pytest.mark.parametrize("extra", [(), ("confidence", "intensity")])
@pytest.mark.parametrize("count", ["uchar", "int"])
def test_plain_binary_triangles_take_the_fast_path_and_draw_as_trimesh_does(tmp_path, extra, count):
    sphere = trimesh.creation.icosphere(subdivisions=3)
    scalars = {name: ("f4", _RNG.normal(size=len(sphere.vertices))) for name in extra}
    path = write_ply(
        tmp_path / "scan.ply", {**_xyz(sphere.vertices), **scalars}, sphere.faces, count=count
    )
    assert plyfast.read_simple(path) is not None
    assert_drawn_alike(path)


def test_binary_ply_with_polygons_goes_through_trimesh(data_dir):
    assert plyfast.read_simple(data_dir / "cube_quads.ply") is None


def test_the_bunny_reads_the_arrays_trimesh_reads(data_dir):
    """The Stanford bunny: ASCII, with confidence and intensity beside x, y, z."""
    path = data_dir / "bunny.ply"
    assert b"format ascii" in path.read_bytes()[:100]
    contents = plyfast.read_simple(path)
    plain = trimesh.load(path, process=False)
    np.testing.assert_array_equal(contents.vertices, plain.vertices)
    np.testing.assert_array_equal(contents.faces, plain.faces)


_ASCII_HEADER = (
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
)


@pytest.mark.parametrize(
    "body",
    [
        "0 0 0\n1 0 0\n0 1 0\n4 0 1 2 0\n",  # a quad
        "0 0 0\n1 0 0\n\n0 1 0\n3 0 1 2\n",  # a blank line: trimesh counts it as a row
        "0 0 0\n1 0 0\n0 1\n0 3 0 1 2\n",  # a number on the wrong line
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n",  # an index that is not a whole number
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",  # out of range
        "0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n",  # not a number
        "0 0 0 1 0 0\n \n0 1 0\n3 0 1 2\n",  # two vertices on a line, then a blank one
        "0 0 0\r1 0 0\n0 1 0\n3 0 1 2\n",  # a lone \r: Python's splitlines breaks there
        "0 0 0\n1 0\x0c 0\n0 1 0\n3 0 1 2\n",  # a form feed: so does it here
    ],
)
def test_other_ascii_plys_take_the_trimesh_path(tmp_path, body):
    path = tmp_path / "odd.ply"
    path.write_text(_ASCII_HEADER + body)
    assert plyfast.read_simple(path) is None
    plain = tmp_path / "plain.ply"
    plain.write_text(_ASCII_HEADER + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    contents = plyfast.read_simple(plain)
    np.testing.assert_array_equal(contents.vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(contents.faces, [[0, 1, 2]])


def test_an_ascii_ply_with_windows_line_ends_takes_the_fast_path(tmp_path):
    path = tmp_path / "crlf.ply"
    path.write_bytes(
        (_ASCII_HEADER + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").replace("\n", "\r\n").encode()
    )
    assert plyfast.read_simple(path) is not None
    assert_drawn_alike(path)
