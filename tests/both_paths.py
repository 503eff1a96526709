"""A check shared by the fast readers' tests: a file drawn as the fast path draws it and
as trimesh does."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from orbitview.io.files import read_file
from orbitview.io.loader import from_trimesh, load
from orbitview.mesh.model import Primitive


def assert_drawn_alike(path: Path) -> Primitive:
    """Both paths give the same primitives, bounds, offset and warnings."""
    fast = load(path)
    slow = from_trimesh(read_file(path), name=path.name, path=path)
    assert fast.warnings == slow.warnings
    np.testing.assert_array_equal(fast.bounds, slow.bounds)
    np.testing.assert_array_equal(fast.offset, slow.offset)
    assert len(fast.primitives) == len(slow.primitives) == 1
    a, b = fast.primitives[0], slow.primitives[0]
    assert (a.mode, a.base_color, a.solid) == (b.mode, b.base_color, b.solid)
    for field in ("positions", "indices", "colors", "uvs", "texture"):
        x, y = getattr(a, field), getattr(b, field)
        assert (x is None) == (y is None), field
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=field)
    assert (a.normals is None) == (b.normals is None)
    if a.normals is not None:
        np.testing.assert_allclose(a.normals, b.normals, atol=1e-6)
    return a


def loads_without_trimesh(path: Path) -> bool:
    """Whether loading `path` in a fresh process leaves trimesh unimported (a fast path)."""
    code = (
        "import sys; from orbitview.io.loader import load; "
        f"load({str(path)!r}); print('trimesh' in sys.modules)"
    )
    child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert child.returncode == 0, child.stderr
    return child.stdout.strip() == "False"


def assert_loads_as_trimesh_reads_it(path: Path, same_warnings: bool = False) -> None:
    """`load` gives trimesh's model (as many primitives, the same bounds; the same warnings
    if asked), or a one-line `LoadError` naming the file."""
    from orbitview.errors import LoadError

    try:
        model = load(path)
    except LoadError as error:
        assert str(error).startswith(f"{path}: ") and "\n" not in str(error)
        return
    slow = from_trimesh(read_file(path), name=path.name, path=path)
    if same_warnings:
        assert model.warnings == slow.warnings
    assert len(model.primitives) == len(slow.primitives)
    np.testing.assert_array_equal(model.bounds, slow.bounds)
