"""Faults of the output folder and the batch (issue 32): links planted under the names a
run writes, two runs on one folder, files under a final name that are not the view, full
disks under the manifest and the views file, `**` globs through link loops, absurd view
counts, huge folders, file names that are not UTF-8 in a Parquet manifest.

Each hostile input is made here, in tmp_path; the full disks are small tmpfs mounts, made
where the tests run as root (else those tests are skipped, saying why)."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from commandline import orbitview
from processes import children
from test_render_workers import slow_mesh, wait_for

DATA = Path(__file__).parent / "data"
SMALL = DATA / "20mm-xyz-cube.stl"  # 13 KB: a view of it takes milliseconds


def small(folder: Path, name: str = "small.stl") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copy(SMALL, folder / name))


def last_line(result: subprocess.CompletedProcess) -> str:
    return result.stderr.strip().splitlines()[-1]


def png_size(path: Path) -> tuple[int, int]:
    with Image.open(path) as image:
        image.load()  # the whole file decodes
        return image.size


def manifest_lines(out: Path) -> list[dict]:
    text = (out / "manifest.jsonl").read_text()
    assert text == "" or text.endswith("\n"), "a line cut short"
    return [json.loads(line) for line in text.splitlines()]


def a_png(path: Path, size: tuple[int, int]) -> bytes:
    Image.new("RGB", size, (200, 10, 10)).save(path, format="PNG")
    return path.read_bytes()


# Links planted under the names a run writes


@pytest.mark.egl
def test_links_under_the_partial_final_and_manifest_names_are_replaced_not_followed(tmp_path):
    mesh = small(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    victims = {}
    for name in ("partial", "final", "manifest", "manifest_partial"):
        victims[name] = tmp_path / f"victim_{name}"
    victims_bytes = {
        "partial": b"precious\n",
        "final": a_png(victims["final"], (32, 32)),  # a view of the right size: not trusted
        "manifest": b"",  # an empty manifest: appended to, before
        "manifest_partial": b"precious too\n",
    }
    for name, data in victims_bytes.items():
        victims[name].write_bytes(data)
    (out / ".small_000.partial.png").symlink_to(victims["partial"])
    (out / "small_000.png").symlink_to(victims["final"])
    (out / "manifest.jsonl").symlink_to(victims["manifest"])
    (out / ".manifest.jsonl.partial").symlink_to(victims["manifest_partial"])
    result = orbitview("render", mesh, "--out", out, "--views", "2", "--size", "32x32")
    assert result.returncode == 0, result.stderr
    assert last_line(result) == f"orbitview: rendered 2 views of 1 mesh into {out}"
    for name, data in victims_bytes.items():
        assert victims[name].read_bytes() == data, f"the {name} victim was written"
    for name in ("small_000.png", "small_001.png", "manifest.jsonl"):
        assert not (out / name).is_symlink() and (out / name).is_file()
    assert png_size(out / "small_000.png") == (32, 32)
    assert [line["image"] for line in manifest_lines(out)] == ["small_000.png", "small_001.png"]


@pytest.mark.egl
def test_links_under_the_screenshots_partial_and_final_names_are_not_followed(tmp_path):
    victim, other = tmp_path / "victim", tmp_path / "other"
    victim.write_bytes(b"precious\n")
    other.write_bytes(b"precious too\n")
    shots = tmp_path / "shots"
    shots.mkdir()
    (shots / ".shot.partial.png").symlink_to(victim)
    (shots / "shot.png").symlink_to(other)
    result = orbitview(SMALL, "--screenshot", shots / "shot.png", "--size", "40x30")
    assert result.returncode == 0, result.stderr
    assert victim.read_bytes() == b"precious\n" and other.read_bytes() == b"precious too\n"
    assert not (shots / "shot.png").is_symlink() and png_size(shots / "shot.png") == (40, 30)
    assert sorted(p.name for p in shots.iterdir()) == [".shot.partial.png", "shot.png"]


def test_links_under_a_videos_old_partial_and_final_names_are_not_followed(tmp_path):
    victim, other = tmp_path / "victim", tmp_path / "other"
    victim.write_bytes(b"precious\n")
    other.write_bytes(b"precious too\n")
    videos = tmp_path / "videos"
    videos.mkdir()
    (videos / ".spin.partial.gif").symlink_to(victim)  # the name a partial video once had
    (videos / "spin.gif").symlink_to(other)
    args = ("--turntable", "--frames", "2", "--size", "40x30", "--output", videos / "spin.gif")
    result = orbitview(SMALL, *args)
    assert result.returncode == 0, result.stderr
    assert victim.read_bytes() == b"precious\n" and other.read_bytes() == b"precious too\n"
    assert not (videos / "spin.gif").is_symlink()
    assert (videos / "spin.gif").read_bytes()[:6] == b"GIF89a"
    assert sorted(p.name for p in videos.iterdir()) == [".spin.partial.gif", "spin.gif"]


def test_partial_files_are_new_files_named_for_this_process(tmp_path):
    from orbitview.io.image import written_whole

    target = tmp_path / "out.png"
    with written_whole(target) as one, written_whole(target) as two:
        names = {p.name for p in tmp_path.iterdir()}
        one.write(b"one")
        two.write(b"two")
    assert len(names) == 2 and all(f".{os.getpid()}-" in name for name in names)
    assert target.read_bytes() == b"one"  # the last renamed wins; neither is mixed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


# Two runs on one output folder


def test_a_second_run_on_a_locked_folder_is_refused_naming_the_holder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from orbitview.dataset.lock import folder_locked\n"
         "with folder_locked(__import__('pathlib').Path(sys.argv[1])):\n"
         "    print('held', flush=True); sys.stdin.read()", str(out)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline() == "held\n"
        result = orbitview("render", small(tmp_path / "m"), "--out", out, "--views", "1")
        assert result.returncode == 2
        assert result.stderr.strip() == (
            f"orbitview: error: {out}: another orbitview render (process {holder.pid}) is "
            "writing into this folder (wait for it to end, or give another --out)"
        )
        assert sorted(p.name for p in out.iterdir()) == [".orbitview-render.lock"]
    finally:
        holder.communicate("", timeout=60)
    assert list(out.iterdir()) == []  # the lock file goes with the lock


def test_the_lock_is_one_runs_at_a_time_and_free_again_after(tmp_path):
    from orbitview.dataset.lock import folder_locked
    from orbitview.errors import OrbitviewError

    held = pytest.raises(OrbitviewError, match=f"process {os.getpid()}")
    with folder_locked(tmp_path), held, folder_locked(tmp_path):
        pass
    with folder_locked(tmp_path):  # released: taken again
        pass


# Files under a final name that are not the view


@pytest.mark.egl
def test_resume_renders_again_the_files_that_are_not_whole_views(tmp_path):
    mesh = small(tmp_path)
    out = tmp_path / "out"
    options = ("--out", out, "--views", "4", "--size", "32x32")
    out.mkdir()
    (out / "small_000.png").write_bytes(b"")
    (out / "small_001.png").write_bytes(os.urandom(3000))
    a_png(out / "small_002.png", (16, 16))  # a PNG, of another size
    whole = a_png(out / "small_003.png", (32, 32))
    (out / "small_003.png").write_bytes(whole[:-20])  # cut short
    result = orbitview("render", mesh, *options)
    assert result.returncode == 0, result.stderr
    assert last_line(result) == f"orbitview: rendered 4 views of 1 mesh into {out}"
    assert all(png_size(out / f"small_00{k}.png") == (32, 32) for k in range(4))

    (out / "small_001.png").write_bytes(b"\x89PNG\r\n\x1a\n")  # broken after a whole run
    again = orbitview("render", mesh, *options)
    assert last_line(again) == (
        f"orbitview: rendered 1 view of 1 mesh into {out}; 3 views already there"
    )
    assert sorted(line["image"] for line in manifest_lines(out)) == [
        f"small_00{k}.png" for k in range(4)
    ]  # each view once


def test_a_kept_image_or_array_is_complete_only_if_whole_and_of_the_size(tmp_path):
    from orbitview.io.image import is_complete, save_npy, save_png

    image = save_png(np.zeros((30, 40, 3), np.uint8), tmp_path / "view.png")
    assert is_complete(image, (40, 30))
    assert not is_complete(image, (30, 40))
    (tmp_path / "link.png").symlink_to(image)
    assert not is_complete(tmp_path / "link.png", (40, 30))
    save_npy(np.zeros((30, 40), np.float32), tmp_path / "depth.npy")
    assert is_complete(tmp_path / "depth.npy", (40, 30))
    data = (tmp_path / "depth.npy").read_bytes()
    (tmp_path / "depth.npy").write_bytes(data[:-4])
    assert not is_complete(tmp_path / "depth.npy", (40, 30))
    os.mkfifo(tmp_path / "pipe.png")
    assert not is_complete(tmp_path / "pipe.png", (40, 30))  # not opened to wait on it


# Full disks


@contextlib.contextmanager
def small_disk(folder: Path, size: str) -> Iterator[Path]:
    """A tmpfs of `size` mounted at `folder` for the block (root only)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("a full disk is a small tmpfs, which only root can mount here")
    folder.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
        capture_output=True,
        text=True,
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)


def fill(disk: Path) -> Path:
    """Fill the disk to its last byte with one file."""
    filler = disk / "filler"
    with open(filler, "wb", buffering=0) as file:
        for chunk in (1 << 16, 4096, 1):
            with contextlib.suppress(OSError):
                while True:
                    file.write(b"\0" * chunk)
    with pytest.raises(OSError) as full:
        (disk / "probe").write_bytes(b"\0" * 4096)
    assert full.value.errno == errno.ENOSPC
    (disk / "probe").unlink(missing_ok=True)
    return filler


@pytest.mark.egl
@pytest.mark.parametrize("jobs", ["1", "2"])  # in this process; in a worker process
def test_a_full_disk_under_the_manifest_is_one_line_and_cuts_no_line(tmp_path, jobs):
    mesh = small(tmp_path)
    with small_disk(tmp_path / "disk", "2m") as disk:
        out = disk / "out"
        options = ("--out", out, "--views", "12", "--size", "16x16", "--jobs", jobs)
        assert orbitview("render", mesh, *options).returncode == 0
        manifest = out / "manifest.jsonl"
        first = manifest.read_text().splitlines(keepends=True)[0]
        manifest.write_text(first)  # the other 11 views are there, but not recorded
        filler = fill(disk)
        result = orbitview("render", mesh, *options)
        assert result.returncode == 2, result.stderr
        assert f"orbitview: error: {manifest}: cannot write the manifest: No space left on " \
            "device (free some space, or give another --out; a rerun resumes where this " \
            "run stopped)" in result.stderr.splitlines()  # fmt: skip
        assert "Traceback" not in result.stderr and "internal error" not in result.stderr
        written = manifest_lines(out)  # whole lines only
        assert 1 < len(written) < 12
        filler.unlink()
        again = orbitview("render", mesh, *options)
        assert again.returncode == 0, again.stderr
        assert last_line(again) == (
            f"orbitview: rendered 0 views of 0 meshes into {out}; 12 views already there"
        )
        images = sorted(line["image"] for line in manifest_lines(out))
        assert images == [f"small_{k:03d}.png" for k in range(12)]


def test_a_views_file_on_a_full_disk_leaves_the_old_file_and_nothing_beside_it(tmp_path):
    from orbitview.camera.camera import Camera
    from orbitview.io.bookmarks import BookmarkFile, write_views

    with small_disk(tmp_path / "disk", "64k") as disk:
        views = disk / "views.json"
        write_views(views, [Camera(distance=2.0)])
        old = views.read_bytes()
        fill(disk)
        kept = BookmarkFile(views)
        bookmarks = kept.load()
        bookmarks.update({slot: Camera(distance=float(slot)) for slot in range(1, 10)})
        assert kept.save(bookmarks) is False
        assert "No space left on device" in kept.reason
        assert views.read_bytes() == old
        assert sorted(p.name for p in disk.iterdir()) == ["filler", "views.json"]


# Globs through link loops


def loops(root: Path) -> Path:
    """f/a.stl, f/s/b.stl, and two links back up: f/self -> ., f/s/up -> .."""
    folder = root / "f"
    small(folder, "a.stl")
    small(folder / "s", "b.stl")
    (folder / "self").symlink_to(".")
    (folder / "s" / "up").symlink_to("..")
    return folder


def test_a_double_star_glob_walks_each_real_folder_once(tmp_path):
    from orbitview.dataset.globs import glob_files

    folder = loops(tmp_path)
    assert glob_files(f"{folder}/**/*.stl") == [f"{folder}/a.stl", f"{folder}/s/b.stl"]
    assert glob_files(f"{folder}/**") == sorted(
        [f"{folder}/", f"{folder}/a.stl", f"{folder}/s", f"{folder}/s/b.stl",
         f"{folder}/self", f"{folder}/s/up"]
    )  # fmt: skip


def test_a_glob_finds_what_pythons_glob_finds_where_no_folder_is_met_twice(tmp_path):
    import glob

    from orbitview.dataset.globs import glob_files

    for name in ("a/x.stl", "a/b/y.STL", "a/b/c/z.ply", "a/.hidden/h.stl", "a/.dot.stl",
                 "a/b/[x].obj", "top.stl"):  # fmt: skip
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(b"")
    (tmp_path / "a" / "b" / "link.stl").symlink_to(tmp_path / "top.stl")
    for pattern in ("**/*.stl", "a/**/*", "a/*/*.[sS][tT][lL]", "a/.*", "a/**/.*", "*.stl",
                    "a/b/[[]x].obj", "a/**", "**/c/*.ply", "a/**/b/**/*.ply"):  # fmt: skip
        full = f"{tmp_path}/{pattern}"
        assert glob_files(full) == sorted(glob.glob(full, recursive=True)), pattern


@pytest.mark.egl
def test_render_through_a_glob_with_link_loops_renders_each_mesh_once(tmp_path):
    folder = loops(tmp_path)
    out = tmp_path / "out"
    result = orbitview(
        "render", f"{folder}/**/*.stl", "--out", out, "--views", "1", "--size", "16x16",
        timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert last_line(result) == f"orbitview: rendered 2 views of 2 meshes into {out}"
    assert sorted(p.name for p in out.glob("*.png")) == ["a_000.png", "b_000.png"]


# Counts


def test_an_absurd_view_count_is_refused_at_once(tmp_path):
    started = time.monotonic()
    result = orbitview("render", SMALL, "--views", "1000000000", "--out", tmp_path / "o")
    assert time.monotonic() - started < 30
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "orbitview: error: --views must be 1 to 36,000 (views a hundredth of a degree apart; "
        "more draw the same pictures again), got 1,000,000,000"
    )
    assert not (tmp_path / "o").exists()


@pytest.mark.egl
def test_the_largest_ring_draws_its_first_view_at_once(tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "orbitview", "render", str(SMALL), "--views", "36000",
               "--size", "1x1", "--jobs", "1", "--out", str(out)]  # fmt: skip
    run = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        manifest = out / "manifest.jsonl"
        wait_for(lambda: manifest.exists() and manifest.stat().st_size, "first view", run, 60)
    finally:
        run.terminate()
        run.wait(60)
    assert run.returncode == 143


def test_labels_of_100000_files_take_linear_time():
    from orbitview.dataset.sources import unique_labels

    sources = [Path(f"d{k % 7}/f{k // 2}.stl") for k in range(100_000)]
    started = time.monotonic()
    labels = unique_labels(sources)
    assert time.monotonic() - started < 10  # quadratic took minutes
    assert len(set(labels)) == len(labels) == 100_000


def test_the_files_found_are_counted_while_the_inputs_are_listed(tmp_path):
    from orbitview.dataset.config import DatasetConfig
    from orbitview.dataset.sources import find_sources

    for k in range(5):
        small(tmp_path / "m", f"f{k}.stl")
    counts: list[int] = []
    config = DatasetConfig([tmp_path / "m", tmp_path / "m" / "f0.stl"], tmp_path / "out")
    assert len(find_sources(config, counts.append)) == 6
    assert counts == [0, 5, 6]


# Parquet manifests


@pytest.mark.egl
def test_a_parquet_manifest_holds_names_that_are_not_utf8_escaped(tmp_path):
    pyarrow_parquet = pytest.importorskip("pyarrow.parquet", reason="the parquet extra")
    folder = tmp_path / "m"
    folder.mkdir()
    name = os.fsdecode(b"caf\xe9.stl")  # Latin-1, not UTF-8
    small(folder, name)
    table = tmp_path / "views.parquet"
    out = tmp_path / "out"
    result = orbitview(
        "render", folder, "--out", out, "--views", "1", "--size", "16x16", "--manifest", table
    )
    assert result.returncode == 0, result.stderr
    (line,) = manifest_lines(out)
    assert line["mesh"] == str(folder / name)
    (row,) = pyarrow_parquet.read_table(table).to_pylist()
    assert row["mesh"] == json.dumps(line["mesh"])[1:-1]
    assert os.fsencode(json.loads(f'"{row["mesh"]}"')).endswith(b"/caf\xe9.stl")


def test_a_parquet_path_that_cannot_be_written_is_refused_before_the_batch(tmp_path):
    pytest.importorskip("pyarrow", reason="the parquet extra")
    (tmp_path / "views.parquet").mkdir()
    out = tmp_path / "out"
    result = orbitview(
        "render", SMALL, "--out", out, "--views", "1", "--manifest", tmp_path / "views.parquet"
    )
    assert result.returncode == 2
    assert result.stderr.strip() == (
        f"orbitview: error: {tmp_path / 'views.parquet'}: cannot write the Parquet manifest: "
        "Is a directory (give a path in a folder this user can write to)"
    )
    assert not out.exists()


# Ray: a lost cluster and SIGTERM

RAY_WAIT = 240  # a local Ray takes seconds to start on a loaded 2-core machine


def descendants(pid: int) -> list[int]:
    found, waiting = [], [pid]
    while waiting:
        below = children(waiting.pop())
        found += below
        waiting += below
    return found


def command_line(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def render_on_ray(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    """A local Ray run of ten slow meshes (minutes of work), once its first mesh is back."""
    pytest.importorskip("ray", reason='the ray extra is not installed: pip install -e ".[ray]"')
    meshes = tmp_path / "m"
    meshes.mkdir()
    for k in range(10):
        slow_mesh(meshes / f"slow{k}.stl", 4_000)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "orbitview", "render", str(meshes), "--views", "60",
               "--size", "256x256", "--out", str(out), "--ray"]  # fmt: skip
    run = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    manifest = out / "manifest.jsonl"
    wait_for(lambda: manifest.exists() and manifest.stat().st_size, "a view", run, RAY_WAIT)
    return run, out


@pytest.mark.egl
def test_sigterm_to_a_ray_run_ends_it_as_terminated(tmp_path):
    run, out = render_on_ray(tmp_path)
    try:
        run.send_signal(signal.SIGTERM)
        signalled = time.monotonic()
        _, stderr = run.communicate(timeout=60)
    finally:
        run.kill()
    assert run.returncode == 143, stderr
    assert time.monotonic() - signalled < 20  # Ray's own shutdown takes a second or two
    assert "orbitview: terminated" in stderr
    assert "SIGTERM received" not in stderr and "PC: @" not in stderr
    assert manifest_lines(out)  # whole lines, for the rerun


@pytest.mark.egl
def test_a_lost_raylet_fails_the_ray_run_with_one_line_in_bounded_time(tmp_path):
    run, out = render_on_ray(tmp_path)
    try:
        (raylet,) = [p for p in descendants(run.pid) if b"raylet/raylet" in command_line(p)]
        os.kill(raylet, signal.SIGKILL)
        killed = time.monotonic()
        _, stderr = run.communicate(timeout=RAY_WAIT)
    finally:
        run.kill()
    assert run.returncode == 2, stderr
    assert time.monotonic() - killed < 120  # Ray marks a node dead after about 15-30 s
    assert stderr.strip().splitlines()[-1] == (
        "orbitview: error: the Ray cluster has no live node left to render on (a raylet or "
        "a machine was lost) (the manifest keeps every view rendered; run the command again "
        "to resume once the cluster is back)"
    )
    assert "Traceback" not in stderr
    assert 0 < len(manifest_lines(out)) < 600  # whole lines, for the rerun


@pytest.mark.parametrize("elevation", ["1e308", "200"])
def test_an_elevation_out_of_range_is_one_line_about_the_option(tmp_path, elevation):
    """Once a camera error blamed on every mesh (1e308), or accepted silently (200)."""
    mesh = small(tmp_path / "in")
    result = orbitview("render", mesh, "--out", tmp_path / "out", "--elevation", elevation)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert "--elevation" in line and "small.stl" not in line
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").glob("*.png"))
