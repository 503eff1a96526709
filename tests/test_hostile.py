"""Hostile input that used to hang: files a model names (materials, textures, buffers)
that are named pipes, and views files that are. Each runs the real command line in a
child process with a time limit, so a regression fails instead of hanging the suite."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from commandline import orbitview
from processes import children

DATA = Path(__file__).parent / "data"
pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")


def test_an_obj_whose_material_file_is_a_pipe_loads_without_it(tmp_path):
    shutil.copy(DATA / "box.obj", tmp_path / "box.obj")
    os.mkfifo(tmp_path / "box.mtl")
    result = orbitview(str(tmp_path / "box.obj"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 0, result.stderr
    assert "'box.mtl' is not a regular file" in result.stderr
    assert (tmp_path / "out.png").stat().st_size > 0


def test_an_obj_whose_texture_is_a_pipe_loads_without_it(tmp_path):
    shutil.copy(DATA / "box.obj", tmp_path / "box.obj")
    material = (DATA / "box.mtl").read_text() + "\nmap_Kd texture.png\n"
    (tmp_path / "box.mtl").write_text(material)
    os.mkfifo(tmp_path / "texture.png")
    result = orbitview(str(tmp_path / "box.obj"), "--screenshot", str(tmp_path / "out.png"))
    assert result.returncode == 0, result.stderr
    assert "'texture.png' is not a regular file" in result.stderr


def test_a_gltf_whose_image_is_a_pipe_loads_without_it(tmp_path):
    source = DATA / "CesiumMilkTruck" / "glTF"
    for name in ("CesiumMilkTruck.gltf", "CesiumMilkTruck0.bin"):
        shutil.copy(source / name, tmp_path / name)
    os.mkfifo(tmp_path / "CesiumMilkTruck.png")
    result = orbitview(
        str(tmp_path / "CesiumMilkTruck.gltf"), "--screenshot", str(tmp_path / "out.png")
    )
    assert result.returncode == 0, result.stderr
    assert "'CesiumMilkTruck.png' is not a regular file" in result.stderr


def test_a_tour_file_that_is_a_pipe_is_refused(tmp_path):
    os.mkfifo(tmp_path / "views.json")
    result = orbitview(
        str(DATA / "teapot.stl"),
        "--tour",
        str(tmp_path / "views.json"),
        "--output",
        str(tmp_path / "tour.gif"),
        "--frames",
        "4",
    )
    assert result.returncode == 2
    assert "views.json" in result.stderr and "not a regular file" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_bookmarks_file_that_is_a_pipe_is_reported_not_waited_on(tmp_path):
    # What the window does at start with --bookmarks FILE (it used to block there for ever).
    os.mkfifo(tmp_path / "views.json")
    code = (
        "import sys; from orbitview.io.bookmarks import BookmarkFile; "
        "kept = BookmarkFile(sys.argv[1]); print(kept.load(), kept.writable)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "views.json")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.stdout.split() == ["{}", "False"]
    assert "not a regular file" in result.stderr


def test_saving_a_bookmark_keeps_the_views_past_the_bookmark_slots(tmp_path, capsys):
    import json

    from orbitview.camera.camera import Camera
    from orbitview.io.bookmarks import BookmarkFile, read_views, write_views

    views_file = tmp_path / "tour.json"
    tour = [Camera(distance=float(k + 1)) for k in range(10_000)]
    write_views(views_file, tour)
    kept = BookmarkFile(views_file)
    bookmarks = kept.load()
    bookmarks[3] = Camera(distance=0.5)
    kept.save(bookmarks)
    views = read_views(views_file)
    assert len(views) == 10_000  # was cut down to the first 9
    assert views[2].distance == 0.5 and views[9].distance == 10.0 and views[-1].distance == 1e4
    assert len(json.loads(views_file.read_text())) == 10_000


@pytest.mark.parametrize(
    "text", ["[" * 100_000 + "]" * 100_000, '[{"distance": 1' + "0" * 401 + "}]"]
)
def test_views_files_that_would_crash_are_one_clear_error(tmp_path, text):
    from orbitview.errors import OrbitviewError
    from orbitview.io.bookmarks import read_views

    views_file = tmp_path / "views.json"
    views_file.write_text(text)
    with pytest.raises(OrbitviewError) as caught:
        read_views(views_file)
    assert "views file" in str(caught.value) or "not a camera" in str(caught.value)


def test_a_failed_image_write_leaves_the_old_file_and_no_partial_one(tmp_path, monkeypatch):
    import errno

    import numpy as np
    from PIL import Image

    from orbitview.io.image import save_png

    out = tmp_path / "out.png"
    save_png(np.full((4, 4, 3), 200, np.uint8), out)
    good = out.read_bytes()
    real_save = Image.Image.save

    def disk_full(self, fp, *args, **kwargs):
        real_save(self, fp, *args, **kwargs)  # some bytes reach the disk, then it is full
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", disk_full)
    with pytest.raises(OSError):
        save_png(np.zeros((64, 64, 3), np.uint8), out)
    assert out.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


@pytest.fixture
def tiny_disk(tmp_path):
    """A 16 kB tmpfs (needs root, as in CI); skipped where it cannot be mounted."""
    where = tmp_path / "tiny"
    where.mkdir()
    if (
        os.geteuid() != 0
        or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(where)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("needs root to mount a tiny tmpfs")
    yield where
    subprocess.run(["umount", str(where)], check=False)


@pytest.mark.parametrize("name", ["spin.mp4", "spin.gif"])
def test_a_video_on_a_full_disk_fails_with_one_line_and_leaves_no_file(tiny_disk, name):
    pytest.importorskip("imageio_ffmpeg")
    result = orbitview(
        str(DATA / "teapot.stl"),
        "--turntable",
        "--frames",
        "30",
        "--size",
        "320x240",
        "--output",
        str(tiny_disk / name),
    )
    assert result.returncode == 2, result.stderr
    assert "No space left on device" in result.stderr and "free some space" in result.stderr
    assert "wrote" not in result.stderr and "Traceback" not in result.stderr
    assert list(tiny_disk.iterdir()) == []


def test_sigterm_during_a_video_export_leaves_no_partial_file(tmp_path):
    import signal
    import time

    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "spin.mp4"
    child = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "orbitview",
            str(DATA / "teapot.stl"),
            "--turntable",
            "--frames",
            "100000",
            "--size",
            "64x48",
            "--output",
            str(out),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120

        def partial_with_frames() -> bool:  # the hidden file being written, with frames in it
            return any(p.stat().st_size > 0 for p in tmp_path.glob(".spin.*partial.mp4"))

        while not partial_with_frames():  # frames are arriving
            assert child.poll() is None, child.stderr.read()
            assert time.monotonic() < deadline, "the export never started"
            time.sleep(0.05)
        child.send_signal(signal.SIGTERM)
        _, err = child.communicate(timeout=60)
    finally:
        child.kill()
    assert child.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_render_workers_end_when_their_parent_is_killed(tmp_path):
    import contextlib
    import signal
    import time

    for k in range(4):
        shutil.copy(DATA / "teapot.stl", tmp_path / f"m{k}.stl")
    parent = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "orbitview",
            "render",
            str(tmp_path),
            "--views",
            "5000",
            "--size",
            "64x64",
            "--jobs",
            "2",
            "--out",
            str(tmp_path / "out"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while True:  # until both workers render
            workers = children(parent.pid)
            pngs = list((tmp_path / "out").glob("*.png")) if (tmp_path / "out").exists() else []
            if len(workers) >= 2 and pngs:
                break
            assert parent.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
        deadline = time.monotonic() + 60
        while any(Path(f"/proc/{w}").exists() for w in workers):
            assert time.monotonic() < deadline, "workers still running after the parent died"
            time.sleep(0.05)
    finally:  # nothing of the run may outlive the test, whatever it found
        parent.kill()
        for worker in workers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(worker, signal.SIGKILL)


def test_a_file_in_a_folder_that_cannot_be_entered_is_bad_input(tmp_path, monkeypatch):
    from orbitview.errors import LoadError
    from orbitview.io.files import check_path

    locked = tmp_path / "locked" / "part.stl"
    real_stat = Path.stat

    def no_entry(self, *args, **kwargs):  # what stat gives under a folder without x bit
        if self == locked:
            raise PermissionError(13, "Permission denied", str(self))
        return real_stat(self, *args, **kwargs)

    monkeypatch.setattr(Path, "stat", no_entry)
    with pytest.raises(LoadError, match="permission denied") as caught:
        check_path(locked)
    assert caught.value.exit_code == 2


@pytest.mark.parametrize(
    ("data", "named"),
    [
        ({"distanse": 2.0}, "distanse"),
        ({"distance": "2"}, "distance"),
        ({"distance": True}, "distance"),
        ({"target": [0, 0]}, "target"),
        ({"orientation": [1, 0, 0, "0"]}, "orientation"),
    ],
)
def test_camera_from_dict_refuses_unknown_keys_and_non_numbers(data, named):
    from orbitview.camera.camera import Camera

    with pytest.raises(ValueError, match=named):
        Camera.from_dict(data)


@pytest.mark.egl
@pytest.mark.parametrize(
    "text", ["[" * 100_000 + "]" * 100_000, '{"distance": 1' + "0" * 401 + "}"]
)
def test_pasting_a_hostile_camera_changes_nothing_and_says_so(egl_viewer, text, capsys):
    clipboard = [text]
    viewer = egl_viewer(clipboard=(lambda: clipboard[0], clipboard.append))
    before = viewer.camera
    viewer.run_command("paste camera")
    assert viewer.camera == before
    assert "the clipboard holds no camera" in capsys.readouterr().err


def _run_python(code: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """A fresh interpreter: GL crashes (segfaults) must fail the test, not end pytest."""
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout
    )


@pytest.mark.egl
def test_render_from_eight_threads_at_once_gives_the_same_pictures():
    result = _run_python(f"""
import threading, numpy as np, orbitview
bunny = {str(DATA / "bunny.ply")!r}
expected = {{v: orbitview.render(bunny, v, size=(96, 64)) for v in ("front", "iso")}}
failures = []
def work(k):
    try:
        for i in range(6):
            view = ("front", "iso")[(k + i) % 2]
            size = (96, 64)
            image = orbitview.render(bunny, view, size=size)
            if image.shape != (64, 96, 3) or not np.array_equal(image, expected[view]):
                failures.append((k, i, view, image.shape, int(image.max())))
    except Exception as error:
        failures.append((k, repr(error)))
threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
for t in threads: t.start()
for t in threads: t.join()
print("failures", failures)
""")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "failures []" in result.stdout, result.stdout


@pytest.mark.egl
def test_an_offscreen_renderer_refuses_other_threads_and_closed_use_clearly():
    result = _run_python(f"""
import threading, gc
from orbitview import OffscreenRenderer
r = OffscreenRenderer((32, 32)); r.set_model({str(DATA / "teapot.stl")!r}); r.render()
seen = []
def other():
    try: r.render()
    except RuntimeError as error: seen.append(str(error))
t = threading.Thread(target=other); t.start(); t.join()
print("other thread:", seen)
r.close(); r.close()
try: r.render()
except RuntimeError as error: print("closed:", error)
with OffscreenRenderer((32, 32)) as s: s.render("iso")
for k in range(30): OffscreenRenderer((256, 256)).render()  # never closed: collected
gc.collect(); print("ok")
""")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "thread that made it" in result.stdout
    assert "closed: this OffscreenRenderer is closed" in result.stdout
    assert result.stdout.strip().endswith("ok")


@pytest.mark.egl
def test_render_takes_a_view_name_or_says_what_a_camera_is():
    import orbitview

    iso = orbitview.render(DATA / "teapot.stl", "iso", size=(48, 32))
    assert iso.shape == (32, 48, 3) and iso.std() > 5
    with pytest.raises(ValueError, match="unknown view 'sideways'"):
        orbitview.render(DATA / "teapot.stl", "sideways", size=(48, 32))
    with pytest.raises(TypeError, match="camera must be an orbitview Camera"):
        orbitview.render(DATA / "teapot.stl", 42, size=(48, 32))


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (
            ["--turntable", "--frames", "99999999999999999999", "--output", "x.gif"],
            "--frames must be 1 to 108,000",
        ),
        (["--turntable", "--frames", "10000000", "--output", "x.gif"], "got 10,000,000"),
        (["--screenshot", "x.png", "--size", "16384x16384"], "1..8192 pixels a side"),
    ],
)
def test_absurd_sizes_and_frame_counts_are_refused_at_once(tmp_path, args, says):
    args = [str(tmp_path / a) if a.startswith("x.") else a for a in args]
    result = orbitview(str(DATA / "teapot.stl"), *args, timeout=60)
    assert result.returncode == 2 and says in result.stderr
    assert "internal error" not in result.stderr and not list(tmp_path.iterdir())


def test_a_text_file_with_a_flipped_byte_gets_the_real_reason(tmp_path):
    # with an encoding detector installed (Ray's requests brings charset_normalizer) trimesh
    # guesses another encoding and fails later: the reason given is the same
    data = (DATA / "box.obj").read_bytes()
    at = data.index(b"v 1.0") + 3
    (tmp_path / "flipped.obj").write_bytes(data[:at] + b"\xff" + data[at + 1 :])
    result = orbitview(str(tmp_path / "flipped.obj"), "--screenshot", str(tmp_path / "o.png"))
    assert result.returncode == 2
    assert f"is not valid UTF-8 text (the first bad byte is at offset {at}" in result.stderr
    assert "charset_normalizer" not in result.stderr


def zip_bomb(path: Path, unpacked_mib: int) -> None:
    """A 3MF whose model part is `unpacked_mib` MiB of spaces: it deflates a thousandfold."""
    import zipfile

    with (
        zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as archive,
        archive.open("3D/3dmodel.model", "w", force_zip64=True) as member,
    ):
        for _ in range(unpacked_mib):
            member.write(b" " * (1 << 20))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_a_zip_bomb_is_refused_from_its_directory_before_inflating(tmp_path):
    zip_bomb(tmp_path / "bomb.3mf", 256)
    args = [str(tmp_path / "bomb.3mf"), "--screenshot", str(tmp_path / "out.png")]
    script = (  # the command, then its own peak memory (VmHWM: this program's alone)
        "import re, sys\n"
        "from orbitview.cli.main import main\n"
        f"status = main({[*args, '--max-unpacked', '64M']!r})\n"
        "status_text = open('/proc/self/status').read()\n"
        "print(re.search(r'VmHWM:\\s*(\\d+)', status_text).group(1))\n"
        "sys.exit(status)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stderr == (
        f"orbitview: error: {tmp_path / 'bomb.3mf'}: unpacks to 268,435,456 bytes "
        f"({268435456 / (tmp_path / 'bomb.3mf').stat().st_size:,.0f} times its size), more "
        "than the limit of 67,108,864 (a zip bomb? if the archive is genuine, raise the "
        "limit with --max-unpacked SIZE, e.g. 8G)\n"
    )
    assert int(result.stdout) / 1024 < 200  # MiB (kB in /proc): nothing was inflated


def test_the_unpacked_size_limit_can_be_raised(tmp_path):
    zip_bomb(tmp_path / "bomb.3mf", 16)
    result = orbitview(
        str(tmp_path / "bomb.3mf"), "--screenshot", str(tmp_path / "out.png"),
        "--max-unpacked", "1G",
    )  # fmt: skip
    assert result.returncode == 2  # read, and found empty: not refused for its size
    assert "unpacks to" not in result.stderr
    assert result.stderr.startswith("orbitview: error: ")


@pytest.mark.parametrize(
    ("text", "size"),
    [("500M", 500 << 20), ("8G", 8 << 30), ("1.5GiB", 3 << 29), ("4096", 4096), ("0", None)],
)
def test_sizes_for_the_unpacked_limit(text, size):
    from orbitview.cli.options import parse_bytes

    assert parse_bytes(text) == size


@pytest.fixture
def read_only_folder(tmp_path):
    """A folder on a tmpfs remounted read-only (even root cannot write there), holding
    views.json with one saved view; skipped where it cannot be mounted."""
    where = tmp_path / "ro"
    where.mkdir()
    mount = ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(where)]
    if os.geteuid() != 0 or subprocess.run(mount, capture_output=True).returncode != 0:
        pytest.skip("needs root to mount a tmpfs")
    (where / "views.json").write_text(
        '[{"target": [0, 0, 0], "distance": 1, "orientation": [1, 0, 0, 0]}]\n'
    )
    subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True)
    yield where
    subprocess.run(["umount", str(where)], check=False)


def test_a_read_only_views_file_is_read_kept_and_never_replaced(
    egl_viewer, read_only_folder, capsys
):
    from orbitview.app.commands import COMMANDS

    views = read_only_folder / "views.json"
    before = views.read_bytes()
    viewer = egl_viewer(views_file=views)
    assert 1 in viewer.bookmarks  # read
    assert "read-only: bookmarks saved in the window stay in memory" in capsys.readouterr().err
    COMMANDS["save 2"](viewer)
    said = capsys.readouterr().out
    assert "view kept as bookmark 2 in memory only" in said and "saved" not in said
    assert views.read_bytes() == before


def test_a_bookmark_that_cannot_be_written_is_not_said_to_be_saved(
    egl_viewer, read_only_folder, capsys
):
    from orbitview.app.commands import COMMANDS

    viewer = egl_viewer(views_file=read_only_folder / "new.json")  # not there: none yet
    COMMANDS["save 1"](viewer)
    COMMANDS["save 2"](viewer)
    out, err = capsys.readouterr()
    assert "view saved as bookmark" not in out
    assert out.count("in memory only") == 2 and "cannot be written: Read-only file system" in out
    assert err == ""  # one line each, not an error and a success
    assert not (read_only_folder / "new.json").exists()


def test_a_views_file_in_a_folder_that_cannot_be_entered_is_one_line(egl_viewer, tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root enters any folder")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0)
    try:
        viewer = egl_viewer(views_file=locked / "views.json")
        assert viewer.bookmarks == {}
        assert "cannot read the bookmarks: Permission denied" in capsys.readouterr().err
    finally:
        locked.chmod(0o755)


def test_a_zip_of_a_version_zipfile_cannot_read_is_one_line(tmp_path):
    """A 3MF whose directory asks for a newer zip version (the fuzzer flipped one byte of
    pyramids.3mf to that): zipfile raises NotImplementedError, the user reads one line."""
    from orbitview.errors import LoadError
    from orbitview.io.loader import load

    data = bytearray((Path(__file__).parent / "data" / "pyramids.3mf").read_bytes())
    directory = data.find(b"PK\x01\x02")
    data[directory + 6] = 64  # version needed to extract: 6.4
    path = tmp_path / "newer.3mf"
    path.write_bytes(bytes(data))
    with pytest.raises(LoadError, match="not a valid zip archive"):
        load(path)
