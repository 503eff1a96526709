"""Which way is up in a file: its format's rule, or what its exporter's comments say.

A model drawn on its side is the first thing a user notices. glTF is y-up by its spec and
3MF z-up by its; STL is z-up by the convention of the 3D-printing and CAD tools that write
it; COLLADA names its up axis in the file. OBJ and PLY have no rule, but the tool that
wrote them often signs the first lines, and some tools write z-up coordinates.
`--up` overrides all of this.
"""

from __future__ import annotations

import re
from pathlib import Path

from orbitview.errors import LoadError
from orbitview.io.paths import extension, read_head

#: Formats whose up axis is fixed by their spec or by the convention of every tool.
FORMAT_UP = {"stl": "z", "3mf": "z", "gltf": "y", "glb": "y"}
#: Exporters (as their names appear in the first lines of an OBJ or PLY) that write z-up.
Z_UP_EXPORTERS = re.compile(rb"FreeCAD|OpenSCAD", re.I)
#: Blender's PLY export keeps Blender's z-up (its OBJ export turns it y-up).
_BLENDER = re.compile(rb"Blender", re.I)
_COLLADA_UP = re.compile(rb"<up_axis>\s*([XYZ])_UP\s*</up_axis>", re.I)


def file_up_axis(path: Path) -> str:
    """ "y" or "z": the up axis that the file's format, or its own first lines, say."""
    ext = extension(path)
    if ext in FORMAT_UP:
        return FORMAT_UP[ext]
    if ext not in ("obj", "ply", "dae", "off"):
        return "y"
    try:
        head = read_head(path, 4096)
    except (OSError, LoadError):
        return "y"
    if ext == "dae":
        found = _COLLADA_UP.search(head)
        return "z" if found and found.group(1).upper() == b"Z" else "y"
    comments = b"\n".join(
        line for line in head.splitlines() if line.lstrip().startswith((b"#", b"comment"))
    )
    if Z_UP_EXPORTERS.search(comments) or (ext == "ply" and _BLENDER.search(comments)):
        return "z"
    return "y"
