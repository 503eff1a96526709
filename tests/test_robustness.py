"""Bad input of every kind: one clear line (or a warning), never a traceback or a hang.

The bad files are written here into tmp_path; none are shipped. Every case goes through
`orbitview.io.loader.load`; a representative subset also through the real CLI.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from orbitview.errors import LoadError
from orbitview.io.loader import LINES, POINTS, TRIANGLES, load

DATA = Path(__file__).parent / "data"
GARBAGE = bytes(range(256)) * 8
NOT_A_MESH = b"hello world, this is not a mesh\n" * 5
TRIANGLE = struct.pack("<12f2x", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0)  # one 50-byte record


def binary_stl(count: int, records: int) -> bytes:
    return b"\0" * 80 + struct.pack("<I", count) + TRIANGLE * records


def ply(header: str, body: bytes = b"") -> bytes:
    return ("ply\n" + header.strip() + "\nend_header\n").encode() + body


XYZ = "element vertex {n}\nproperty float x\nproperty float y\nproperty float z"


def gltf_json(uri: str | None = "missing.bin", length: int = 36) -> dict:
    buffer = {"byteLength": length} if uri is None else {"uri": uri, "byteLength": length}
    return {
        "asset": {"version": "2.0"},
        "buffers": [buffer],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 3,
                "type": "VEC3",
                "min": [0, 0, 0],
                "max": [1, 1, 0],
            }
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    }


def glb(tree: dict, binary: bytes | None, claimed: int | None = None) -> bytes:
    text = json.dumps(tree).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    if binary is not None:
        body += struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<4sII", b"glTF", 2, claimed or 12 + len(body)) + body


def zipped(**members: bytes) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(name.replace("_", "."), data)
    return buffer.getvalue()


#: name -> (file contents, what the error message must say)
BAD_FILES = {
    # binary STL whose triangle count disagrees with its size
    "truncated.stl": (
        binary_stl(1000, 23),
        "truncated binary STL: header says 1,000 triangles (50,084 bytes) but "
        "the file has 1,234 bytes (it may not have finished downloading)",
    ),
    "claims_2e31.stl": (binary_stl(2**31, 10), "header says 2,147,483,648 triangles"),
    "short.stl": (b"\x01\x02\x03" * 10, "too short for a binary STL: 30 bytes"),
    "garbage.stl": (GARBAGE, "truncated binary STL"),
    "text.stl": (NOT_A_MESH, "is text, but not an ASCII STL"),
    "nofacets.stl": (b"solid x\nhello\nendsolid x\n", "contains no geometry"),
    # PLY
    "badheader.ply": (
        ply("format ascii 1.0\nelement vertex abc\nproperty float x"),
        "bad PLY header: line 3: 'element vertex abc'",
    ),
    "badformat.ply": (ply("format utf8 1.0\n" + XYZ.format(n=1)), "unknown format"),
    "badtype.ply": (
        ply("format ascii 1.0\n" + XYZ.format(n=1).replace("float z", "quad z")),
        "should be 'property TYPE NAME'",
    ),
    "noend.ply": (b"ply\nformat ascii 1.0\nelement vertex 3\n", "no 'end_header' line"),
    "claims_1e12.ply": (
        ply("format binary_little_endian 1.0\n" + XYZ.format(n=10**12), b"\0" * 100),
        "truncated binary PLY: header says 1,000,000,000,000 vertices "
        "(at least 12,000,000,000,000 bytes) but the file has 100 bytes",
    ),
    "claims_1e12_ascii.ply": (
        ply("format ascii 1.0\n" + XYZ.format(n=10**12), b"0 0 0\n"),
        "truncated ASCII PLY: header says 1,000,000,000,000 vertices",
    ),
    "garbage.ply": (GARBAGE, "not a PLY file: it does not start with 'ply'"),
    "text.ply": (NOT_A_MESH, "not a PLY file"),
    # OBJ and OFF
    "garbage.obj": (GARBAGE, "contains binary data, but .obj files are text"),
    "text.obj": (NOT_A_MESH, "contains no geometry to draw (an OBJ file needs 'v' and 'f'"),
    "indices.obj": (
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
        "face indices point past the 3 vertices",
    ),
    "garbage.off": (GARBAGE, "contains binary data, but .off files are text"),
    "text.off": (NOT_A_MESH, "not an OFF file: it does not start with 'OFF'"),
    "counts.off": (b"OFF\nthree 1 0\n", "bad OFF header: the counts"),
    "truncated.off": (
        b"OFF\n1000 2000 0\n0 0 0\n",
        "truncated OFF: header says 1,000 vertices and 2,000 faces",
    ),
    # glTF and GLB
    "missing_bin.gltf": (
        json.dumps(gltf_json()).encode(),
        "the buffer file 'missing.bin' it needs is missing (put missing.bin "
        "next to missing_bin.gltf, or use a .glb",
    ),
    "garbage.gltf": (GARBAGE, "not a glTF file"),
    "text.gltf": (NOT_A_MESH, "not a glTF file: invalid JSON"),
    "list.gltf": (b"[1, 2, 3]", "its JSON is not an object"),
    "version1.gltf": (
        json.dumps({"asset": {"version": "1.0"}}).encode(),
        "only glTF 2.0 is supported",
    ),
    "view.gltf": (
        json.dumps({**gltf_json("data:application/octet-stream;base64,AAAA", 3)}).encode(),
        "bufferView 0 reaches past the end of buffer 0",
    ),
    "garbage.glb": (GARBAGE, "not a GLB file: it does not start with 'glTF'"),
    "json.glb": (json.dumps(gltf_json()).encode(), "is a JSON glTF, not a binary GLB"),
    "truncated.glb": (glb(gltf_json(None), b"\0" * 36)[:-20], "truncated GLB"),
    "nobin.glb": (glb(gltf_json(None), None), "no 'uri' and no GLB binary chunk"),
    "shortbin.glb": (
        glb(gltf_json(None, 400), b"\0" * 36),
        "buffer 0 needs 400 bytes but the binary chunk has 36",
    ),
    # archives and XML
    "garbage.3mf": (GARBAGE, "not a valid zip archive"),
    "garbage.zip": (GARBAGE, "not a valid zip archive"),
    "truncated.zip": (zipped(a_stl=binary_stl(1, 1) * 30)[:-30], "not a valid zip archive"),
    "empty.zip": (zipped(), "the zip archive is empty"),
    "notes.zip": (zipped(notes_txt=b"nothing here"), "contains no geometry"),
    "empty.3mf": (zipped(a_txt=b"x"), "3mf"),
    "garbage.dae": (GARBAGE, "could not be read as .dae: not valid XML"),
    "text.dae": (NOT_A_MESH, "not valid XML"),
    "garbage.dxf": (GARBAGE, "not a DXF file"),
    "text.dxf": (NOT_A_MESH, "not a DXF file"),
    # files that load to nothing drawable
    "one_point.obj": (b"v 1 2 3\n", "all geometry is at a single point"),
    "same_point.obj": (b"v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 3\n", "single point"),
    "all_nan.obj": (
        b"v nan nan nan\nv inf 0 0\nv 0 -inf 0\nf 1 2 3\n",
        "all vertices are NaN or infinite",
    ),
    "too_big.obj": (
        b"v -1e300 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n",
        "more than 32-bit floats can draw",
    ),
}


def write(tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    path.write_bytes(BAD_FILES[name][0])
    return path


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_file_is_a_load_error_naming_the_file(tmp_path, name):
    path = write(tmp_path, name)
    with pytest.raises(LoadError) as info:
        load(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and BAD_FILES[name][1] in text, text
    assert "\n" not in text


def orbitview(
    *args: str, env: dict | None = None, cwd: Path | None = None, prefix: tuple[str, ...] = ()
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*prefix, sys.executable, "-m", "orbitview", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        env=None if env is None else {**os.environ, **env},
    )


def assert_one_error_line(result: subprocess.CompletedProcess, *fragments: str) -> str:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("orbitview: error: ") and "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def test_cli_reports_bad_files_in_one_line(tmp_path):
    """A few formats through the real command (one process each, so only a few)."""
    for name in (
        "truncated.stl",
        "claims_1e12.ply",
        "missing_bin.gltf",
        "indices.obj",
        "garbage.3mf",
    ):
        path = write(tmp_path, name)
        result = orbitview(str(path), "--screenshot", str(tmp_path / "out.png"), "--size", "64x64")
        assert_one_error_line(result, f"{path}: ", BAD_FILES[name][1])
        assert not (tmp_path / "out.png").exists()


# --- paths ------------------------------------------------------------------------


def test_missing_path(tmp_path):
    with pytest.raises(LoadError, match="no such file"):
        load(tmp_path / "nope.stl")


def test_directory(tmp_path):
    with pytest.raises(LoadError, match="is a directory"):
        load(tmp_path)


def test_fifo_is_refused_instead_of_blocking(tmp_path):
    fifo = tmp_path / "pipe.stl"
    os.mkfifo(fifo)
    with pytest.raises(LoadError, match="not a regular file"):
        load(fifo)


def test_device_is_refused_instead_of_read_forever(tmp_path):
    link = tmp_path / "zeros.stl"
    link.symlink_to("/dev/zero")
    with pytest.raises(LoadError, match="not a regular file"):
        load(link)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("notes.md", "unknown file type '.md' (supported: "),
        ("Makefile", "no file extension (supported: "),
    ],
)
def test_unknown_or_missing_extension_lists_the_formats(tmp_path, name, message):
    (tmp_path / name).write_text("x")
    with pytest.raises(LoadError) as info:
        load(tmp_path / name)
    assert message in str(info.value)
    for ext in ("stl", "obj", "ply", "glb", "gltf", "3mf", "dae", "off", "zip"):
        assert ext in str(info.value)


def test_empty_file(tmp_path):
    (tmp_path / "empty.ply").write_bytes(b"")
    with pytest.raises(LoadError, match="the file is empty"):
        load(tmp_path / "empty.ply")


def test_file_whose_read_fails(tmp_path):
    """A read that fails with an I/O error (works as root: /proc/self/mem at offset 0)."""
    link = tmp_path / "broken.stl"
    link.symlink_to("/proc/self/mem")
    with pytest.raises(LoadError, match="cannot be read: "):
        load(link)


def test_unreadable_file(tmp_path):
    """Real permissions, even as root: the CLI runs without CAP_DAC_OVERRIDE."""
    path = tmp_path / "locked.stl"
    shutil.copy(DATA / "teapot.stl", path)
    path.chmod(0)
    prefix: tuple[str, ...] = ()
    if os.geteuid() == 0:
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip(
                "running as root, which reads any file, and setpriv (util-linux) "
                "is not installed to drop CAP_DAC_OVERRIDE"
            )
        prefix = (setpriv, "--inh-caps=-all", "--bounding-set=-dac_override,-dac_read_search", "--")
    result = orbitview(str(path), "--screenshot", str(tmp_path / "x.png"), prefix=prefix)
    assert_one_error_line(result, f"{path}: permission denied")


# --- what can be drawn is drawn ---------------------------------------------------


def test_point_cloud_renders_as_points(tmp_path):
    path = tmp_path / "points.ply"
    body = np.random.default_rng(1).random((50, 3)).astype("<f4").tobytes()
    path.write_bytes(ply("format binary_little_endian 1.0\n" + XYZ.format(n=50), body))
    model = load(path)
    assert model.count(POINTS) == 50 and model.primitives[0].mode == POINTS


def test_2d_drawing_is_lines_in_the_z0_plane(data_dir):
    model = load(data_dir / "wrench.dxf")
    (lines,) = model.primitives
    assert lines.mode == LINES and model.count(LINES) > 50
    assert np.ptp(lines.positions[:, 2]) == 0 and model.offset[2] == 0


def test_some_non_finite_vertices_in_a_file_are_dropped_with_a_warning(tmp_path):
    path = tmp_path / "somenan.obj"
    path.write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 5\nf 4 4 2\n"
    )
    model = load(path)
    assert model.count(TRIANGLES) == 2
    assert model.warnings == ["2 faces with non-finite vertices skipped"]


def test_warnings_are_printed_by_the_cli_with_the_file(tmp_path):
    path = tmp_path / "somenan.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    from orbitview.cli.headless import load_model
    from orbitview.cli.main import build_parser

    args = build_parser().parse_args([str(path)])
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        load_model(path, args)
    assert stderr.getvalue() == (
        f"orbitview: warning: {path}: 1 face with non-finite vertices skipped\n"
    )


def test_out_of_range_ply_faces_are_dropped_with_a_warning(tmp_path):
    path = tmp_path / "faces.ply"
    path.write_bytes(
        ply(
            "format ascii 1.0\n"
            + XYZ.format(n=3)
            + "\nelement face 3\nproperty list uchar int vertex_indices",
            b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 99\n3 -5 1 2\n",
        )
    )
    model = load(path)
    assert model.count(TRIANGLES) == 1
    assert model.warnings == ["2 faces with out-of-range vertex indices skipped"]


def test_flat_plane_file_loads(tmp_path):
    path = tmp_path / "plane.obj"
    path.write_text("v 0 0 5\nv 1 0 5\nv 0 1 5\nv 1 1 5\nf 1 2 3\nf 2 4 3\n")
    model = load(path)
    assert model.count(TRIANGLES) == 2 and model.radius > 0 and model.bounds[1, 2] == 0


def test_stl_with_a_zero_count_is_read_with_a_warning(tmp_path):
    path = tmp_path / "streamed.stl"
    path.write_bytes(binary_stl(0, 3))
    model = load(path)
    assert model.count(TRIANGLES) == 3
    assert model.warnings[0].startswith(
        "binary STL header says 0 triangles but the file holds 3 triangles"
    )


def test_stl_trailing_bytes_are_ignored_with_a_warning(tmp_path):
    path = tmp_path / "padded.stl"
    path.write_bytes(binary_stl(2, 2) + b"\0" * 17)
    model = load(path)
    assert model.count(TRIANGLES) == 2
    assert model.warnings == ["17 bytes after the header's 2 triangles ignored"]


def test_missing_gltf_texture_is_a_warning(data_dir, tmp_path):
    for name in ("CesiumMilkTruck.gltf", "CesiumMilkTruck0.bin"):
        shutil.copy(data_dir / "CesiumMilkTruck" / "glTF" / name, tmp_path)
    model = load(tmp_path / "CesiumMilkTruck.gltf")
    assert model.triangle_count > 1000
    assert model.warnings == ["texture image 'CesiumMilkTruck.png' not found; drawn without it"]


def test_broken_visual_falls_back_to_the_default_colour():
    class BrokenVisual:
        kind = "vertex"

        @property
        def vertex_colors(self):
            raise KeyError("no colours here")

    box = trimesh.creation.box()
    box._visual = BrokenVisual()  # what a corrupt file could leave behind
    model = load(box)
    assert model.triangle_count == 12 and model.primitives[0].colors is None
    assert model.warnings and "drawn in the default colour" in model.warnings[0]


def test_broken_geometry_is_a_load_error_not_a_crash(monkeypatch):
    """Any failure while converting trimesh's objects becomes a LoadError."""
    import orbitview.mesh.surface

    def fail(*args, **kwargs):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(orbitview.mesh.surface, "crease_normals", fail)
    with pytest.raises(
        LoadError,
        match=r"model: its geometry could not be converted "
        r"\(ValueError: operands could not",
    ):
        load(trimesh.creation.box(), name="model")


def test_vertices_without_three_coordinates_are_a_load_error():
    """A corrupt OBJ once gave trimesh (n, 1) vertices, and a ValueError deep in numpy."""
    box = trimesh.creation.box()
    box._data["vertices"] = np.zeros((8, 1))
    with pytest.raises(LoadError, match="box: its vertices have 1 coordinates each, not 3"):
        load(box, name="box")


# --- EGL --------------------------------------------------------------------------


def test_missing_egl_names_the_packages_to_install(tmp_path):
    """glvnd with no vendor library is what a machine without Mesa's EGL looks like."""
    result = orbitview(
        str(DATA / "teapot.stl"),
        "--screenshot",
        str(tmp_path / "x.png"),
        "--size",
        "64x64",
        env={"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json"},
    )
    line = assert_one_error_line(
        result,
        "no headless OpenGL context could be created",
        "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri",
    )
    assert line.count("(") >= 1


# --- scale ------------------------------------------------------------------------


def _sphere_picture(renderer, scale: float, origin: float) -> np.ndarray:
    from orbitview.camera.camera import Camera
    from orbitview.gl.frame import RenderStyle

    sphere = trimesh.creation.icosphere(subdivisions=2)
    model = load((sphere.vertices * scale + origin, sphere.faces))
    assert np.isfinite(model.primitives[0].positions).all()
    renderer.resize((320, 240))  # the shared renderer may have been resized before
    renderer.style = RenderStyle().with_background((0.0, 0.0, 0.0))
    renderer.set_model(model)
    return renderer.render(Camera().fit(model.bounds, aspect=320 / 240)).astype(int)


@pytest.mark.egl
@pytest.mark.parametrize(
    ("scale", "origin"),
    [
        (1e15, 0.0),
        (1e-12, 0.0),
        (1.0, 1e12),
        (1e-3, 1e6),
        (1e15, 1e16),
        (1e-12, -1e-3),
    ],
    ids=["huge", "tiny", "far-off", "small-far", "huge-far", "tiny-off-centre"],
)
def test_extreme_scales_and_origins_render(fresh, scale, origin):
    """The same sphere at any size and place frames and shades the same."""
    reference = _sphere_picture(fresh, 1.0, 0.0)
    image = _sphere_picture(fresh, scale, origin)
    drawn = image.max(axis=2) > 20
    assert 0.05 < drawn.mean() < 0.9, drawn.mean()  # a whole sphere, framed
    ys, xs = np.nonzero(drawn)
    assert abs(xs.mean() - 160) < 5 and abs(ys.mean() - 120) < 5  # centred
    assert image[drawn].std() > 5  # shaded, not a flat silhouette
    assert np.abs(image - reference).mean() < 2.0  # as the unit sphere at the origin
