"""Every file of the shared mesh collection loads as its MANIFEST.tsv expects."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from orbitview.errors import LoadError
from orbitview.io.loader import load

DATA = Path(__file__).parent / "data"
RENAMED = {
    "numpy-stl/tests/stl_tests/dos.stl": "dos_crlf.stl",
    "assimp/glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf": "BoxTextured-embedded.gltf",
    "draco/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf": "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf",
}
#: The manifest allows a viewer that draws lines to render this 2D drawing; orbitview does.
RENDERS_ANYWAY = {"trimesh/2D/wrench.dxf"}

with open(DATA / "SHARED_MANIFEST.tsv", newline="") as handle:
    ROWS = list(csv.DictReader(handle, delimiter="\t"))


def local_copy(manifest_path: str) -> Path:
    return DATA / RENAMED.get(manifest_path, Path(manifest_path).name)


@pytest.mark.parametrize("row", ROWS, ids=[r["file"] for r in ROWS])
def test_file_loads_as_the_manifest_expects(row):
    path = local_copy(row["file"])
    assert path.exists(), f"{path} is missing from tests/data"
    if row["expected"] == "render" or row["file"] in RENDERS_ANYWAY:
        model = load(path)
        assert model.primitives and model.radius > 0
    else:
        with pytest.raises(LoadError) as info:
            load(path)
        assert str(path) in str(info.value)


def test_every_manifest_row_is_covered():
    assert len(ROWS) == 29
