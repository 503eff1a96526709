"""Fuzzing the loader: random bytes and mutated real files, in-process.

Whatever the bytes, `load` either returns a drawable `Model` or raises `LoadError` with
one line naming the file; no other exception escapes, and no call takes long (a hang
guard, not a speed test).
"""

from __future__ import annotations

import os
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orbitview.errors import LoadError
from orbitview.io.loader import load

DATA = Path(__file__).parent / "data"
EXTENSIONS = ["stl", "obj", "ply", "off", "glb", "gltf", "3mf", "dae", "zip", "dxf"]
#: Real files small enough to mutate many times within the time budget (the PLYs: each
#: kind the fast path reads, and one it leaves to trimesh).
SEEDS = [
    "teapot.stl",
    "HalfDonut.stl",
    "20mm-xyz-cube.stl",
    "triangle_with_two_solids.stl",
    "cube_quads.ply",
    "points_bin.ply",
    "pond.0.ply",
    "cycloidal.ply",
    "box.obj",
    "cube_with_vertexcolors.obj",
    "polygonfaces.obj",
    "negative_indices.obj",
    "cubevc.glb",
    "nested.glb",
    "BoxTextured.glb",
    "BoxTextured-embedded.gltf",
    "blue_cube.dae",
    "pyramids.3mf",
    "fuze.obj",
    "ballA.off",
    "wrench.dxf",
    "Duck.glb",
]
#: Starts of real files, so that random tails get past the first check of each format.
MAGIC = {
    "stl": [b"solid x\n facet normal 0 0 1\n  outer loop\n   vertex ", b"\0" * 80],
    "ply": [
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
        b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
        b"property float y\nproperty float z\nelement face 1\n"
        b"property list uchar int vertex_indices\nend_header\n",
    ],
    "obj": [b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 "],
    "off": [b"OFF\n3 1 0\n0 0 0\n1 0 0\n"],
    "glb": [b"glTF\x02\0\0\0"],
    "gltf": [b'{"asset": {"version": "2.0"}, "buffers": [{"uri": "data:;base64,'],
    "zip": [b"PK\x03\x04"],
    "3mf": [b"PK\x03\x04"],
    "dae": [
        b'<?xml version="1.0"?><COLLADA xmlns="http://www.collada.org/2005/11/'
        b'COLLADASchema" version="1.4.1"><library_geometries>'
    ],
    "dxf": [b"0\nSECTION\n2\nENTITIES\n0\nLINE\n10\n"],
}
BOUND_S = 10.0

#: ORBITVIEW_FUZZ_EXAMPLES=5000 fuzzes harder (the default keeps the suite quick).
EXAMPLES = int(os.environ.get("ORBITVIEW_FUZZ_EXAMPLES", "150"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def check_load(path: Path) -> None:
    """Only LoadError may escape, with one line that names the file, quickly."""
    start = time.monotonic()
    try:
        model = load(path)
    except LoadError as error:
        text = str(error)
        assert text.startswith(f"{path}: ") and "\n" not in text, text
    else:
        assert model.primitives and model.radius > 0
        for primitive in model.primitives:
            assert np.isfinite(primitive.positions).all()
            if primitive.indices is not None and len(primitive.indices):
                assert primitive.indices.max() < len(primitive.positions)
    elapsed = time.monotonic() - start
    assert elapsed < BOUND_S, f"{path.name} took {elapsed:.1f} s"


@pytest.fixture(scope="module")
def folder():
    with tempfile.TemporaryDirectory() as name:
        yield Path(name)


@FUZZ
@given(ext=st.sampled_from(EXTENSIONS), data=st.binary(min_size=1, max_size=4096))
def test_random_bytes(folder, ext, data):
    path = folder / f"random.{ext}"
    path.write_bytes(data)
    check_load(path)


@FUZZ
@given(data=st.data(), ext=st.sampled_from(sorted(MAGIC)), tail=st.binary(max_size=2048))
def test_random_bytes_after_a_real_header(folder, data, ext, tail):
    path = folder / f"magic.{ext}"
    path.write_bytes(data.draw(st.sampled_from(MAGIC[ext])) + tail)
    check_load(path)


@settings(max_examples=40, deadline=None, database=None)
@given(text=st.text(alphabet="vf0123456789 .-/\nnaie#", max_size=600))
def test_obj_like_text(folder, text):
    path = folder / "text.obj"
    path.write_text(text or "v")
    check_load(path)


def _mutate(original: bytes, cut: float, flips: list, header: bytes | None) -> bytes:
    data = bytearray(original[: max(1, int(len(original) * cut))])
    for where, value in flips:
        data[int(where * (len(data) - 1))] = value
    if header is not None:
        data[: len(header)] = header
    return bytes(data)


@FUZZ
@given(
    name=st.sampled_from(SEEDS),
    cut=st.one_of(st.just(1.0), st.floats(0.0, 1.0)),
    flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=12),
    header=st.one_of(st.none(), st.binary(min_size=1, max_size=96)),
)
def test_mutated_real_files(folder, name, cut, flips, header):
    """Truncations, byte flips and header corruptions of real files."""
    path = folder / f"mutated{Path(name).suffix}"
    path.write_bytes(_mutate((DATA / name).read_bytes(), cut, flips, header))
    check_load(path)


@pytest.mark.parametrize("name", SEEDS)
def test_every_truncation_point_of_the_header(folder, name):
    """Cut short anywhere in the first bytes (where headers are) and at fractions."""
    original = (DATA / name).read_bytes()
    path = folder / f"cut{Path(name).suffix}"
    cuts = sorted(
        {
            *range(1, min(len(original), 130), 7),
            *(int(len(original) * f) for f in (0.25, 0.5, 0.9, 0.999)),
        }
    )
    for cut in cuts:
        path.write_bytes(original[: max(cut, 1)])
        check_load(path)


@settings(max_examples=30, deadline=None, database=None)
@given(
    member=st.sampled_from(["teapot.stl", "box.obj", "cube_quads.ply"]),
    cut=st.floats(0.0, 1.0),
    size=st.integers(0, 2**40),
)
def test_zip_with_a_corrupt_member_or_a_lying_size(folder, member, cut, size):
    original = (DATA / member).read_bytes()
    path = folder / "archive.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr(member, original[: int(len(original) * cut)])
    if size > 2**36:  # a central directory that claims far more than memory
        data = bytearray(path.read_bytes())
        central = data.rfind(b"PK\x01\x02")
        data[central + 24 : central + 28] = (size & 0xFFFFFFFF).to_bytes(4, "little")
        path.write_bytes(bytes(data))
    check_load(path)
