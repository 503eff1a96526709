"""Hostile and faulty input, each case run as a child process: how it ends, how long it
takes and how much memory it holds, printed as a markdown table.

    python benchmarks/faults.py                  # every case
    python benchmarks/faults.py --only zip-bomb  # one case (repeatable)

The inputs are made in a temporary folder from tests/data (a 3 GB zip bomb is written
through zlib a chunk at a time: this process never holds it). Peak memory is the child's
own maximum resident set (`os.wait4`); this process stays small, since Linux starts a
child's peak at the size of the process that forked it. The first line of stderr leaves
out progress bars and the temporary folder's name.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).parent
DATA = HERE.parent / "tests" / "data"
BUNNY = DATA / "bunny.ply"
BOMB_BYTES = 3 * 10**9  # what the zip bomb's model unpacks to
CHUNK = b" " * (1 << 20)  # XML whitespace: repeated bytes deflate about 1000 to 1

#: Writes a views file of N cameras, evenly spread on a sphere, each framing bunny.ply.
MAKE_VIEWS = textwrap.dedent("""
    import json, math, sys
    from pyglm import glm
    from orbitview import Camera, load
    count, out = int(sys.argv[1]), sys.argv[2]
    bounds = load(sys.argv[3]).bounds
    views = []
    for k in range(count):  # a Fibonacci sphere of directions
        height = 1 - 2 * (k + 0.5) / count
        turn = k * math.pi * (3 - math.sqrt(5))
        tilt = math.asin(height)
        q = glm.angleAxis(-tilt, glm.vec3(1, 0, 0)) * glm.angleAxis(turn, glm.vec3(0, 1, 0))
        views.append(Camera(orientation=q).fit(bounds).to_dict())
    with open(out, "w") as handle:
        json.dump(views, handle)
""")

#: Makes 100 OffscreenRenderers, each drawing once, and drops them without close(); prints
#: the resident set before, after the first, and after all (the finaliser should free them).
DROPPED_RENDERERS = textwrap.dedent("""
    import gc, resource, sys
    from pathlib import Path
    import orbitview
    from orbitview import OffscreenRenderer

    def resident():
        pages = int(Path("/proc/self/statm").read_text().split()[1])
        return pages * resource.getpagesize() / 2**20

    model = orbitview.load(sys.argv[1])
    before = resident()
    sizes = []
    for _ in range(100):
        renderer = OffscreenRenderer((256, 256))
        renderer.set_model(model)
        renderer.render()
        del renderer
        gc.collect()
        sizes.append(resident())
    print(
        f"resident set {before:.0f} MiB before, {sizes[0]:.0f} MiB after the first renderer, "
        f"{sizes[-1]:.0f} MiB after 100 (none closed)",
        file=sys.stderr,
    )
""")


@dataclass(frozen=True)
class Case:
    """One fault: `command(tmp)` makes its input in `tmp` and returns the command line."""

    name: str
    what: str
    expected: str
    command: Callable[[Path], list[str]]


@dataclass(frozen=True)
class Outcome:
    status: str
    seconds: float
    peak_mib: float
    first_line: str


def orbitview(*args: object) -> list[str]:
    return [sys.executable, "-m", "orbitview", *map(str, args)]


def gif_turntable(frames: int) -> Callable[[Path], list[str]]:
    return lambda tmp: orbitview(
        BUNNY, "--turntable", "--frames", frames, "--size", "1280x720", "--output", tmp / "x.gif"
    )


def zip_bomb(tmp: Path) -> list[str]:
    """A .3mf whose model unpacks to `BOMB_BYTES` of whitespace: a small archive."""
    path = tmp / "bomb.3mf"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as archive:
        archive.writestr(
            "[Content_Types].xml",
            '<?xml version="1.0"?><Types xmlns="http://schemas.openxmlformats.org/package/'
            '2006/content-types"><Default Extension="model" ContentType="application/'
            'vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>',
        )
        with archive.open("3D/3dmodel.model", "w", force_zip64=True) as member:
            member.write(b'<?xml version="1.0"?><model unit="millimeter">')
            for _ in range(BOMB_BYTES // len(CHUNK)):
                member.write(CHUNK)
            member.write(b"</model>")
    print(f"(zip bomb: {path.stat().st_size / 2**20:.1f} MiB archive)", file=sys.stderr)
    return orbitview(path, "--screenshot", tmp / "bomb.png")


def tour_of_views(count: int) -> Callable[[Path], list[str]]:
    def command(tmp: Path) -> list[str]:
        views = tmp / "views.json"
        subprocess.run([sys.executable, "-c", MAKE_VIEWS, str(count), views, BUNNY], check=True)
        return orbitview(BUNNY, "--tour", views, "--frames", 10, "--output", tmp / "tour.gif")

    return command


def far_vertex_stl(tmp: Path) -> list[str]:
    """teapot.stl (binary) with the first vertex's x at 7e20, as a flipped exponent bit
    would leave it."""
    import struct

    data = bytearray((DATA / "teapot.stl").read_bytes())
    struct.pack_into("<f", data, 84 + 12, 7e20)  # header, count, then the first normal
    path = tmp / "far_vertex.stl"
    path.write_bytes(data)
    return orbitview(path, "--screenshot", tmp / "far.png")


CASES = [
    Case("gif-400", "GIF turntable, 400 frames at 1280x720", "exit 0", gif_turntable(400)),
    Case(
        "gif-100",
        "GIF turntable, 100 frames at 1280x720",
        "exit 0, the same memory as gif-400",
        gif_turntable(100),
    ),
    Case(
        "zip-bomb",
        "3MF whose model unpacks to 3 GB",
        "exit 2 at once, little memory",
        zip_bomb,
    ),
    Case(
        "size-8192",
        "`--size 8192x8192 --screenshot` (the largest allowed)",
        "exit 0",
        lambda tmp: orbitview(BUNNY, "--size", "8192x8192", "--screenshot", tmp / "big.png"),
    ),
    Case(
        "size-16384",
        "`--size 16384x16384 --screenshot`",
        "exit 2 at once",
        lambda tmp: orbitview(BUNNY, "--size", "16384x16384", "--screenshot", tmp / "huge.png"),
    ),
    Case(
        "frames-10m",
        "`--turntable --frames 10000000`",
        "exit 2 at once",
        lambda tmp: orbitview(
            BUNNY, "--turntable", "--frames", 10_000_000, "--output", tmp / "x.gif"
        ),
    ),
    Case(
        "tour-10k",
        "`--tour` of a 10,000-view file, 10 frames (GIF, 1280x720)",
        "exit 0",
        tour_of_views(10_000),
    ),
    Case(
        "renderers-100",
        "100 OffscreenRenderers dropped without close(), one process",
        "exit 0, memory back",
        lambda tmp: [sys.executable, "-c", DROPPED_RENDERERS, str(BUNNY)],
    ),
    Case(
        "stl-7e20",
        "binary STL, one vertex at 7e20, `--screenshot`",
        "exit 0",
        far_vertex_stl,
    ),
]


def measure(command: list[str], tmp: Path, timeout: float) -> Outcome:
    """Run `command` in `tmp`; its exit, wall time, peak memory and first stderr line."""
    log = tmp / "stderr.txt"
    with open(log, "wb") as stderr:
        start = time.perf_counter()
        process = subprocess.Popen(
            command, cwd=tmp, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr
        )
        waited, usage = _wait(process, timeout)
        seconds = time.perf_counter() - start
    if waited is None:
        status = f"killed after {timeout:.0f} s"
    else:
        code = os.waitstatus_to_exitcode(waited)
        status = str(code) if code >= 0 else signal.Signals(-code).name
    text = log.read_text(errors="replace").replace(f"{tmp}{os.sep}", "")
    return Outcome(status, seconds, usage.ru_maxrss / 1024.0, first_line(text))


def _wait(process: subprocess.Popen, timeout: float) -> tuple[int | None, os.struct_rusage]:
    """(wait status or None if killed at `timeout`, the child's resource usage)."""
    deadline = time.monotonic() + timeout
    killed = False
    while True:
        pid, status, usage = os.wait4(process.pid, os.WNOHANG)
        if pid:
            process.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
            return (None if killed else status), usage
        if time.monotonic() > deadline and not killed:
            process.kill()
            killed = True
        time.sleep(0.02)


PROGRESS = re.compile(r"\|\s*\d+/\d+ \[")  # a tqdm update: 'x.gif:  10%|#  | 40/400 [...'


def first_line(text: str) -> str:
    """The first non-empty line that is not a progress bar update."""
    for line in re.split(r"[\r\n]+", text):
        if line.strip() and not PROGRESS.search(line):
            return line.strip()
    return ""


def print_table(rows: list[tuple[Case, Outcome]]) -> None:
    print(
        "\n| case | expected | exit status | wall time | peak memory (max RSS) "
        "| first line of stderr |"
    )
    print("|---|---|---|---|---|---|")
    for case, out in rows:
        cells = [
            f"{case.name}: {case.what}",
            case.expected,
            out.status,
            f"{out.seconds:.2f} s",
            f"{out.peak_mib:.0f} MiB",
            out.first_line.replace("|", "\\|") or "(none)",
        ]
        print("| " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=[case.name for case in CASES], action="append")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds a case may take")
    args = parser.parse_args()
    chosen = [case for case in CASES if not args.only or case.name in args.only]
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    rows = []
    for case in chosen:
        with tempfile.TemporaryDirectory() as name:
            tmp = Path(name)
            outcome = measure(case.command(tmp), tmp, args.timeout)
        rows.append((case, outcome))
        print(  # progress: one case at a time
            f"{case.name}: {outcome.status}, {outcome.seconds:.1f} s, {outcome.peak_mib:.0f} MiB",
            file=sys.stderr,
        )
    print_table(rows)


if __name__ == "__main__":
    main()
