"""The first section: process start to the window's first picture, beside f3d's run to
a PNG."""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

from sections.peers import f3d_command, has_modules
from sections.processes import start_xvfb, timed_run
from sections.shared import FIRST_PICTURE_TARGET, mesh_size, print_table, triangles_label


def first_pictures(meshes: list[Path], runs: int, peer: str, tmp: Path) -> None:
    """Seconds from starting `orbitview FILE` in a window to the first picture of the
    model, and to its refined picture (crease normals), beside f3d writing the PNG."""
    import shutil

    if not shutil.which("Xvfb"):
        print("\n(first pictures: skipped, needs Xvfb)")
        return
    xvfb, env = start_xvfb(":78")
    have_f3d = has_modules(peer, "f3d")
    rows = []
    try:
        time.sleep(1.0)
        for mesh in meshes:
            firsts, refined, theirs = [], [], []
            for _ in range(runs):
                first, done = _first_picture(mesh, env, tmp)
                firsts.append(first)
                refined.append(done)
                if have_f3d:
                    theirs.append(timed_run(f3d_command(peer, tmp, mesh, str(tmp / "f3d.png")))[0])
            first, done = statistics.median(firsts), statistics.median(refined)
            row = [triangles_label(mesh), f"{first:.2f} s", f"{done:.2f} s"]
            if theirs:
                f3d = statistics.median(theirs)
                ratio = first / f3d
                big = mesh_size(mesh) >= 3_000_000  # the target is for big meshes
                lost = " (**loses**)" if big and ratio > FIRST_PICTURE_TARGET else ""
                row += [f"{f3d:.2f} s", f"{ratio:.2f}x{lost}"]
            rows.append(row)
            print(" | ".join(row), file=sys.stderr)
    finally:
        xvfb.terminate()
    print_table(
        f"Window: process start to the first picture of the model, median of {runs}",
        [
            "mesh",
            "first picture",
            "refined (crease normals, reduced detail)",
            "f3d: process start to PNG",
            f"first picture vs f3d (target at 4M: <= {FIRST_PICTURE_TARGET}x)",
        ],
        rows,
    )


def _first_picture(mesh: Path, env: dict, tmp: Path) -> tuple[float, float]:
    """(first picture, all background work done), in seconds from the start."""
    log = tmp / f"{mesh.stem}.first"
    log.unlink(missing_ok=True)
    start = time.monotonic()
    app = subprocess.Popen(
        [sys.executable, "-m", "orbitview", str(mesh), "--size", "1280x720"],
        env={**env, "ORBITVIEW_FRAME_LOG": str(log)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    first = done = float("nan")
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            rows = [line.split() for line in log.read_text().splitlines()] if log.exists() else []
            names = [r[1] for r in rows]
            if "model" in names and first != first:
                after = names.index("model")
                frame = next((r for r in rows[after:] if r[1] in ("rest", "moving")), None)
                if frame is not None:
                    first = float(frame[0]) - start
            if first == first and "solids" in names:
                done = float(rows[names.index("solids")][0]) - start
                break
            time.sleep(0.05)
    finally:
        app.terminate()
        app.wait(timeout=30)
    return first, done
