"""The notebook widget in a real JupyterLab and headless Chromium (tests/notebooklab.py):
the time from running a cell to the first picture in the page, frames per second shown
during a scripted drag, and the time from a pointer move to the next frame.

Every time is the page's own (`performance.now()`): a MutationObserver finds the widget's
<img>, its `load` events are the frames shown, its `pointermove` events with a button
held the moves (a hover changes no picture).
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from sections.shared import HERE, print_table, triangles_label

sys.path.insert(0, str(HERE.parent / "tests"))
from notebooklab import JupyterLab, missing, notebook, wait_until

#: Watches for widget pictures that are not yet watched: each records its frames shown.
WATCH_JS = """
window.__ov = window.__ov || {loads: [], moves: [], first: null, t0: 0};
const watch = (img, fresh) => {
  if (img.__ov) return;
  img.__ov = true;
  img.addEventListener('load', () => {
    const t = performance.now();
    if (img.naturalWidth <= 1) return;
    __ov.loads.push(t);
    if (fresh && __ov.first === null) __ov.first = t - __ov.t0;
  });
  img.addEventListener('pointermove', (e) => {
    if (e.buttons) __ov.moves.push(performance.now());
  });
};
document.querySelectorAll('img.renderview-view').forEach((img) => watch(img, false));
if (!window.__ovObserver) {
  window.__ovObserver = new MutationObserver(() =>
    document.querySelectorAll('img.renderview-view').forEach((img) => watch(img, true)));
  window.__ovObserver.observe(document.body, {subtree: true, childList: true});
}
"""
RUN_CELL_JS = """
__ov.first = null; __ov.t0 = performance.now();
const panel = window.jupyterapp.shell.currentWidget;
panel.content.activeCellIndex = 1;
window.jupyterapp.commands.execute('notebook:run-cell');
"""


def notebook_frames(scan_1m: Path, runs: int, tmp: Path) -> None:
    lacking = missing()
    if lacking is not None:
        print(f"\n(notebook section skipped: {lacking})")
        return
    mesh_100k = tmp / "scan_100k.stl"
    _write_scan(mesh_100k, 100_000)
    folder = tmp / "lab"
    folder.mkdir()
    cells = [
        "import orbitview",
        "viewer = orbitview.show(PATH, inertia=False)",
    ]
    (folder / "bench.ipynb").write_text(json.dumps(notebook(cells)))
    lab = JupyterLab(folder)
    try:
        lab.open("bench.ipynb")
        lab.python("import orbitview")
        rows = []
        for mesh in (HERE.parent / "tests" / "data" / "bunny.ply", scan_1m):
            firsts = [_first_picture(lab, mesh) for _ in range(runs)]
            shot = statistics.median(_screenshot_seconds(mesh, tmp) for _ in range(runs))
            warm = statistics.median(firsts[1:]) if len(firsts) > 1 else firsts[0]
            rows.append(
                [
                    triangles_label(mesh),
                    f"{firsts[0]:.2f} s",
                    f"{warm:.2f} s",
                    f"{shot:.2f} s",
                    f"{warm / shot:.2f}x",
                ]
            )
        print_table(
            "Notebook: running the cell to the first picture in the page (JupyterLab, "
            "headless Chromium, kernel with orbitview imported)",
            ["mesh", "first run", f"median of runs 2-{runs}", "--screenshot", "ratio"],
            rows,
        )
        _first_picture(lab, scan_1m)
        fps = _drag_fps(lab)
        _first_picture(lab, mesh_100k)
        latencies = _latencies(lab)
        print_table(
            "Notebook: while dragging (frames as the page shows them)",
            ["mesh", "measure", "result"],
            [
                ["scan, 1M, STL", "frames/s shown, 3 s drag", f"{fps:.1f}"],
                [
                    "scan, 100k, STL",
                    "pointer move to next frame",
                    f"median {statistics.median(latencies):.0f} ms, "
                    f"worst {max(latencies):.0f} ms ({len(latencies)} moves)",
                ],
            ],
        )
    finally:
        lab.close()


def _write_scan(path: Path, triangles: int) -> None:
    sys.path.insert(0, str(HERE))
    from make_meshes import KINDS, write_binary_stl

    vertices, faces = KINDS["scan"](triangles)
    write_binary_stl(path, vertices, faces)


def _first_picture(lab: JupyterLab, mesh: Path) -> float:
    """Seconds from running the show cell to the first frame of its widget in the page;
    then waits until the widget's background work is done."""
    lab.python(f"PATH = {str(mesh)!r}")
    lab.js(WATCH_JS)
    lab.js(RUN_CELL_JS)
    first = lab.wait_for("return window.__ov.first", 300, f"{mesh.name}'s first picture")
    wait_until(
        lambda: lab.value("viewer.view.session.work is None or not viewer.view.session.work._jobs"),
        300,
        "the background work",
        every=0.25,
    )
    return first / 1000.0


def _drag_fps(lab: JupyterLab, seconds: float = 3.0) -> float:
    """Frames shown per second while the pointer drags across the widget."""
    from selenium.webdriver.common.action_chains import ActionChains

    element = lab.driver.find_elements("css selector", "img.renderview-view")[-1]
    steps = int(seconds / 0.02)
    chain = ActionChains(lab.driver, duration=0).move_to_element(element).click_and_hold()
    for i in range(steps):
        chain.move_by_offset(3 if (i // 50) % 2 == 0 else -3, 0).pause(0.02)
    before = lab.js("return window.__ov.loads.length")
    started = lab.js("return performance.now()")
    chain.release().perform()
    ended = lab.js("return performance.now()")
    shown = lab.js(f"return window.__ov.loads.slice({before}).filter(t => t <= {ended}).length")
    return shown / ((ended - started) / 1000.0)


def _latencies(lab: JupyterLab, moves: int = 20, apart: float = 0.6) -> list[float]:
    """Milliseconds from each of `moves` single pointer moves of a drag (the page's event),
    `apart` seconds apart (the frame at rest sent in between), to the next frame shown."""
    from selenium.webdriver.common.action_chains import ActionChains

    element = lab.driver.find_elements("css selector", "img.renderview-view")[-1]
    chain = ActionChains(lab.driver, duration=0).move_to_element(element).click_and_hold()
    chain.pause(apart)
    for i in range(moves):
        chain.move_by_offset(6 if i % 2 == 0 else -6, 0).pause(apart)
    count = lab.js("return window.__ov.moves.length")
    chain.release().perform()
    return lab.js(
        f"const moves = __ov.moves.slice({count});"
        "return moves.map(m => (__ov.loads.find(t => t > m) || NaN) - m)"
        ".filter(x => x === x);"
    )


def _screenshot_seconds(mesh: Path, tmp: Path) -> float:
    """`orbitview FILE --screenshot`, process start to file."""
    started = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "orbitview", str(mesh), "--screenshot", str(tmp / "shot.png")],
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - started
