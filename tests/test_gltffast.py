"""The glTF fast path against trimesh: the bundled glTF files, variants of the duck (node
transforms, colours, materials, layouts), and the files it must leave to trimesh. Every
file it reads is drawn as both paths draw it: `load` (the fast path) and
`from_trimesh(read_file(...))` (trimesh always)."""

from __future__ import annotations

import copy
import json
import struct
from pathlib import Path

import numpy as np
import pytest
from trimesh.visual.color import DEFAULT_COLOR

from both_paths import assert_drawn_alike, assert_loads_as_trimesh_reads_it, loads_without_trimesh
from orbitview.errors import LoadError
from orbitview.io import gltffast
from orbitview.io.files import read_file
from orbitview.io.loader import from_trimesh, load

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).parent.parent


def split_glb(path: Path) -> tuple[dict, bytes]:
    """(JSON, binary chunk) of a GLB."""
    data = path.read_bytes()
    (json_length,) = struct.unpack_from("<I", data, 12)
    tree = json.loads(data[20 : 20 + json_length])
    (bin_length,) = struct.unpack_from("<I", data, 20 + json_length)
    start = 28 + json_length
    return tree, data[start : start + bin_length]


def write_glb(path: Path, tree: dict, binary: bytes) -> Path:
    """A GLB of this JSON and binary chunk (both padded to 4 bytes)."""
    text = json.dumps(tree).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    if tree.get("buffers"):
        tree["buffers"][0]["byteLength"] = len(binary)
        text = json.dumps(tree).encode()
        text += b" " * (-len(text) % 4)
    chunks = struct.pack("<2I", len(text), 0x4E4F534A) + text
    chunks += struct.pack("<2I", len(binary), 0x004E4942) + binary
    path.write_bytes(struct.pack("<3I", 0x46546C67, 2, 12 + len(chunks)) + chunks)
    return path


def add_accessor(tree: dict, binary: bytes, array: np.ndarray, kind: str) -> tuple[int, bytes]:
    """Append `array` to the binary chunk behind a new view and accessor of `kind`."""
    binary += b"\0" * (-len(binary) % 4)
    codes = {"f4": 5126, "u1": 5121, "u2": 5123, "u4": 5125}
    tree["bufferViews"].append({"buffer": 0, "byteOffset": len(binary), "byteLength": array.nbytes})
    tree["accessors"].append(
        {
            "bufferView": len(tree["bufferViews"]) - 1,
            "componentType": codes[array.dtype.str[1:]],
            "count": len(array),
            "type": kind,
        }
    )
    return len(tree["accessors"]) - 1, binary + array.tobytes()


def duck_variant(tmp_path: Path, change) -> Path:
    tree, binary = split_glb(DATA / "Duck.glb")
    binary = change(tree, binary) or binary
    return write_glb(tmp_path / "variant.glb", tree, binary)


# --- the bundled files ----------------------------------------------------------------------
#: Each bundled glTF file, and whether the fast path reads it.
BUNDLED = [
    ("Duck.glb", True),  # one textured mesh under a scaled node, beside a camera
    ("BoxTextured.glb", True),  # a textured box under a rotated node
    ("BoxTextured-embedded.gltf", True),  # the same, its buffer and image data: URIs
    ("cubevc.glb", True),  # float RGB vertex colours, no material
    ("monkey.glb", True),  # no material: the default colour
    ("nested.glb", False),  # three meshes in a chain of nodes: trimesh orders the parts
]


@pytest.mark.parametrize("name, fast", BUNDLED, ids=[name for name, _ in BUNDLED])
def test_the_bundled_gltf_files_are_drawn_alike_both_ways(name, fast):
    path = DATA / name
    assert (gltffast.read_simple(path) is not None) == fast
    if name == "nested.glb":  # three parts: both_paths compares one
        fast_model = load(path)
        slow = from_trimesh(read_file(path), name=path.name, path=path)
        assert len(fast_model.primitives) == len(slow.primitives) == 3
        np.testing.assert_array_equal(fast_model.bounds, slow.bounds)
        return
    drawn = assert_drawn_alike(path)
    textured = name.startswith(("Duck", "BoxTextured"))
    assert (drawn.texture is not None) == textured
    assert (drawn.colors is not None) == (name == "cubevc.glb")


def test_the_duck_is_textured_upright_and_read_without_trimesh():
    """The duck's texture, its UVs with v up, its y-up axis; trimesh is not imported."""
    model = load(DATA / "Duck.glb")
    assert model.up == "y" and model.warnings == []
    (duck,) = model.primitives
    assert duck.texture.shape == (512, 512, 4) and duck.base_color == (255, 255, 255, 255)
    size = model.bounds[1] - model.bounds[0]
    assert size[1] > size[2]  # the duck stands on y
    assert loads_without_trimesh(DATA / "Duck.glb")


def test_trimeshs_default_colour_is_the_fast_paths():
    assert tuple(int(c) for c in DEFAULT_COLOR) == gltffast.TRIMESH_DEFAULT_COLOR


# --- variants of the duck that the fast path reads -----------------------------------------
def _nodes(*nodes):
    """The duck's mesh under a chain of nodes (the first one the scene's root)."""

    def change(tree, binary):
        chain = [dict(node) for node in nodes]
        for i, node in enumerate(chain[:-1]):
            node["children"] = [len(tree["nodes"]) + i + 1]
        chain[-1]["mesh"] = 0
        tree["scenes"][0]["nodes"] = [len(tree["nodes"])]
        for node in tree["nodes"]:
            node.pop("mesh", None)
        tree["nodes"].extend(chain)

    return change


def _material(**values):
    def change(tree, binary):
        pbr = tree["materials"][0]["pbrMetallicRoughness"]
        for key, value in values.items():
            if value is None:
                pbr.pop(key, None)
            else:
                pbr[key] = value

    return change


def _colours(dtype, width, material=False):
    def change(tree, binary):
        rng = np.random.default_rng(3)
        n = tree["accessors"][2]["count"]
        if dtype == "f4":
            colours = rng.uniform(-0.2, 1.2, (n, width)).astype(np.float32)
        else:
            colours = rng.integers(0, np.iinfo(dtype).max, (n, width)).astype(dtype)
        index, binary = add_accessor(tree, binary, colours, f"VEC{width}")
        primitive = tree["meshes"][0]["primitives"][0]
        primitive["attributes"]["COLOR_0"] = index
        if not material:
            primitive.pop("material")
        return binary

    return change


def _no_indices(tree, binary):
    """Triangles as the vertices come: the duck's first 300 vertices, unindexed."""
    primitive = tree["meshes"][0]["primitives"][0]
    del primitive["indices"]
    for name in ("POSITION", "NORMAL", "TEXCOORD_0"):
        tree["accessors"][primitive["attributes"][name]]["count"] = 300


def _quaternion(angle, axis):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return [*(np.sin(angle / 2) * axis).tolist(), float(np.cos(angle / 2))]


READ_VARIANTS = {
    "translated": _nodes({"translation": [1e3, -2.5, 7.0]}),
    "rotated": _nodes({"rotation": _quaternion(0.7, [1, 2, 3])}),
    "scaled": _nodes({"scale": [0.5, 2.0, 3.0]}),
    "mirrored": _nodes({"scale": [-1.0, 1.0, 1.0]}),
    "trs": _nodes(
        {"translation": [1, 2, 3], "rotation": _quaternion(2.0, [0, 1, 1]), "scale": [2, 2, 2]}
    ),
    "a chain of three": _nodes(
        {"rotation": _quaternion(0.3, [1, 0, 0])},
        {"translation": [0, 5, 0], "scale": [1, 1, 2]},
        {"matrix": [0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1]},
    ),
    "a nearly rigid chain": _nodes(
        {"rotation": [0.1, 0.2, 0.3, 0.9]},
        {"rotation": _quaternion(1.0, [1, 1, 0]), "translation": [1, 0, 0]},
        {"translation": [1e-9, 0, 0]},
    ),
    "a nearly rigid matrix (trimesh repairs it)": _nodes(
        {"translation": [0, 1, 0]},
        {"matrix": [1, 1e-7, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 3, 0, 0, 1]},
    ),
    "an unnormalized quaternion": _nodes({"rotation": [0.0, 0.0, 2.0, 2.0]}),
    "a root with the mesh": _nodes({"translation": [1e-9, 0, 0]}),
    "a base colour factor": _material(baseColorFactor=[0.9, 0.5, 1.7, 0.8]),
    "a factor and no texture": _material(
        baseColorFactor=[0.2, 0.4, 0.6, 1.0], baseColorTexture=None
    ),
    "neither factor nor texture": _material(baseColorTexture=None),
    "float rgb colours": _colours("f4", 3),
    "float rgba colours": _colours("f4", 4),
    "8-bit colours": _colours("u1", 4),
    "colours beside a material": _colours("f4", 3, material=True),
    "no indices": _no_indices,
}


@pytest.mark.parametrize("change", READ_VARIANTS.values(), ids=READ_VARIANTS)
def test_variants_of_the_duck_take_the_fast_path_and_are_drawn_alike(tmp_path, change):
    path = duck_variant(tmp_path, change)
    assert gltffast.read_simple(path) is not None
    assert_drawn_alike(path)


def test_a_gltf_with_its_buffer_and_image_in_files_beside_it(tmp_path):
    tree, binary = split_glb(DATA / "Duck.glb")
    image_view = tree["bufferViews"][tree["images"][0].pop("bufferView")]
    start = image_view["byteOffset"]
    (tmp_path / "duck.png").write_bytes(binary[start : start + image_view["byteLength"]])
    tree["images"][0]["uri"] = "duck.png"
    (tmp_path / "duck.bin").write_bytes(binary)
    tree["buffers"][0]["uri"] = "duck.bin"
    path = tmp_path / "duck.gltf"
    path.write_text(json.dumps(tree))
    assert gltffast.read_simple(path) is not None
    drawn = assert_drawn_alike(path)
    assert drawn.texture.shape == (512, 512, 4)


# --- files left to trimesh, or refused -------------------------------------------------------
def _require_draco(tree, binary):
    tree["extensionsRequired"] = tree["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    tree["meshes"][0]["primitives"][0]["extensions"] = {
        "KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}
    }


def _accessor_past_its_buffer(tree, binary):
    tree["accessors"][2]["count"] = 10**6


def _strided_past_its_view(tree, binary):
    tree["accessors"][2]["byteOffset"] = tree["bufferViews"][1]["byteLength"] - 4


LEFT_TO_TRIMESH = {
    # trimesh 5.0 (the floor) and its newest releases make 8-bit colours of them differently:
    "16-bit colours": _colours("u2", 3),
    "draco required": _require_draco,
    "an accessor past its buffer": _accessor_past_its_buffer,
    "a strided accessor past its view": _strided_past_its_view,
    "sparse": lambda tree, binary: tree["accessors"][2].update(sparse={"count": 1}),
    "points": lambda tree, binary: tree["meshes"][0]["primitives"][0].update(mode=0),
    "two primitives": lambda tree, binary: tree["meshes"][0]["primitives"].append(
        copy.deepcopy(tree["meshes"][0]["primitives"][0])
    ),
    "two instances": lambda tree, binary: tree["nodes"][1].update(mesh=0),
    "a texCoord of 1": _material(baseColorTexture={"index": 0, "texCoord": 1}),
    "a texture index past the textures": _material(baseColorTexture={"index": 5}),
    "a webp texture": lambda tree, binary: tree["textures"][0].update(
        extensions={"EXT_texture_webp": {"source": 0}}
    ),
    "an image that is not one": lambda tree, binary: (
        binary[:102040] + b"\0" * 16302 + binary[102040 + 16302 :]
    ),
    "a bad alphaMode": lambda tree, binary: tree["materials"][0].update(alphaMode="SHINY"),
    "a cycle of nodes": lambda tree, binary: tree["nodes"][2].update(children=[0]),
    "a NaN transform": _nodes({"translation": [float("nan"), 0, 0]}),
}


@pytest.mark.parametrize("change", LEFT_TO_TRIMESH.values(), ids=LEFT_TO_TRIMESH)
def test_files_outside_the_common_case_are_left_to_trimesh(tmp_path, change):
    path = duck_variant(tmp_path, change)
    assert gltffast.read_simple(path) is None
    assert_loads_as_trimesh_reads_it(path)


def test_a_truncated_glb_is_refused_with_one_line(tmp_path):
    data = (DATA / "Duck.glb").read_bytes()
    for cut in (10, 30, 2000, len(data) // 2, len(data) - 3):
        path = tmp_path / "cut.glb"
        path.write_bytes(data[:cut])
        assert gltffast.read_simple(path) is None
        with pytest.raises(LoadError) as caught:
            load(path)
        assert str(caught.value).startswith(f"{path}: ") and "\n" not in str(caught.value)


def test_a_gltf_whose_buffer_file_is_missing_is_refused_with_one_line(tmp_path):
    tree = json.loads((DATA / "BoxTextured-embedded.gltf").read_text())
    tree["buffers"][0]["uri"] = "missing.bin"
    path = tmp_path / "box.gltf"
    path.write_text(json.dumps(tree))
    assert gltffast.read_simple(path) is None
    with pytest.raises(LoadError, match=r"missing\.bin") as caught:
        load(path)
    assert "\n" not in str(caught.value)


def test_a_gltf_whose_image_is_missing_is_left_to_trimesh(tmp_path):
    """trimesh draws it untextured, with the header check's warning."""
    tree = json.loads((DATA / "BoxTextured-embedded.gltf").read_text())
    tree["images"][0] = {"uri": "missing.png"}
    path = tmp_path / "box.gltf"
    path.write_text(json.dumps(tree))
    assert gltffast.read_simple(path) is None
    model = load(path)
    assert any("missing.png" in warning for warning in model.warnings)


def test_a_buffer_given_as_base64_that_is_not_is_left_to_trimesh(tmp_path):
    tree = json.loads((DATA / "BoxTextured-embedded.gltf").read_text())
    uri = tree["buffers"][0]["uri"]
    tree["buffers"][0]["uri"] = uri[:60] + "!" + uri[61:-8]
    path = tmp_path / "box.gltf"
    path.write_text(json.dumps(tree))
    assert gltffast.read_simple(path) is None
    assert_loads_as_trimesh_reads_it(path)
