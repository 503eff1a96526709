"""The window section: frame times of the real window under Xvfb during a drag, and at
rest; then the same with the section plane on (K), an Alt+left drag moving it."""

from __future__ import annotations

import itertools
import statistics
import subprocess
import sys
import time
from pathlib import Path

from sections.processes import start_xvfb
from sections.shared import print_table


def window_frames(meshes: list[Path], tmp: Path) -> None:
    """Frame times in the real window under Xvfb while xdotool drags, and at rest."""
    import shutil

    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        print("\n(window: skipped, needs Xvfb and xdotool)")
        return
    xvfb, env = start_xvfb(":77")
    rows = []
    try:
        time.sleep(1.0)
        for mesh in meshes:
            rows.append([mesh.name, *_drag_in_window(mesh, env, tmp)])
            rows.append([f"{mesh.name}, section", *_drag_in_window(mesh, env, tmp, True)])
    finally:
        xvfb.terminate()
    print_table(
        "Window at 1280x800 under Xvfb: a 3 s left drag, then rest ('section': the plane "
        "on, K, and an Alt+left drag moving it)",
        [
            "mesh",
            "reduced detail",
            "moving: frames/s (render + present)",
            "first full frame",
            "full frame at rest (back faces culled if closed)",
        ],
        rows,
    )


def _drag_in_window(mesh: Path, env: dict, tmp: Path, section: bool = False) -> list[str]:
    log = tmp / f"{mesh.stem}.frames"
    log.unlink(missing_ok=True)
    app = subprocess.Popen(
        [sys.executable, "-m", "orbitview", str(mesh), "--size", "1280x800", "--no-inertia"],
        env={**env, "ORBITVIEW_FRAME_LOG": str(log)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def lines() -> list[list[str]]:
        return [line.split() for line in log.read_text().splitlines()] if log.exists() else []

    try:
        deadline = time.monotonic() + 300
        # The drag starts when the background work is done: the reduced level of detail,
        # then the check for closed solids (whose back faces are culled from then on).
        while time.monotonic() < deadline and not {"reduced-detail", "solids"} <= {
            r[1] for r in lines()
        }:
            time.sleep(0.2)
        window = subprocess.check_output(
            ["xdotool", "search", "--sync", "--pid", str(app.pid)], env=env, text=True
        ).split()[0]
        # One xdotool process for the whole drag: 300 moves 10 ms apart (about 3 s).
        xdo = ["xdotool", "mousemove", "--window", window, "300", "300"]
        if section:  # the plane through the centre, then moved by Alt+drag
            xdo += ["key", "--window", window, "k", "sleep", "1", "keydown", "alt"]
        xdo += ["mousedown", "1"]
        for step in range(1, 301):
            xdo += [
                "mousemove",
                "--window",
                window,
                str(300 + step),
                str(300 + step // 3),
                "sleep",
                "0.01",
            ]
        xdo += ["mouseup", "1", *(["keyup", "alt"] if section else [])]
        subprocess.run(xdo, env=env, check=False)
        time.sleep(3.0)
    finally:
        app.terminate()
        app.wait(timeout=30)
    rows = lines()
    reduced = next((r[2] for r in rows if r[1] == "reduced-detail"), "none")
    # Each drawn frame logs its render ("moving"/"rest") then its present (render, copy to
    # the window, swap): pair them up.
    moving_present, rest_render = [], []
    shown = next((k for k, r in enumerate(rows) if r[1] == "model"), 0)
    rows = rows[shown:]  # from the first frame of the model on
    for previous, row in itertools.pairwise(rows):
        if row[1] == "present" and previous[1] == "moving":
            moving_present.append(float(row[2]))
        if previous[1] == "rest":
            rest_render.append(float(previous[3]))
    stamps = [float(r[0]) for r in rows if r[1] == "moving"]
    gaps = [b - a for a, b in itertools.pairwise(stamps) if b - a < 0.5]
    moving = "n/a"
    if moving_present and gaps:
        cost = statistics.median(moving_present)
        drawn = 1.0 / statistics.median(gaps)
        moving = f"{1.0 / cost:.0f} ({cost * 1000:.0f} ms a frame; {drawn:.0f} drawn/s)"
    return [
        f"{int(reduced):,} triangles" if reduced != "none" else reduced,
        moving,
        f"{rest_render[0] * 1000:.0f} ms" if rest_render else "n/a",
        f"{rest_render[-1] * 1000:.0f} ms" if rest_render else "n/a",
    ]
