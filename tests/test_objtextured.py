"""The textured OBJ fast path against trimesh: the bundled textured OBJ files, variants of
fuze.obj (materials, textures and normals present or not, line ends), and the files it must
leave to trimesh. Every file it reads is drawn as both paths draw it: `load` (the fast path)
and `from_trimesh(read_file(...))` (trimesh always)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from trimesh.visual.color import DEFAULT_COLOR

from both_paths import assert_drawn_alike, assert_loads_as_trimesh_reads_it, loads_without_trimesh
from orbitview.io import objtextured
from orbitview.io.files import read_file
from orbitview.io.loader import from_trimesh, load

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).parent.parent
FUZE_MTL = (DATA / "fuze.obj.mtl").read_text()


def fuze_variant(tmp_path: Path, obj=None, mtl=None, texture: bool = True) -> Path:
    """fuze.obj beside its MTL and texture, each changed by a function of its text (the
    MTL left out where `mtl` returns None, the texture where `texture` is False)."""
    text = (DATA / "fuze.obj").read_text()
    path = tmp_path / "fuze.obj"
    path.write_bytes((obj(text) if obj else text).encode())
    material = mtl(FUZE_MTL) if mtl else FUZE_MTL
    if material is not None:
        (tmp_path / "fuze.obj.mtl").write_text(material)
    if texture:
        shutil.copy(DATA / "fuze uv.jpg", tmp_path / "fuze uv.jpg")
    return path


# --- the bundled files ----------------------------------------------------------------------
#: Each bundled textured OBJ file, and whether the fast path reads it.
BUNDLED = [
    ("fuze.obj", True),  # MeshLab's: vn lines beside the v lines, f a/b/c, one texture
    ("box.obj", False),  # Blender's: quads, and two materials
]


@pytest.mark.parametrize("name, fast", BUNDLED, ids=[name for name, _ in BUNDLED])
def test_the_bundled_textured_obj_files_are_drawn_alike_both_ways(name, fast):
    path = DATA / name
    assert (objtextured.read_textured(path) is not None) == fast
    if not fast:  # two materials: two parts, both_paths compares one
        fast_model = load(path)
        slow = from_trimesh(read_file(path), name=path.name, path=path)
        assert len(fast_model.primitives) == len(slow.primitives)
        np.testing.assert_array_equal(fast_model.bounds, slow.bounds)
        return
    drawn = assert_drawn_alike(path)
    assert drawn.texture.shape == (1024, 1024, 4) and drawn.base_color == (255, 255, 255, 255)


def test_fuze_is_textured_and_read_without_trimesh():
    model = load(DATA / "fuze.obj")
    assert model.warnings == []
    (fuze,) = model.primitives
    assert fuze.texture is not None and fuze.uvs is not None
    assert loads_without_trimesh(DATA / "fuze.obj")


def test_trimeshs_default_colour_is_the_fast_paths():
    assert tuple(int(c) for c in DEFAULT_COLOR) == objtextured.TRIMESH_DEFAULT_COLOR


# --- variants of fuze.obj that the fast path reads ------------------------------------------
def _without_normals(text: str) -> str:
    """f a/b lines, no vn lines."""
    text = re.sub(r"^vn .*\n", "", text, flags=re.MULTILINE)
    return re.sub(r"(\d+/\d+)/\d+", r"\1", text)


READ_VARIANTS = {
    "as it is": {},
    "no texture file beside it": {"texture": False},
    "no MTL beside it": {"mtl": lambda mtl: None},
    "a Kd-only material": {"mtl": lambda mtl: mtl.replace("map_Kd fuze uv.jpg", "")},
    "a Kd colour to round": {
        "mtl": lambda mtl: mtl.replace("map_Kd fuze uv.jpg", "").replace(
            "Kd 1.000000 1.000000 1.000000", "Kd 0.2 0.45 1.7"
        )
    },
    "no Kd and no texture": {
        "mtl": lambda mtl: mtl.replace("map_Kd fuze uv.jpg", "").replace(
            "Kd 1.000000 1.000000 1.000000", ""
        )
    },
    "no vn lines, f a/b": {"obj": _without_normals},
    "UVW texture coordinates": {
        "obj": lambda text: re.sub(r"^(vt .*)$", r"\1 0.5", text, flags=re.M)
    },
    "CRLF line ends": {"obj": lambda text: text.replace("\n", "\r\n")},
    "object, group and smoothing lines": {
        "obj": lambda text: text.replace("usemtl", "o fuze\ng body\ns 1\nusemtl")
    },
    "a texture in a folder": {
        "mtl": lambda mtl: mtl.replace("map_Kd fuze uv.jpg", "map_Kd textures/fuze uv.jpg")
    },
}


@pytest.mark.parametrize("change", READ_VARIANTS.values(), ids=READ_VARIANTS)
def test_variants_of_fuze_take_the_fast_path_and_are_drawn_alike(tmp_path, change):
    path = fuze_variant(tmp_path, **change)
    assert objtextured.read_textured(path) is not None
    assert_drawn_alike(path)


def test_a_missing_texture_is_reported_as_trimeshs_path_reports_it(tmp_path):
    path = fuze_variant(tmp_path, texture=False)
    model = load(path)
    assert model.warnings == ["material or texture file 'fuze uv.jpg' not found; drawn without it"]
    assert model.primitives[0].texture is None


def test_a_kd_colour_is_the_base_colour(tmp_path):
    path = fuze_variant(tmp_path, **READ_VARIANTS["a Kd colour to round"])
    assert load(path).primitives[0].base_color == (51, 115, 255, 255)


# --- files left to trimesh --------------------------------------------------------------------
def _quad(text: str) -> str:
    return text.replace("f 1/1/1 6/2/6 2/3/2", "f 1/1/1 6/2/6 2/3/2 3/5/3", 1)


def _second_material(text: str) -> str:
    lines = text.split("\n")
    last_face = max(i for i, line in enumerate(lines) if line.startswith("f "))
    lines.insert(last_face - 10, "usemtl another")
    return "\n".join(lines)


LEFT_TO_TRIMESH = {
    "a polygon": {"obj": _quad},
    "two materials": {
        "obj": _second_material,
        "mtl": lambda mtl: mtl + "\nnewmtl another\nKd 1 0 0\n",
    },
    "negative indices": {"obj": lambda text: text.replace("f 1/1/1 ", "f -664/1/1 ", 1)},
    "a corner without a UV": {"obj": lambda text: text.replace("f 1/1/1 ", "f 1//1 ", 1)},
    "an index past the UVs": {"obj": lambda text: text.replace("f 1/1/1 ", "f 1/9999/1 ", 1)},
    "a line": {"obj": lambda text: text + "\nl 1 2\n"},
    "vertex colours": {
        "obj": lambda text: text.replace(
            "\nv 0.002047 -0.002871 0.004031", "\nv 0.002047 -0.002871 0.004031 1 0 0", 1
        )
    },
    "texture options": {"mtl": lambda mtl: mtl.replace("map_Kd ", "map_Kd -s 2 2 1 ")},
    "a malformed number": {"obj": lambda text: text.replace("v 0.002047", "v 0.00x047", 1)},
    "a malformed colour": {"mtl": lambda mtl: mtl.replace("Kd 1.000000", "Kd one")},
    "a texture outside the folder": {
        "mtl": lambda mtl: mtl.replace("map_Kd fuze uv.jpg", "map_Kd ../fuze uv.jpg")
    },
    "an image that is not one": {"mtl": lambda mtl: mtl.replace("fuze uv.jpg", "fuze.obj")},
}


@pytest.mark.parametrize("change", LEFT_TO_TRIMESH.values(), ids=LEFT_TO_TRIMESH)
def test_files_outside_the_common_case_are_left_to_trimesh(tmp_path, change):
    path = fuze_variant(tmp_path, **change)
    assert objtextured.read_textured(path) is None
    assert_loads_as_trimesh_reads_it(path, same_warnings=True)


def test_a_cut_or_garbled_file_never_raises(tmp_path):
    """Cuts and byte flips of fuze.obj: None or a mesh, never an exception."""
    text = (DATA / "fuze.obj").read_bytes()
    rng = np.random.default_rng(7)
    path = fuze_variant(tmp_path)
    for i in range(60):
        if i % 2:
            data = text[: int(rng.integers(1, len(text)))]
        else:
            data = bytearray(text)
            for where in rng.integers(0, len(text), 3):
                data[where] = int(rng.integers(0, 256))
        path.write_bytes(bytes(data))
        objtextured.read_textured(path)
