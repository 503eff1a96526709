"""Hostile or unlucky input while a file is read (issue 32): a file cut short or changed
during the read, memory running out on any load path, a COLLADA billion laughs, glTF
numbers of thousands of digits, bad strides and data: URIs, library warnings, a face of
millions of corners. Every case is made here, in tmp_path; the command-line ones run the
real command in a child process with a time limit."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import struct
import subprocess
import sys
import textwrap
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

from commandline import orbitview
from orbitview.errors import LoadError
from orbitview.io import loader
from orbitview.io.loader import load, load_file

DATA = Path(__file__).parent / "data"
TIMEOUT = 120


def run_python(
    code: str, *args: object, limit_bytes: int | None = None
) -> subprocess.CompletedProcess:
    """`code` in a child Python (the command line's modules importable), with an address
    space limit if given, output captured as text."""

    def limited() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, limit_bytes))

    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        stdin=subprocess.DEVNULL,
        preexec_fn=limited if limit_bytes else None,
    )


def one_error_line(result: subprocess.CompletedProcess) -> str:
    """The command's only stderr line, an orbitview error (no traceback, no raw warning)."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("orbitview: error: ") and "internal error" not in lines[0]
    return lines[0]


# --- a file cut short or changed while it is read ------------------------------------------
#: A child that truncates the file its first `numpy.fromfile` reads (the binary STL
#: reader's first chunk), then runs the command line with the rest of its arguments.
CUT_DURING_READ = """
    import os, sys
    import numpy as np
    real = np.fromfile
    def cut(handle, *args, **kwargs):
        os.truncate(handle.name, 84 + 50 * 100)  # 100 of the triangles are left
        return real(handle, *args, **kwargs)
    np.fromfile = cut
    from orbitview.cli.main import main
    sys.exit(main(sys.argv[1:]))
"""


def test_an_stl_cut_short_while_it_is_read_is_an_error_not_a_partial_mesh(tmp_path):
    shutil.copy(DATA / "teapot.stl", tmp_path / "teapot.stl")
    result = run_python(
        CUT_DURING_READ, tmp_path / "teapot.stl", "--screenshot", tmp_path / "out.png"
    )
    assert result.returncode == 2, result.stderr
    line = one_error_line(result)
    assert f"{tmp_path / 'teapot.stl'}: changed while it was read" in line
    assert "now 5,084" in line and "try again" in line
    assert not (tmp_path / "out.png").exists()


def test_render_records_no_view_of_a_file_cut_short_while_it_is_read(tmp_path):
    shutil.copy(DATA / "teapot.stl", tmp_path / "teapot.stl")
    out = tmp_path / "out"
    result = run_python(
        CUT_DURING_READ,
        "render",
        tmp_path / "teapot.stl",
        "--out",
        out,
        "--views",
        "2",
        "--jobs",
        "1",
    )
    assert result.returncode == 2, result.stderr
    records = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert [record["type"] for record in records] == ["failure"]
    assert "changed while it was read" in records[0]["error"]
    assert not list(out.glob("*.png"))


def test_the_manifests_hash_is_of_the_bytes_drawn(tmp_path):
    shutil.copy(DATA / "teapot.stl", tmp_path / "teapot.stl")
    result = orbitview("render", tmp_path / "teapot.stl", "--out", tmp_path / "out", "--views", "1")
    assert result.returncode == 0, result.stderr
    (record,) = [json.loads(line) for line in (tmp_path / "out" / "manifest.jsonl").open()]
    assert record["sha256"] == hashlib.sha256((DATA / "teapot.stl").read_bytes()).hexdigest()
    model, digest = load_file(tmp_path / "teapot.stl", hashed=True)
    assert digest == record["sha256"] and model.triangle_count > 0
    assert load_file(tmp_path / "teapot.stl")[1] is None  # no hash unless asked


def _cut(path: Path) -> None:
    os.truncate(path, path.stat().st_size // 2)


def _grow(path: Path) -> None:
    with open(path, "ab") as file:
        file.write(b"\n" * 100)


def _rewrite(path: Path) -> None:
    """The same bytes written again, later (a same-size rewrite moves the times)."""
    data = path.read_bytes()
    path.write_bytes(data)
    later = path.stat().st_mtime_ns + 2_000_000_000
    os.utime(path, ns=(later, later))


def _replace(path: Path) -> None:
    copy = path.with_suffix(".new" + path.suffix)
    shutil.copy(path, copy)
    os.replace(copy, path)


CHANGES = {"cut short": _cut, "grown": _grow, "rewritten": _rewrite, "replaced": _replace}
#: Files of each reading path: the fast STL, PLY, OBJ and glTF readers, and trimesh's.
FILES = ["teapot.stl", "cube_quads.ply", "fandisk.obj", "Duck.glb", "pyramids.3mf", "ballA.off"]


@pytest.mark.parametrize("change", CHANGES.values(), ids=CHANGES)
@pytest.mark.parametrize("name", FILES)
def test_a_file_that_changes_while_it_is_read_is_an_error_naming_it(
    tmp_path, monkeypatch, name, change
):
    """Whatever reads it: the file changes after its header was checked, before the reader
    is done with it (the reading step of every path is wrapped)."""
    path = tmp_path / name
    shutil.copy(DATA / name, path)
    read = loader._from_path

    def changing(facts, *args):
        change(path)
        return read(facts, *args)

    monkeypatch.setattr(loader, "_from_path", changing)
    with pytest.raises(LoadError, match="changed while it was read") as caught:
        load(path)
    assert str(caught.value).startswith(f"{path}: ") and "\n" not in str(caught.value)


def test_a_file_removed_while_it_is_read_is_an_error_naming_it(tmp_path, monkeypatch):
    path = tmp_path / "box.obj"
    shutil.copy(DATA / "box.obj", path)
    read = loader._from_path

    def removing(facts, *args):
        model = read(facts, *args)
        path.unlink()
        return model

    monkeypatch.setattr(loader, "_from_path", removing)
    with pytest.raises(LoadError, match=r"changed while it was read \(removed\)"):
        load(path)


@pytest.mark.parametrize("name", ["points_bin.ply", "box.obj"])
def test_the_fast_readers_never_return_part_of_a_file(tmp_path, monkeypatch, name):
    """A reader that finds fewer bytes than the probe saw says so (and the stamp then
    says why), instead of handing on what it has."""
    path = tmp_path / name
    shutil.copy(DATA / name, path)
    real_open = open

    def shrinking(file, *args, **kwargs):
        if Path(file) == path and "b" in (args[0] if args else kwargs.get("mode", "r")):
            _cut(path)
        return real_open(file, *args, **kwargs)

    monkeypatch.setattr("builtins.open", shrinking)
    with pytest.raises(LoadError, match="while it was read"):
        load(path)


# --- memory ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name", ["cube_quads.ply", "fandisk.obj", "teapot.stl", "Duck.glb", "ballA.off"]
)
def test_running_out_of_memory_is_the_same_clear_error_on_every_path(monkeypatch, name):
    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(loader, "surface", no_memory)  # the welding and normals of every path
    with pytest.raises(LoadError) as caught:
        load(DATA / name)
    assert str(caught.value) == (
        f"{DATA / name}: too large to load into memory (try a smaller or decimated copy)"
    )


def test_running_out_of_memory_in_a_fast_reader_is_the_clear_error(monkeypatch):
    from orbitview.io import plyfast

    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(plyfast, "read_simple", no_memory)
    with pytest.raises(LoadError, match="too large to load into memory"):
        load(DATA / "bunny.ply")


#: A child that limits its address space to what it uses now and `extra` MiB more, then
#: runs the command line (its modules imported before the limit).
WITHIN_MEMORY = """
    import resource, sys
    import numpy, orbitview.cli.main, orbitview.io.loader, orbitview.dataset.render
    status = open("/proc/self/status").read().split("VmSize:")[1]
    size = int(status.split()[0]) * 1024
    limit = size + (int(sys.argv[1]) << 20)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    sys.exit(orbitview.cli.main.main(sys.argv[2:]))
"""


def _big_ply(path: Path, vertices: int = 1_000_000, faces: int = 2_000_000) -> Path:
    rng = np.random.default_rng(0)
    records = np.zeros(faces, dtype=[("n", "u1"), ("i", "<i4", 3)])
    records["n"] = 3
    records["i"] = rng.integers(0, vertices, (faces, 3))
    header = (
        f"ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\nproperty float x\n"
        f"property float y\nproperty float z\nelement face {faces}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as out:
        out.write(header.encode())
        out.write(rng.random((vertices, 3), dtype=np.float32).tobytes())
        out.write(records.tobytes())
    return path


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
def test_a_ply_too_big_for_the_memory_left_is_one_clear_line(tmp_path):
    """Under an address-space limit (the PLY fast path and its normals used to say
    "internal error: MemoryError")."""
    ply = _big_ply(tmp_path / "big.ply")
    out = tmp_path / "out"
    result = run_python(
        WITHIN_MEMORY, 100, "render", ply, "--out", out, "--views", "1", "--jobs", "1"
    )
    assert result.returncode == 2, result.stderr
    (record,) = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert (
        record["error"] == f"{ply}: too large to load into memory (try a smaller or decimated copy)"
    )
    assert "MemoryError" not in result.stderr and "Traceback" not in result.stderr


# --- a face of millions of corners ------------------------------------------------------------
def _one_face_obj(path: Path, corners: int) -> Path:
    with open(path, "wb") as out:
        out.write(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf")
        out.write(b" 1 2 3" * (corners // 3) + b"\n")
    return path


def test_an_obj_face_of_millions_of_corners_is_refused_with_a_line(tmp_path):
    """Under `ulimit -v 1500000` it used to crash inside moderngl (rc 139, no message)."""
    obj = _one_face_obj(tmp_path / "face.obj", 3_000_000)
    result = run_python(
        "import sys; from orbitview.cli.main import main; sys.exit(main(sys.argv[1:]))",
        obj,
        "--screenshot",
        tmp_path / "out.png",
        limit_bytes=1_500_000 * 1024,
    )
    assert result.returncode == 2, result.stderr
    line = one_error_line(result)
    assert "a face has 3,000,000 corners, more than the 100,000 orbitview triangulates" in line


def test_faces_below_the_limit_are_still_drawn(tmp_path):
    model = load(_one_face_obj(tmp_path / "face.obj", 3_000))
    assert model.triangle_count == 2_998  # trimesh's fan


# --- COLLADA entities -------------------------------------------------------------------------
def billion_laughs(levels: int = 9) -> str:
    """A COLLADA file of nested entities: a few kilobytes that expand to 10**levels lols."""
    entities = ['<!ENTITY lol0 "lol">'] + [
        f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, levels + 1)
    ]
    return (
        '<?xml version="1.0"?>\n<!DOCTYPE COLLADA [\n ' + "\n ".join(entities) + "\n]>\n"
        '<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
        f"<asset><contributor><author>&lol{levels};</author></contributor></asset></COLLADA>\n"
    )


def test_a_collada_billion_laughs_is_refused_before_it_is_parsed(tmp_path):
    dae = tmp_path / "laughs.dae"
    dae.write_text(billion_laughs())
    assert dae.stat().st_size < 2000
    result = run_python(
        "import sys; from orbitview.cli.main import main; sys.exit(main(sys.argv[1:]))",
        dae,
        "--screenshot",
        tmp_path / "out.png",
        limit_bytes=2 << 30,  # it took 6 GB
    )
    assert result.returncode == 2, result.stderr
    assert "declares entities (<!ENTITY ...>), which orbitview does not expand" in one_error_line(
        result
    )


@pytest.mark.parametrize("encoding", ["utf-8", "utf-16"])
def test_entities_are_refused_in_a_zae_and_in_utf16(tmp_path, encoding):
    laughs = billion_laughs().replace(
        '<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{encoding}"?>'
    )
    dae = tmp_path / "laughs.dae"
    dae.write_bytes(laughs.encode(encoding))
    zae = tmp_path / "laughs.zae"
    with zipfile.ZipFile(zae, "w") as archive:
        archive.write(dae, "laughs.dae")
    for path in (dae, zae):
        with pytest.raises(LoadError, match="declares entities"):
            load(path)


def test_an_external_entity_is_refused_too(tmp_path):
    dae = tmp_path / "xxe.dae"
    dae.write_text(
        '<?xml version="1.0"?>\n<!DOCTYPE c [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
        '<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
        "<asset><contributor><author>&x;</author></contributor></asset></COLLADA>\n"
    )
    with pytest.raises(LoadError, match="declares entities"):
        load(dae)


def test_plain_collada_still_loads(tmp_path):
    zae = tmp_path / "cube.zae"
    with zipfile.ZipFile(zae, "w") as archive:
        archive.write(DATA / "blue_cube.dae", "blue_cube.dae")
    assert load(zae).triangle_count == load(DATA / "blue_cube.dae").triangle_count == 12


# --- glTF numbers, strides and data: URIs --------------------------------------------------------
def split_glb(path: Path) -> tuple[dict, bytes]:
    data = path.read_bytes()
    (json_length,) = struct.unpack_from("<I", data, 12)
    tree = json.loads(data[20 : 20 + json_length])
    (bin_length,) = struct.unpack_from("<I", data, 20 + json_length)
    return tree, data[28 + json_length : 28 + json_length + bin_length]


def write_glb(path: Path, text: bytes, binary: bytes) -> Path:
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<2I", len(text), 0x4E4F534A) + text
    chunks += struct.pack("<2I", len(binary), 0x004E4942) + binary
    path.write_bytes(struct.pack("<3I", 0x46546C67, 2, 12 + len(chunks)) + chunks)
    return path


def duck(tmp_path: Path, change, text=None) -> Path:
    tree, binary = split_glb(DATA / "Duck.glb")
    change(tree)
    return write_glb(tmp_path / "duck.glb", (text or json.dumps)(tree).encode(), binary)


HUGE = "1" + "0" * 5000


@pytest.mark.parametrize("ext", ["glb", "gltf"])
def test_a_gltf_number_of_thousands_of_digits_is_one_clear_line(tmp_path, ext):
    if ext == "glb":
        mark = lambda tree: tree["buffers"][0].update(byteLength="HUGE")  # noqa: E731
        path = duck(tmp_path, mark, lambda tree: json.dumps(tree).replace('"HUGE"', HUGE))
    else:
        text = (DATA / "BoxTextured-embedded.gltf").read_text()
        path = tmp_path / "box.gltf"
        path.write_text(text.replace('"byteLength"', f'"count": {HUGE}, "byteLength"', 1))
    result = orbitview(path, "--screenshot", tmp_path / "out.png", timeout=TIMEOUT)
    assert result.returncode == 2, result.stderr
    line = one_error_line(result)
    assert line.endswith(
        f"{path}: its JSON holds a whole number too long to read (more than 4,300 digits) "
        f"(the file is corrupt or not really .{ext})"
    )


def _stride(stride):
    return lambda tree: tree["bufferViews"][1].update(byteStride=stride)


BAD_GLBS = {
    "a stride of a million": (
        _stride(10**6),
        "bufferView 1 (read by glTF accessor 1) has a byteStride of 1000000: it must be a "
        "whole number of bytes from 4 to 252",
    ),
    "a stride of 0": (_stride(0), "has a byteStride of 0"),
    "a negative stride": (_stride(-12), "has a byteStride of -12"),
    "a stride that is not a number": (_stride("twelve"), "has a byteStride of twelve"),
    "a stride of 2": (_stride(2), "has a byteStride of 2"),
    "a stride of null": (_stride(None), "has a byteStride of None"),
    "rows past the view": (
        lambda tree: tree["bufferViews"][1].update(byteStride=252),
        "glTF accessor 1 reaches past the end of bufferView 1: 2,399 VEC3 rows of 12 bytes, "
        "252 bytes apart from byte 0 need 604,308 bytes, the view has 57,576",
    ),
    "an accessor past its view": (
        lambda tree: tree["accessors"][0].update(count=10**12),
        "glTF accessor 0 reaches past the end of bufferView 0: 1,000,000,000,000 SCALAR rows",
    ),
    "an unknown component type": (
        lambda tree: tree["accessors"][0].update(componentType=7),
        "glTF accessor 0 has an unknown componentType 7",
    ),
    "a short data: URI": (
        lambda tree: tree["buffers"][0].update(uri="data:application/octet-stream;base64,AAAA"),
        "glTF buffer 0 is a data: URI of 3 bytes, fewer than its byteLength of 118,342",
    ),
    "a data: URI that is not base64": (
        lambda tree: tree["buffers"][0].update(uri="data:application/octet-stream;base64,A"),
        "glTF buffer 0 is a data: URI that is not valid base64",
    ),
    "a data: URI without base64": (
        lambda tree: tree["buffers"][0].update(uri="data:text/plain,hello"),
        "glTF buffer 0 is a data: URI without base64 data",
    ),
}


@pytest.mark.parametrize("change, says", BAD_GLBS.values(), ids=BAD_GLBS)
def test_bad_glb_strides_and_data_uris_say_what_is_wrong(tmp_path, change, says):
    path = duck(tmp_path, change)
    with pytest.raises(LoadError) as caught:
        load(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: ") and says in text, text
    assert "AssertionError" not in text and "\n" not in text


def test_a_bad_stride_on_the_command_line_is_one_line(tmp_path):
    path = duck(tmp_path, _stride(10**6))
    result = orbitview(path, "--screenshot", tmp_path / "out.png", timeout=TIMEOUT)
    assert result.returncode == 2, result.stderr
    assert "byteStride of 1000000" in one_error_line(result)


# --- library warnings -------------------------------------------------------------------------
def _huge_circle(path: Path) -> Path:
    path.write_text(
        "0\nSECTION\n2\nENTITIES\n0\nCIRCLE\n8\n0\n10\n0.0\n20\n0.0\n30\n0.0\n40\n1e300\n"
        "0\nENDSEC\n0\nEOF\n"
    )
    return path


def test_numpy_warnings_of_a_dxf_never_reach_stderr_raw(tmp_path):
    dxf = _huge_circle(tmp_path / "circle.dxf")
    result = orbitview(dxf, "--screenshot", tmp_path / "out.png", timeout=TIMEOUT)
    assert result.returncode == 2, result.stderr
    assert "Warning" not in one_error_line(result)
    debug = orbitview(dxf, "--screenshot", tmp_path / "out.png", "--debug", timeout=TIMEOUT)
    assert "Traceback" in debug.stderr  # --debug shows the traceback, and what warned
    raw = [line for line in debug.stderr.splitlines() if "RuntimeWarning" in line]
    # (the oldest numpy and trimesh CI allows fail before anything overflows: no warning)
    assert all("warned meanwhile: RuntimeWarning" in line for line in raw), raw
    if np.lib.NumpyVersion(np.__version__) >= "2.0.0":
        assert "warned meanwhile: RuntimeWarning: overflow encountered" in debug.stderr


def test_warnings_of_a_load_that_succeeds_are_one_of_its_warnings(monkeypatch):
    real = loader.framing

    def warning_framing(*args, **kwargs):
        for _ in range(3):
            warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        return real(*args, **kwargs)

    monkeypatch.setattr(loader, "framing", warning_framing)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing may escape the load
        model = load(DATA / "teapot.stl")
    assert model.warnings == [
        "while it was read: overflow encountered in multiply (and 2 more warnings)"
    ]


# --- glTF files whose geometry is not what trimesh reads: Draco, garbage vertices ----------------
def tiny_gltf(path: Path, positions: list, indices: list, **change) -> Path:
    """A .gltf of one triangle primitive, its buffer a data: URI; `change` is merged into
    the POSITION accessor (None drops a key), `primitive` into the primitive."""
    import base64

    vertices = np.array(positions, np.float32).tobytes()
    blob = vertices + np.array(indices, np.uint16).tobytes()
    accessor = {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"}
    accessor |= {"min": [0, 0, 0], "max": [1, 1, 0]}
    primitive = {"attributes": {"POSITION": 0}, "indices": 1} | change.pop("primitive", {})
    accessor = {k: v for k, v in (accessor | change.pop("accessor", {})).items() if v is not None}
    tree = {
        "asset": {"version": "2.0"},
        "buffers": [
            {
                "byteLength": len(blob),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
            }
        ],
        "bufferViews": [
            {"buffer": 0, "byteLength": len(vertices)},
            {"buffer": 0, "byteOffset": len(vertices), "byteLength": 2 * len(indices)},
        ],
        "accessors": [
            accessor,
            {"bufferView": 1, "componentType": 5123, "count": len(indices), "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [primitive]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
        **change,
    }
    path.write_text(json.dumps(tree))
    return path


TRIANGLE = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def test_a_draco_compressed_gltf_names_the_extension_and_what_to_do(tmp_path):
    draco = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    path = tiny_gltf(
        tmp_path / "draco.gltf",
        TRIANGLE,
        [0, 1, 2],
        accessor={"bufferView": None},  # the geometry is in the compressed view only
        primitive={"extensions": draco},
        extensionsUsed=["KHR_draco_mesh_compression"],
        extensionsRequired=["KHR_draco_mesh_compression"],
    )
    with pytest.raises(LoadError, match=r"compressed with Draco \(KHR_draco_mesh_compression\)"):
        load(path)
    result = orbitview(path, "--screenshot", tmp_path / "out.png")
    assert result.returncode == 2
    assert result.stderr == (
        f"orbitview: error: {path}: its meshes are compressed with Draco "
        "(KHR_draco_mesh_compression), which orbitview does not decode (decompress it first: "
        "import it into Blender and export it again as glTF with Compression off)\n"
    )
    assert not (tmp_path / "out.png").exists()


@pytest.mark.egl
def test_a_gltf_vertex_outside_its_declared_bounds_is_left_out_and_said(tmp_path):
    """One good triangle beside one whose vertex is at 2e9: framing all of it shrank the
    good one to nothing, a blank picture and no word."""
    path = tiny_gltf(tmp_path / "garbage.gltf", [*TRIANGLE, [2e9, 2e9, 2e9]], [0, 1, 2, 1, 3, 2])
    model = load(path)
    assert model.triangle_count == 1
    assert np.ptp(model.bounds, axis=0).max() == pytest.approx(1.0)
    assert model.warnings == [
        "1 vertex outside the bounds its POSITION accessor declares (min [0, 0, 0], max "
        "[1, 1, 0]; up to 2e+09): 1 face using them left out, the rest framed"
    ]
    result = orbitview(path, "--screenshot", tmp_path / "out.png", "--size", "64x64")
    assert result.returncode == 0 and "1 face using them left out" in result.stderr
    from PIL import Image

    picture = np.asarray(Image.open(tmp_path / "out.png").convert("L")).astype(int)
    assert (np.abs(picture - np.median(picture, axis=1, keepdims=True)) > 30).mean() > 0.1
    inside = tiny_gltf(
        tmp_path / "rounded.gltf", [[0, 0, 0], [1.000001, 0, 0], [0, 1, 0]], [0, 1, 2]
    )
    assert load(inside).warnings == []  # float rounding of the declared bounds is no fault


@pytest.mark.egl
def test_a_picture_that_shows_nothing_says_so(tmp_path):
    """Without declared bounds to tell it apart, the 2e9 vertex is framed: the triangles
    are specks, the picture the background alone; it is written, and a warning says so."""
    path = tiny_gltf(
        tmp_path / "blank.gltf",
        [*TRIANGLE, [2e9, 2e9, 2e9]],
        [0, 1, 2, 1, 3, 2],
        accessor={"min": None, "max": None},
    )
    result = orbitview(path, "--screenshot", tmp_path / "out.png", "--size", "64x48")
    assert result.returncode == 0 and (tmp_path / "out.png").exists()
    assert f"orbitview: warning: {path}: the picture shows nothing of the model" in result.stderr
    seen = orbitview(DATA / "teapot.stl", "--screenshot", tmp_path / "t.png", "--size", "64x48")
    assert seen.returncode == 0 and "shows nothing" not in seen.stderr
