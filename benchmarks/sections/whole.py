"""The whole section: process start to PNG, beside f3d, pyrender and a naive path."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from sections.peers import f3d_command, has_modules
from sections.processes import interleaved_runs, script
from sections.shared import (
    SIZE,
    SMALL,
    SMALL_TIME_TARGET,
    TIME_TARGET,
    fmt,
    mesh_size,
    print_table,
    triangles_label,
    verdict,
)

NAIVE = textwrap.dedent("""
    import sys, numpy as np, trimesh, moderngl
    from PIL import Image
    mesh = trimesh.load(sys.argv[1], force="mesh")
    ctx = moderngl.create_standalone_context(backend="egl")
    prog = ctx.program(vertex_shader='''#version 330
    uniform float s; in vec3 p; in vec3 n; out vec3 v;
    void main(){ v = n; gl_Position = vec4(p * s, 1.0); }''',
    fragment_shader='''#version 330
    in vec3 v; out vec4 c; void main(){ c = vec4(vec3(abs(normalize(v).z)), 1.0); }''')
    v = (mesh.vertices - mesh.bounds.mean(axis=0)).astype("f4")
    data = np.hstack([v, mesh.vertex_normals.astype("f4")])
    vao = ctx.vertex_array(prog, [(ctx.buffer(data), "3f 3f", "p", "n")],
                           index_buffer=ctx.buffer(mesh.faces.astype("u4")))
    prog["s"] = 1.0 / float(np.abs(v).max())
    fbo = ctx.simple_framebuffer((1280, 720)); fbo.use(); fbo.clear()
    ctx.enable(moderngl.DEPTH_TEST)
    vao.render()
    Image.frombytes("RGB", fbo.size, fbo.read()).save(sys.argv[2])
""")


PYRENDER_SHOT = textwrap.dedent("""
    import os, sys; os.environ["PYOPENGL_PLATFORM"] = "egl"
    import numpy as np, trimesh, pyrender
    from PIL import Image
    mesh = trimesh.load(sys.argv[1], force="mesh")
    scene = pyrender.Scene.from_trimesh_scene(trimesh.Scene(mesh))
    pose = np.eye(4); pose[:3, 3] = mesh.bounds.mean(axis=0) + [0, 0, 2.5 * mesh.scale]
    scene.add(pyrender.PerspectiveCamera(yfov=np.pi / 4), pose=pose)
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
    color, _ = pyrender.OffscreenRenderer(1280, 720).render(scene)
    Image.fromarray(color).save(sys.argv[2])
""")


def whole_runs(
    meshes: list[Path], runs: int, peer: str, tmp: Path, small_peers_up_to: int = 1_000_000
) -> None:
    out = str(tmp / "out.png")
    have_f3d = has_modules(peer, "f3d")
    have_pyrender = has_modules(peer, "pyrender", "trimesh")
    header = ["mesh (kind, triangles, format)", "orbitview"]
    if have_f3d:
        header += ["f3d (python module)", "orbitview vs f3d"]
    if have_pyrender:
        header.append("pyrender")
    header.append("trimesh.load + moderngl")
    rows = []
    for mesh in meshes:
        small = mesh_size(mesh) <= small_peers_up_to  # the slow peers only on small meshes
        commands = {
            "ours": [
                sys.executable,
                "-m",
                "orbitview",
                str(mesh),
                "--screenshot",
                out,
                "--size",
                SIZE,
            ]
        }
        if have_f3d:
            commands["f3d"] = f3d_command(peer, tmp, mesh, out)
        if have_pyrender and small:
            commands["pyrender"] = [
                peer,
                script(tmp, "shot_with_pyrender.py", PYRENDER_SHOT),
                str(mesh),
                out,
            ]
        if small:
            commands["naive"] = [
                sys.executable,
                script(tmp, "shot_naive.py", NAIVE),
                str(mesh),
                out,
            ]
        result = interleaved_runs(commands, runs)
        row = [triangles_label(mesh), fmt(result["ours"], result.get("f3d"))]
        if have_f3d:
            target = SMALL_TIME_TARGET if mesh in SMALL else TIME_TARGET
            row += [fmt(result["f3d"]), verdict(result["ours"], result["f3d"], target)]
        if have_pyrender:
            row.append(fmt(result["pyrender"]) if "pyrender" in result else "(not run)")
        row.append(fmt(result["naive"]) if "naive" in result else "(not run)")
        rows.append(row)
        print(" | ".join(row), file=sys.stderr)  # progress: one mesh at a time
    print_table(
        f"Whole runs: process start to {SIZE} PNG, median of {runs}, the programs "
        "taking turns (pyrender and the naive path only up to "
        f"{small_peers_up_to:,} triangles)",
        header,
        rows,
    )
