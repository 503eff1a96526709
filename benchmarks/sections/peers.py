"""The peer programs a section runs beside orbitview: which of them the peer Python has,
and f3d (its Python module) rendering a file to a PNG."""

from __future__ import annotations

import subprocess
import textwrap
from pathlib import Path

from sections.processes import script

F3D = textwrap.dedent("""
    import sys, f3d
    engine = f3d.Engine.create_egl()
    engine.window.size = 1280, 720
    engine.scene.add(sys.argv[1])
    engine.window.render_to_image().save(sys.argv[2])
""")


def has_modules(python: str, *modules: str) -> bool:
    code = "import " + ", ".join(modules)
    return subprocess.run([python, "-c", code], capture_output=True).returncode == 0


def f3d_command(peer: str, tmp: Path, mesh: Path, out: str) -> list[str]:
    """f3d (its Python module, under `peer`) writing `mesh` to the PNG `out`."""
    return [peer, script(tmp, "shot_with_f3d.py", F3D), str(mesh), out]
