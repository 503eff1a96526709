"""Files that used to load wrongly or silently: text in UTF-16 or with a byte-order mark,
models whose material or texture files are missing, libraries talking on stderr, and
messages that gave a command-line user a Python-only fix."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from commandline import orbitview

DATA = Path(__file__).parent / "data"


def pixels(png: Path) -> np.ndarray:
    return np.asarray(Image.open(png).convert("RGB")).astype(int)


@pytest.mark.parametrize(
    "encode",
    [
        lambda text: text.encode("utf-16"),  # with its BOM, in this machine's byte order
        lambda text: b"\xfe\xff" + text.encode("utf-16-be"),
        lambda text: b"\xef\xbb\xbf" + text.encode("utf-8"),
    ],
    ids=["utf-16", "utf-16-be", "utf-8-bom"],
)
def test_text_with_a_byte_order_mark_loads_like_plain_utf8(tmp_path, encode):
    shutil.copy(DATA / "box.mtl", tmp_path / "box.mtl")  # the material still applies
    (tmp_path / "box.obj").write_bytes(encode((DATA / "box.obj").read_text()))
    result = orbitview(str(tmp_path / "box.obj"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    plain = orbitview(str(DATA / "box.obj"), "--screenshot", str(tmp_path / "plain.png"))
    assert plain.returncode == 0
    assert np.abs(pixels(tmp_path / "out.png") - pixels(tmp_path / "plain.png")).max() <= 2


def test_an_ascii_stl_in_utf16_loads(tmp_path):
    cube = trimesh.load(DATA / "20mm-xyz-cube.stl")
    text = trimesh.exchange.stl.export_stl_ascii(cube)
    (tmp_path / "cube.stl").write_bytes(text.encode("utf-16"))
    result = orbitview(str(tmp_path / "cube.stl"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out.png").stat().st_size > 0


def test_bad_utf16_is_one_line_naming_the_offset(tmp_path):
    (tmp_path / "bad.obj").write_bytes(b"\xff\xfe" + "v 0 0 0\n".encode("utf-16-le") + b"\x00\xd8")
    result = orbitview(str(tmp_path / "bad.obj"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 2
    assert result.stderr == (
        f"orbitview: error: {tmp_path / 'bad.obj'}: starts as UTF-16 text but is not: a bad "
        "byte at offset 18 (the file is corrupt or not really .obj)\n"
    )


def test_an_obj_whose_material_file_is_missing_says_so(tmp_path):
    shutil.copy(DATA / "box.obj", tmp_path / "box.obj")
    result = orbitview(str(tmp_path / "box.obj"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 0, result.stderr
    assert result.stderr == (
        f"orbitview: warning: {tmp_path / 'box.obj'}: material or texture file 'box.mtl' "
        "not found; drawn without it\n"
    )


def test_an_obj_whose_texture_is_missing_says_so(tmp_path):
    shutil.copy(DATA / "box.obj", tmp_path / "box.obj")
    material = (DATA / "box.mtl").read_text() + "\nmap_Kd missing.png\n"
    (tmp_path / "box.mtl").write_text(material)
    result = orbitview(str(tmp_path / "box.obj"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 0, result.stderr
    assert "material or texture file 'missing.png' not found; drawn without it" in result.stderr
    assert len(result.stderr.splitlines()) == 1


def test_a_gltf_whose_image_is_missing_is_reported_once(tmp_path):
    source = DATA / "CesiumMilkTruck" / "glTF"
    for name in ("CesiumMilkTruck.gltf", "CesiumMilkTruck0.bin"):
        shutil.copy(source / name, tmp_path / name)
    result = orbitview(
        str(tmp_path / "CesiumMilkTruck.gltf"), "--screenshot", str(tmp_path / "out.png")
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines() == [
        f"orbitview: warning: {tmp_path / 'CesiumMilkTruck.gltf'}: texture image "
        "'CesiumMilkTruck.png' not found; drawn without it"
    ]


def production_3mf(path: Path, parts: int) -> None:
    """A 3MF whose objects are components in another model part (the production
    extension), with that part left out: trimesh logs a line per component."""
    import zipfile

    core = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
    production = "http://schemas.microsoft.com/3dmanufacturing/production/2015/06"
    objects = "".join(
        f'<object id="{100 + i}" type="model"><components><component objectid="{i + 1}" '
        f'p:path="/3D/Objects/part.model"/></components></object>'
        for i in range(parts)
    )
    items = "".join(f'<item objectid="{100 + i}"/>' for i in range(parts))
    model = (
        f'<?xml version="1.0" encoding="UTF-8"?><model unit="millimeter" xmlns="{core}" '
        f'xmlns:p="{production}" requiredextensions="p"><resources>{objects}</resources>'
        f"<build>{items}</build></model>"
    )
    relations = (
        '<?xml version="1.0" encoding="UTF-8"?><Relationships xmlns="http://schemas.'
        'openxmlformats.org/package/2006/relationships"><Relationship Target="/3D/3dmodel.'
        'model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/'
        '3dmodel"/></Relationships>'
    )
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("_rels/.rels", relations)
        archive.writestr("3D/3dmodel.model", model)


def test_what_a_reader_logs_reaches_the_user_as_one_line(tmp_path):
    production_3mf(tmp_path / "plate.3mf", parts=17)
    result = orbitview(str(tmp_path / "plate.3mf"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 2
    (line,) = result.stderr.splitlines()  # trimesh versions word the id differently
    assert re.fullmatch(
        rf"orbitview: error: {re.escape(str(tmp_path / 'plate.3mf'))}: contains no geometry to "
        r"draw \(the \.3mf reader says: id .{1,60} included but not defined! \(and 16 more "
        r"messages\)\)",
        line,
    ), line


def test_a_gltf_naming_a_file_outside_its_folder_says_why_and_what_to_do(tmp_path):
    source = DATA / "CesiumMilkTruck" / "glTF"
    (tmp_path / "model").mkdir()
    shutil.copy(source / "CesiumMilkTruck0.bin", tmp_path / "CesiumMilkTruck0.bin")
    text = (source / "CesiumMilkTruck.gltf").read_text()
    text = text.replace('"CesiumMilkTruck0.bin"', '"../CesiumMilkTruck0.bin"')
    (tmp_path / "model" / "truck.gltf").write_text(text)
    truck = tmp_path / "model" / "truck.gltf"
    result = orbitview(str(truck), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 2
    assert "it names '../CesiumMilkTruck0.bin', outside the model's folder" in result.stderr
    assert "copy the files it needs into its folder" in result.stderr
    assert "FilePathResolver" not in result.stderr  # a Python fix, no use on a command line
