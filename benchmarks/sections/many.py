"""The many section: views per second of one renderer, beside pyrender's."""

from __future__ import annotations

import statistics
import subprocess
import sys
import textwrap
from pathlib import Path

from sections.peers import has_modules
from sections.processes import script, take_turns
from sections.shared import print_table

PYRENDER_MANY = textwrap.dedent("""
    import os, sys, time; os.environ["PYOPENGL_PLATFORM"] = "egl"
    import numpy as np, trimesh, pyrender
    mesh = trimesh.load(sys.argv[1], force="mesh"); n = int(sys.argv[2])
    scene = pyrender.Scene(); scene.add(pyrender.Mesh.from_trimesh(mesh))
    node = scene.add(pyrender.PerspectiveCamera(yfov=np.pi / 4), pose=np.eye(4))
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=np.eye(4))
    r = pyrender.OffscreenRenderer(512, 512); r.render(scene)
    t = time.perf_counter()
    for k in range(n):
        rot = trimesh.transformations.rotation_matrix(2 * np.pi * k / n, [0, 1, 0])
        move = trimesh.transformations.translation_matrix(
            mesh.bounds.mean(axis=0) + [0, 0, 2.5 * mesh.scale])
        scene.set_pose(node, rot @ move); r.render(scene)
    print(n / (time.perf_counter() - t))
""")


ORBITVIEW_MANY = textwrap.dedent("""
    import sys, time, math
    from pyglm import glm
    import orbitview
    from orbitview import Camera, OffscreenRenderer
    path, n, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if mode == "function":  # orbitview.render(path, camera) in a loop
        model = orbitview.load(path)
        draw = lambda camera: orbitview.render(path, camera, size=(512, 512))
    else:
        r = OffscreenRenderer((512, 512), antialias=mode)
        model = r.set_model(path); draw = r.render
    base = Camera().fit(model.bounds); draw(base)
    t = time.perf_counter()
    for k in range(n):
        draw(base.with_orientation(glm.angleAxis(2 * math.pi * k / n, glm.vec3(0, 1, 0))))
    print(n / (time.perf_counter() - t))
""")


def render_many(mesh: Path, views: int, peer: str, tmp: Path, rounds: int = 3) -> None:
    """Views per second, median of `rounds`, the renderers taking turns round by round
    (this machine's speed drifts by 30% within minutes)."""
    ours = script(tmp, "many_with_orbitview.py", ORBITVIEW_MANY)
    commands = {
        "orbitview OffscreenRenderer (2x2 supersampling)": [
            sys.executable,
            ours,
            str(mesh),
            str(views),
            "auto",
        ],
        "orbitview OffscreenRenderer, antialias='none'": [
            sys.executable,
            ours,
            str(mesh),
            str(views),
            "none",
        ],
        "orbitview.render(path, camera) in a loop (2x2 supersampling)": [
            sys.executable,
            ours,
            str(mesh),
            str(views),
            "function",
        ],
    }
    baseline = "pyrender OffscreenRenderer (4x MSAA)"
    if has_modules(peer, "pyrender"):
        commands[baseline] = [
            peer,
            script(tmp, "many_with_pyrender.py", PYRENDER_MANY),
            str(mesh),
            str(views),
        ]
    rates = take_turns(commands, rounds, lambda command: float(subprocess.check_output(command)))
    median = {label: statistics.median(values) for label, values in rates.items()}
    theirs = median.get(baseline)
    rows = [
        [label, f"{rate:.1f}", f"{rate / theirs:.2f}x pyrender" if theirs else ""]
        for label, rate in median.items()
    ]
    print_table(
        f"Render many: {views} views of {mesh.name} at 512x512, median of {rounds}",
        ["renderer", "views/s", "ratio"],
        rows,
    )
