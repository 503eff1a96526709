"""Headless animation: turntables and SQUAD tours to MP4, GIF and PNG frames."""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pyglm import glm

from imagecompare import difference_fraction
from orbitview.camera.camera import Camera
from orbitview.camera.paths import turntable_path
from orbitview.camera.rotation import slerp
from orbitview.camera.snapping import rotation_angle
from orbitview.camera.tour import CameraPath
from orbitview.camera.views import standard_orientation
from orbitview.io.loader import load
from orbitview.io.video import output_kind

DATA = Path(__file__).parent / "data"


def orbitview(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orbitview", *args],
        capture_output=True,
        text=True,
        timeout=300,
        **kwargs,
    )


#: Runs `python ARGS` with SIGINT's default disposition. A signal ignored in a parent stays
#: ignored across fork and exec, and Python started with SIGINT ignored installs no
#: KeyboardInterrupt handler: where pytest runs with SIGINT ignored (under nohup, on some CI
#: runners) the orbitview under test would ignore the tests' Ctrl-C and they would wait out
#: their timeouts. Reset in a wrapper that execs, not in a preexec_fn: that is unsafe once
#: this process has threads (llvmpipe's, from the session's EGL context).
DEFAULT_SIGINT = (
    "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
    "os.execv(sys.executable, [sys.executable, *sys.argv[1:]])"
)


def _proc_stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state, ppid, pgrp, ...), or
    None for a process that is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    return text[text.rindex(")") + 2 :].split()


def alive(pid: int) -> bool:
    """Whether `pid` runs (a zombie, ended and not yet reaped, does not)."""
    fields = _proc_stat(pid)
    return fields is not None and fields[0] != "Z"


def group_members(pgid: int) -> list[int]:
    """The live processes of process group `pgid`."""
    members = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _proc_stat(int(entry.name))
            if fields is not None and fields[0] != "Z" and int(fields[2]) == pgid:
                members.append(int(entry.name))
    return members


def ignores_sigint(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False
    ignored = next(line for line in status.splitlines() if line.startswith("SigIgn:"))
    return bool(int(ignored.split()[1], 16) & (1 << (signal.SIGINT - 1)))


@contextlib.contextmanager
def interruptible(*args: str) -> Iterator[subprocess.Popen]:
    """`orbitview ARGS`, running, in a process group of its own (as a terminal's foreground
    job) and with Ctrl-C's default handling (`DEFAULT_SIGINT`). Whatever is left of its
    group afterwards, pass or fail, is killed: no 100,000-frame export goes on."""
    process = subprocess.Popen(
        [sys.executable, "-c", DEFAULT_SIGINT, "-m", "orbitview", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        yield process
    finally:
        for pid in group_members(process.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        process.communicate()


def wait_until(
    ready: Callable[[], object], process: subprocess.Popen, what: str, timeout: float = 120.0
) -> None:
    """Poll `ready` until it is true; fail if `process` ends first or `timeout` passes."""
    deadline = time.monotonic() + timeout
    while not ready():
        if process.poll() is not None:
            pytest.fail(
                f"orbitview ended (status {process.returncode}) before {what}:\n"
                f"{process.stderr.read()}"
            )
        if time.monotonic() > deadline:
            pytest.fail(f"not {what} after {timeout:.0f} s")
        time.sleep(0.05)


def tour_views() -> list[Camera]:
    base = Camera(distance=4.0)
    return [
        base.with_orientation(standard_orientation("front")),
        Camera(target=(0.1, 0, 0), distance=3.0, orientation=standard_orientation("iso")),
        base.with_orientation(standard_orientation("top")),
        Camera(target=(0, -0.1, 0), distance=5.0, orientation=standard_orientation("left")),
    ]


def angular_speeds(orientations: np.ndarray, dt: float) -> np.ndarray:
    """Finite-difference angular speed between consecutive (w, x, y, z) rows."""
    dots = np.abs(np.sum(orientations[1:] * orientations[:-1], axis=1)).clip(0, 1)
    return 2 * np.arccos(dots) / dt


def test_output_kinds():
    assert output_kind(Path("a.mp4")) == "mp4"
    assert output_kind(Path("a.GIF")) == "gif"
    assert output_kind(Path("f_%04d.png")) == "png"


def test_turntable_is_a_uniform_seamless_loop():
    start = Camera(orientation=standard_orientation("iso"))
    path = turntable_path(start, up="y")
    frames = 36
    cameras = path.cameras(path.frame_fractions(frames))
    steps = [
        rotation_angle(a.orientation, b.orientation)
        for a, b in zip(cameras, [*cameras[1:], cameras[0]], strict=False)
    ]
    # Every step, including last -> first, turns by the same 10 degrees.
    np.testing.assert_allclose(steps, math.radians(360 / frames), atol=2e-4)
    up_in_eye = [c.orientation * glm.vec3(0, 1, 0) for c in cameras]
    assert all(glm.length(u - up_in_eye[0]) < 1e-5 for u in up_in_eye)  # about the up axis


def test_tour_velocity_is_continuous_at_keys_but_piecewise_slerp_jumps():
    views = tour_views()
    path = CameraPath(views)
    per_segment = 200
    us = np.linspace(0, 1, per_segment * 3 + 1)
    squad = path.sample(us)[0]
    keys = [v.orientation for v in views]
    piecewise = []
    for u in us:
        i = min(int(u * 3), 2)
        q = slerp(keys[i], keys[i + 1], u * 3 - i)
        piecewise.append([q.w, q.x, q.y, q.z])
    dt = us[1] - us[0]
    for name, samples, continuous in (
        ("squad", squad, True),
        ("slerp", np.array(piecewise), False),
    ):
        speed = angular_speeds(samples, dt)
        jumps = [
            abs(speed[k * per_segment] - speed[k * per_segment - 1]) / speed.mean() for k in (1, 2)
        ]
        if continuous:
            assert max(jumps) < 0.02, (name, jumps)
        else:
            assert max(jumps) > 0.2, (name, jumps)


@pytest.mark.egl
def test_tour_frame_at_each_knot_equals_a_still_render(fresh):
    from orbitview.gl.sequence import render_path

    fresh.resize((160, 120))
    fresh.set_model(load(DATA / "fandisk.obj"))
    views = [v.fit(fresh.model.bounds) if i % 2 == 0 else v for i, v in enumerate(tour_views())]
    views = [
        Camera(target=v.target, distance=max(v.distance, 3.0), orientation=v.orientation)
        for v in views
    ]
    path = CameraPath(views)
    frames = 3 * 4 + 1  # knots at frames 0, 4, 8, 12
    rendered = list(render_path(fresh, path, frames))
    for key, frame in zip(views, rendered[::4], strict=False):
        assert difference_fraction(frame, fresh.render(key)) < 0.001


@pytest.mark.egl
def test_mp4_decodes_with_the_expected_frames_and_size(tmp_path):
    import imageio.v2 as imageio

    out = tmp_path / "spin.mp4"
    result = orbitview(
        str(DATA / "teapot.stl"),
        "--turntable",
        "--frames",
        "24",
        "--output",
        str(out),
        "--size",
        "160x120",
    )
    assert result.returncode == 0, result.stderr
    reader = imageio.get_reader(str(out), format="FFMPEG")
    assert reader.count_frames() == 24
    assert reader.get_data(0).shape == (120, 160, 3)
    assert "24/24" in result.stderr  # the progress bar ran to the end
    assert not list(tmp_path.glob(".*partial*"))


@pytest.mark.egl
def test_gif_holds_the_rendered_frames_looping_at_the_frame_rate(tmp_path):
    spin = [str(DATA / "fandisk.obj"), "--turntable", "--frames", "12", "--size", "96x72"]
    spin += ["--view", "iso"]
    gif = tmp_path / "spin.gif"
    result = orbitview(*spin, "--fps", "10", "--output", str(gif))
    assert result.returncode == 0, result.stderr
    assert "12/12" in result.stderr and not list(tmp_path.glob(".*partial*"))
    result = orbitview(*spin, "--output", str(tmp_path / "f_%02d.png"))  # the same cameras
    assert result.returncode == 0, result.stderr
    with Image.open(gif) as image:
        assert image.n_frames == 12 and image.size == (96, 72) and image.info["loop"] == 0
        frames = []
        for index in range(image.n_frames):
            image.seek(index)
            assert image.info["duration"] == 100  # ms: 10 frames a second
            frames.append(np.asarray(image.convert("RGB")))
    for index, frame in enumerate(frames):
        png = np.asarray(Image.open(tmp_path / f"f_{index:02d}.png").convert("RGB"))
        # 255 colours of its own per frame: close to the render, not equal to the bit.
        assert difference_fraction(frame, png) < 0.005, index
        assert np.abs(frame.astype(int) - png).mean() < 2.0, index


#: Writes N frames of a 320x240 turntable of MESH to OUT as a GIF (24 rendered frames over
#: and over, from a generator) and prints how far the peak memory rose above what was in
#: use before: the resident set (Pillow's images are outside Python's allocator), then
#: Python's own allocations (tracemalloc).
GIF_MEMORY = """
import resource, sys, tracemalloc
from pathlib import Path
from orbitview import Camera, OffscreenRenderer
from orbitview.camera.paths import turntable_path
from orbitview.gl.sequence import render_path
from orbitview.io.video import write_frames
frames, mesh, out = int(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
renderer = OffscreenRenderer((320, 240))
path = turntable_path(Camera().fit(renderer.set_model(mesh).bounds))
rendered = list(render_path(renderer, path, 24))
page = resource.getpagesize()
in_use = int(Path("/proc/self/statm").read_text().split()[1]) * page
tracemalloc.start()
write_frames((rendered[k % 24] for k in range(frames)), out, 30, frames)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(max(peak - in_use, 0), tracemalloc.get_traced_memory()[1])
"""


@pytest.mark.egl
@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="reads /proc/self/statm")
def test_gif_memory_does_not_grow_with_the_frame_count(tmp_path):
    def growth(frames: int) -> tuple[int, int]:
        out = tmp_path / f"spin{frames}.gif"
        result = subprocess.run(
            [sys.executable, "-c", GIF_MEMORY, str(frames), str(DATA / "bunny.ply"), str(out)],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert result.returncode == 0, result.stderr
        with Image.open(out) as gif:
            assert gif.n_frames == frames
        resident, python = result.stdout.split()
        return int(resident), int(python)

    (resident_50, python_50), (resident_300, python_300) = growth(50), growth(300)
    # Holding the frames, 250 more would take 250 x 77 KB quantized (Pillow's own writer
    # grew by 45 MB here, Python's allocations by 53%); streamed, neither grows.
    assert resident_300 <= resident_50 + 16 * 2**20, (resident_50, resident_300)
    assert python_300 <= 1.3 * python_50, (python_50, python_300)


@pytest.mark.egl
def test_png_pattern_writes_numbered_frames(tmp_path):
    result = orbitview(
        str(DATA / "Duck.glb"),
        "--turntable",
        "--frames",
        "5",
        "--output",
        str(tmp_path / "f_%03d.png"),
        "--size",
        "64x48",
    )
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.glob("f_*.png")) == [f"f_{i:03d}.png" for i in range(5)]


@pytest.mark.egl
def test_tour_from_a_views_file(tmp_path, fresh):
    from orbitview.io.bookmarks import write_views

    bounds = load(DATA / "bunny.ply").bounds
    views = tmp_path / "views.json"
    write_views(views, [view.fit(bounds, aspect=64 / 48) for view in tour_views()])
    out = tmp_path / "tour_%02d.png"
    result = orbitview(
        str(DATA / "bunny.ply"),
        "--tour",
        str(views),
        "--frames",
        "7",
        "--output",
        str(out),
        "--size",
        "64x48",
        "--loop",
    )
    assert result.returncode == 0, result.stderr
    frames = [
        np.asarray(Image.open(path).convert("RGB")) for path in sorted(tmp_path.glob("tour_*.png"))
    ]
    assert len(frames) == 7
    fresh.resize((64, 48))
    empty = fresh.render(Camera()).astype(int)  # no model: the background alone
    for frame in frames:  # the bunny is in every frame, not a dot or off screen
        assert (np.abs(frame.astype(int) - empty).max(axis=2) > 24).mean() > 0.05
    assert all(np.abs(a.astype(int) - b).max() > 24 for a, b in itertools.pairwise(frames))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--turntable"], "need --output"),
        (["--turntable", "--output", "x.avi"], "cannot write video as '.avi'"),
        (["--output", "x.gif"], "x.gif: --output writes a video: it needs --turntable or --tour"),
        (["--tour", "missing.json", "--output", "x.mp4"], "cannot read the views file"),
    ],
)
def test_video_usage_errors(tmp_path, args, message):
    result = orbitview(str(DATA / "teapot.stl"), *args, cwd=tmp_path)
    assert result.returncode == 2 and message in result.stderr


@pytest.mark.egl
@pytest.mark.parametrize(
    ("suffix", "stop", "status"),
    [
        pytest.param("mp4", signal.SIGINT, 130, id="mp4-ctrl-c"),
        pytest.param("gif", signal.SIGINT, 130, id="gif-ctrl-c"),
        pytest.param("gif", signal.SIGTERM, 143, id="gif-sigterm"),
    ],
)
def test_an_interrupted_export_leaves_no_broken_video(tmp_path, suffix, stop, status):
    out = tmp_path / f"long.{suffix}"
    with interruptible(
        str(DATA / "bunny.ply"),
        "--turntable",
        "--frames",
        "100000",
        "--output",
        str(out),
        "--size",
        "320x240",
    ) as process:
        # The temporary file has frames in it: the export loop is running.
        wait_until(
            lambda: any(p.stat().st_size > 0 for p in tmp_path.glob(".*partial*")),
            process,
            "writing the video (its temporary file)",
        )
        process.send_signal(stop)
        _, stderr = process.communicate(timeout=60)
    assert process.returncode == status, stderr
    assert not out.exists() and not list(tmp_path.glob(".*partial*"))


@pytest.mark.egl
def test_ctrl_c_keeps_the_png_frames_written_and_says_how_many(tmp_path):
    with interruptible(
        str(DATA / "bunny.ply"),
        "--turntable",
        "--frames",
        "100000",
        "--output",
        str(tmp_path / "f_%06d.png"),
        "--size",
        "64x48",
    ) as process:
        wait_until(
            lambda: len(list(tmp_path.glob("f_*.png"))) >= 3, process, "writing frames (3 PNGs)"
        )
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    written = len(list(tmp_path.glob("f_*.png")))
    assert written >= 3 and not list(tmp_path.glob(".*partial*"))
    assert f"interrupted after {written:,} of 100,000 frames; those stay" in stderr


@pytest.mark.egl
def test_render_many_views_of_a_folder(tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    for name in ("teapot.stl", "Duck.glb", "malformed.obj"):
        (meshes / name).write_bytes((DATA / name).read_bytes())
    out = tmp_path / "thumbs"
    result = orbitview(
        "render", str(meshes), "--views", "3", "--out", str(out), "--size", "64x64", "--jobs", "2"
    )
    assert result.returncode == 2  # one file was bad
    assert len(list(out.glob("*.png"))) == 6
    assert "malformed.obj" in result.stderr
    assert "rendered 6 views of 2 meshes" in result.stderr and "; 1 file skipped" in result.stderr


def test_render_uses_a_worker_per_core_by_default(monkeypatch):
    from orbitview.dataset import batch

    monkeypatch.setattr(batch.os, "sched_getaffinity", lambda _: {0, 1})
    assert [batch.default_jobs(n) for n in (1, 2, 6)] == [1, 2, 2]
    monkeypatch.setattr(batch.os, "sched_getaffinity", lambda _: set(range(64)))
    assert batch.default_jobs(100) == batch.MAX_DEFAULT_JOBS
    monkeypatch.delattr(batch.os, "sched_getaffinity")
    monkeypatch.setattr(batch.os, "cpu_count", lambda: None)
    assert batch.default_jobs(5) == 1


@pytest.mark.egl
def test_python_render_api_returns_an_image(data_dir):
    import orbitview

    image = orbitview.render(data_dir / "teapot.stl", size=(64, 48))
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8 and image.std() > 5


def test_mp4_without_its_writer_says_what_to_install(monkeypatch):
    from orbitview.errors import OrbitviewError
    from orbitview.io.video import check_writer

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # as if not installed
    with pytest.raises(OrbitviewError, match=r"needs the packages imageio and imageio-ffmpeg"):
        check_writer(Path("spin.mp4"))
    assert check_writer(Path("spin.gif")) == "gif"  # Pillow writes GIFs, always there


@pytest.mark.egl
def test_tour_skips_the_empty_slots_the_window_writes(tmp_path):
    import json

    views = tmp_path / "views.json"
    cameras = [v.to_dict() for v in tour_views()[:2]]
    views.write_text(json.dumps([None, cameras[0], None, cameras[1]]))
    result = orbitview(
        str(DATA / "teapot.stl"),
        "--tour",
        str(views),
        "--frames",
        "3",
        "--output",
        str(tmp_path / "t_%d.png"),
        "--size",
        "48x32",
    )
    assert result.returncode == 0, result.stderr
    views.write_text("[null, null]")
    result = orbitview(
        str(DATA / "teapot.stl"),
        "--tour",
        str(views),
        "--frames",
        "3",
        "--output",
        str(tmp_path / "t_%d.png"),
        "--size",
        "48x32",
    )
    assert result.returncode == 2 and "only empty slots" in result.stderr


def test_batch_output_names_never_collide():
    from orbitview.dataset.sources import unique_labels

    labels = unique_labels(
        [
            Path("a/part.stl"),
            Path("a/part.obj"),
            Path("b/x.ply"),
            Path("c/x.ply"),
            Path("y.off"),
            Path("y.off"),
            Path("z.glb"),
        ]
    )
    assert len(set(labels)) == len(labels) and labels[-1] == "z"


@pytest.mark.parametrize("up", ["y", "z"])
def test_render_views_ring_the_up_axis_at_the_elevation(up):
    from orbitview.dataset.jobs import ring_orientations

    axis = {"y": 1, "z": 2}[up]
    eyes = [np.array(glm.inverse(q) * glm.vec3(0, 0, 1)) for q in ring_orientations(6, 25.0, up)]
    for eye in eyes:  # every eye above the model by 25 degrees
        assert np.degrees(np.arcsin(eye[axis])) == pytest.approx(25.0, abs=1e-4)
    flat = [np.delete(eye, axis) for eye in eyes]
    turns = [
        np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
        for a, b in zip(flat, flat[1:] + flat[:1], strict=False)
    ]
    assert turns == pytest.approx([60.0] * 6, abs=1e-3)  # evenly around it


@pytest.mark.egl
def test_ctrl_c_twice_stops_a_render_with_worker_processes(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group, workers too, and impatient
    users press it twice: the workers ignore it, the parent ends them, and nothing hangs
    or goes on rendering queued meshes."""
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    for k in range(6):
        (meshes / f"bunny{k}.ply").write_bytes((DATA / "bunny.ply").read_bytes())
    out = tmp_path / "thumbs"
    with interruptible(
        "render",
        str(meshes),
        "--views",
        "400",
        "--out",
        str(out),
        "--size",
        "128x128",
        "--jobs",
        "2",
    ) as process:
        workers: list[int] = []

        def rendering() -> bool:  # views are being written, and both workers ignore Ctrl-C
            workers[:] = [pid for pid in group_members(process.pid) if pid != process.pid]
            return (
                len(workers) >= 2
                and all(map(ignores_sigint, workers))
                and bool(list(out.glob("*.png")))
            )

        wait_until(rendering, process, "rendering views with 2 workers")
        os.killpg(process.pid, signal.SIGINT)
        # The second press comes while the parent is stopping: once it has ended a worker
        # (or already ended itself).
        wait_until(
            lambda: process.poll() is not None or not all(map(alive, workers)),
            process,
            "stopping the workers",
            timeout=60,
        )
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        # 130 from the parent's KeyboardInterrupt, or killed by SIGINT itself where the
        # second press found Python finishing, its handler gone (a shell's $? is 130 too).
        assert process.returncode in (130, -signal.SIGINT), stderr
        assert not any(map(alive, workers)) and not group_members(process.pid)
    written = len(list(out.glob("*.png")))
    assert written < 2 * 400  # the meshes still queued were not rendered


def test_render_usage_errors_name_the_render_help_and_the_folder(tmp_path):
    result = orbitview("render", str(tmp_path))
    assert result.returncode == 2 and "(see orbitview render --help)" in result.stderr
    result = orbitview("render", str(tmp_path), "--out", str(tmp_path / "thumbs"))
    assert result.returncode == 2
    assert f"no mesh files found in {tmp_path} (looked for the extensions " in result.stderr


@pytest.mark.egl
def test_render_thumbnails_on_a_solid_background(tmp_path):
    out = tmp_path / "thumbs"
    result = orbitview(
        "render",
        str(DATA / "teapot.stl"),
        "--views",
        "2",
        "--out",
        str(out),
        "--size",
        "48x32",
        "--background",
        "white",
        "--jobs",
        "1",
    )
    assert result.returncode == 0, result.stderr
    for path in sorted(out.glob("*.png")):
        image = np.asarray(Image.open(path).convert("RGB"))
        assert (image[0] == 255).all() and (image[-1] == 255).all()  # white, not the gradient
        assert (image.min(axis=2) < 200).mean() > 0.05  # and the teapot on it


def test_a_turntable_at_an_elevation_frames_the_box_in_every_frame():
    import math

    import numpy as np
    from pyglm import glm

    from orbitview.camera.camera import Camera
    from orbitview.camera.paths import turntable_path
    from orbitview.camera.trackball import turntable_angles
    from orbitview.camera.views import standard_orientation

    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([8.0, 1.0, 1.0])  # a long bar
    start = Camera(orientation=standard_orientation("front")).fit((lo, hi), 16 / 9)
    path = turntable_path(start, "y", (lo, hi), 16 / 9, elevation_deg=30.0)
    cameras = path.cameras(np.linspace(0.0, 1.0, 24, endpoint=False))
    assert math.degrees(turntable_angles(cameras[0].orientation)[1]) == pytest.approx(30.0)
    for camera in cameras:
        clip = camera.projection_matrix(16 / 9, *camera.clip_planes(4.2))
        for corner in np.array(np.meshgrid(*zip(lo, hi, strict=False))).reshape(3, -1).T:
            p = clip * camera.view_matrix() * glm.vec4(*corner, 1.0)
            assert abs(p.x / p.w) <= 1.0 and abs(p.y / p.w) <= 1.0


def box_mean(image: np.ndarray, k: int = 4) -> np.ndarray:
    """Each k x k block's mean colour (sliding): what the eye averages dithering into."""
    sums = np.cumsum(np.cumsum(np.pad(image.astype(float), ((1, 0), (1, 0), (0, 0))), 0), 1)
    return (sums[k:, k:] - sums[:-k, k:] - sums[k:, :-k] + sums[:-k, :-k]) / (k * k)


@pytest.mark.egl
def test_a_gif_turntable_of_a_shaded_model_does_not_band(tmp_path):
    """The duck's yellow ramps in 255 colours: banded, its averages were 2 units off (and
    up to 57 in places); dithered where the palette does not hold them, under 1.4."""
    spin = [str(DATA / "Duck.glb"), "--turntable", "--frames", "3", "--size", "320x240"]
    gif = tmp_path / "duck.gif"
    assert orbitview(*spin, "--output", gif).returncode == 0
    assert orbitview(*spin, "--output", tmp_path / "f_%d.png").returncode == 0
    with Image.open(gif) as image:
        for index in range(3):
            image.seek(index)
            frame = np.asarray(image.convert("RGB")).astype(int)
            png = np.asarray(Image.open(tmp_path / f"f_{index}.png").convert("RGB")).astype(int)
            duck = ((png[..., 0] - png[..., 2]) > 40)[:-3, :-3]  # the yellow and orange
            off = np.abs(box_mean(frame) - box_mean(png)).max(axis=2)
            assert off[duck].mean() < 1.4 and off[duck].max() < 30, index
            assert off[~duck].mean() < 0.1, index  # the background: exact, not dithered
