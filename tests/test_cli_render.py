"""`orbitview render` through real subprocesses: its progress bar, exit status, options."""

from __future__ import annotations

import fcntl
import os
import pty
import re
import shutil
import struct
import subprocess
import sys
import termios
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from commandline import orbitview

DATA = Path(__file__).parent / "data"
TIMEOUT = 300


def on_a_terminal(*args: str) -> tuple[int, str]:
    """Run orbitview with stderr on a pseudo-terminal, as a user at a shell sees it: tqdm
    redraws there ten times a second (into a file only every 10 s). (status, stderr)"""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    process = subprocess.Popen(
        [sys.executable, "-m", "orbitview", *map(str, args)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=slave,
    )
    os.close(slave)
    chunks = []
    try:
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: every end of the terminal closed, the process is done
                break
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(master)
    return process.wait(timeout=TIMEOUT), b"".join(chunks).decode(errors="replace")


def counts(stderr: str) -> list[tuple[int, int]]:
    """Every 'n/total' the progress bar drew, in order."""
    return [(int(n), int(t)) for n, t in re.findall(r"\| *(\d+)/(\d+) \[", stderr)]


def two_meshes(folder: Path) -> Path:
    folder.mkdir()
    for name in ("bunny.ply", "fandisk.obj"):
        shutil.copy(DATA / name, folder / name)
    return folder


@pytest.mark.egl
def test_the_progress_bar_counts_views_as_they_are_written(tmp_path):
    meshes = two_meshes(tmp_path / "meshes")
    status, stderr = on_a_terminal(
        "render", meshes, "--views", "3", "--jobs", "1", "--size", "256x256",
        "--out", tmp_path / "out",
    )  # fmt: skip
    assert status == 0, stderr
    drawn = counts(stderr)
    assert drawn and {total for _, total in drawn} == {6}, stderr  # 2 meshes x 3 views
    assert drawn[0] == (0, 6) and drawn[-1] == (6, 6)
    assert any(0 < n < 6 for n, _ in drawn), stderr  # it moved on the way, view by view
    assert [n for n, _ in drawn] == sorted(n for n, _ in drawn)
    assert "orbitview: rendered 6 views of 2 meshes into" in stderr


@pytest.mark.egl
def test_worker_processes_report_every_view_to_the_bar(tmp_path):
    meshes = two_meshes(tmp_path / "meshes")
    status, stderr = on_a_terminal(
        "render", meshes, "--views", "3", "--jobs", "2", "--size", "64x64",
        "--out", tmp_path / "out",
    )  # fmt: skip
    assert status == 0, stderr
    drawn = counts(stderr)
    assert {total for _, total in drawn} == {6} and drawn[-1] == (6, 6), stderr
    assert len(list((tmp_path / "out").glob("*.png"))) == 6


def test_a_skipped_file_still_moves_the_bar_to_its_end(tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    shutil.copy(DATA / "malformed.obj", meshes / "malformed.obj")
    status, stderr = on_a_terminal("render", meshes, "--views", "4", "--out", tmp_path / "o")
    assert status == 2
    assert counts(stderr)[-1] == (4, 4), stderr
    assert "malformed.obj: could not be read as .obj" in stderr


def bad_in_the_middle(folder: Path) -> Path:
    """bunny.ply, malformed.obj, teapot.stl: rendered in this (sorted) order."""
    folder.mkdir()
    for name in ("bunny.ply", "malformed.obj", "teapot.stl"):
        shutil.copy(DATA / name, folder / name)
    return folder


def stems(out: Path) -> set[str]:
    return {p.stem.rsplit("_", 1)[0] for p in out.glob("*.png")}


@pytest.mark.egl
@pytest.mark.parametrize("mode", [[], ["--keep-going"], ["-k"], ["--strict", "--keep-going"]])
def test_keep_going_renders_the_rest_and_exits_2(tmp_path, mode):
    out = tmp_path / "out"
    result = orbitview(
        "render", bad_in_the_middle(tmp_path / "m"), "--views", "2", "--size", "48x48",
        "--jobs", "1", "--out", out, *mode,
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert stems(out) == {"bunny", "teapot"}
    assert "malformed.obj: could not be read as .obj" in result.stderr
    summary = result.stderr.strip().splitlines()[-1]
    assert summary == (
        f"orbitview: rendered 4 views of 2 meshes into {out}; 1 file skipped (2 views failed)"
    )


@pytest.mark.egl
@pytest.mark.parametrize("mode", [["--strict"], ["--keep-going", "--strict"]])
def test_strict_stops_at_the_first_bad_file(tmp_path, mode):
    out = tmp_path / "out"
    result = orbitview(
        "render", bad_in_the_middle(tmp_path / "m"), "--views", "2", "--size", "48x48",
        "--jobs", "1", "--out", out, *mode,
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert stems(out) == {"bunny"}  # teapot.stl comes after the bad file: not rendered
    assert "malformed.obj: could not be read as .obj" in result.stderr
    assert result.stderr.strip().splitlines()[-1] == (
        f"orbitview: rendered 2 views of 1 mesh into {out}; 1 file skipped (2 views failed); "
        "stopped at the first bad file (--strict): 1 file not rendered"
    )
    assert "Traceback" not in result.stderr


@pytest.mark.egl
def test_strict_with_workers_starts_no_mesh_after_the_bad_one(tmp_path):
    """As make without -k: the meshes in the workers' hands finish, no new one starts."""
    meshes = tmp_path / "m"
    meshes.mkdir()
    shutil.copy(DATA / "malformed.obj", meshes / "a_bad.obj")
    for k in range(8):
        shutil.copy(DATA / "teapot.stl", meshes / f"b{k}.stl")
    out = tmp_path / "out"
    result = orbitview(
        "render", meshes, "--views", "2", "--size", "48x48", "--jobs", "2", "--out", out,
        "--strict",
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    rendered = len(stems(out))
    assert rendered < 8  # at most the ones already handed to a worker
    summary = result.stderr.strip().splitlines()[-1]
    assert f"rendered {2 * rendered} views of {rendered} mesh" in summary
    assert f"(--strict): {8 - rendered} files not rendered" in summary


@pytest.mark.egl
def test_every_file_rendered_is_exit_0_and_none_is_exit_2(tmp_path):
    good = orbitview("render", DATA / "teapot.stl", "--views", "1", "--out", tmp_path / "a")
    assert good.returncode == 0, good.stderr
    assert "skipped" not in good.stderr
    bad = orbitview("render", DATA / "malformed.obj", "--views", "1", "--out", tmp_path / "b")
    assert bad.returncode == 2
    assert "rendered 0 views of 0 meshes" in bad.stderr
    assert "1 file skipped (1 view failed)" in bad.stderr


def test_render_help_says_what_it_searches_the_options_and_the_exit_status():
    result = orbitview("render", "--help")
    assert result.returncode == 0
    text = " ".join(result.stdout.split())  # argparse wraps lines at the terminal width
    assert "a folder stands for its files" in text and "--recursive" in text
    for option in ("--view NAME", "--flat", "--wireframe", "--crease DEG", "--strict"):
        assert option in text
    assert "-k, --keep-going" in text
    assert "examples: orbitview render meshes/ --out thumbs/" in text
    assert "exit status: 0 every file was rendered 2 a file was skipped" in text


def test_view_replaces_the_ring_so_views_with_it_is_an_error(tmp_path):
    result = orbitview(
        "render", DATA / "teapot.stl", "--view", "iso", "--views", "3", "--out", tmp_path
    )
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "orbitview: error: --view renders standard views, in place of the ring of --views "
        "and --elevation (give one or the other)"
    )


def pixels(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


@pytest.mark.egl
def test_view_renders_that_standard_view_as_orbitview_frames_it(tmp_path):
    out = tmp_path / "out"
    result = orbitview(
        "render", DATA / "fandisk.obj", "--view", "iso", "--view", "top", "--view", "iso",
        "--size", "96x72", "--out", out,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.glob("*.png")) == ["fandisk_iso.png", "fandisk_top.png"]
    shot = tmp_path / "shot.png"
    single = orbitview(
        DATA / "fandisk.obj", "--view", "iso", "--size", "96x72", "--screenshot", shot
    )
    assert single.returncode == 0, single.stderr
    assert np.abs(pixels(out / "fandisk_iso.png") - pixels(shot)).max() <= 2
    assert np.abs(pixels(out / "fandisk_top.png") - pixels(shot)).mean() > 5


@pytest.mark.egl
def test_flat_wireframe_and_crease_reach_the_workers_and_change_the_pngs(tmp_path):
    """Flat shading shows on the smooth bunny, a crease angle of 180 on the sharp fandisk."""
    meshes = two_meshes(tmp_path / "meshes")

    def render(name: str, *options: str) -> dict[str, np.ndarray]:
        out = tmp_path / name
        result = orbitview(
            "render", meshes, "--views", "1", "--size", "128x128", "--jobs", "2", "--out", out,
            *options,
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        return {mesh: pixels(out / f"{mesh}_000.png") for mesh in ("bunny", "fandisk")}

    default = render("default")
    again = render("again")  # the control: the same options draw the same pixels
    assert all(np.array_equal(again[mesh], default[mesh]) for mesh in default)
    for name, options, mesh in (
        ("flat", ["--flat"], "bunny"),
        ("wireframe", ["--wireframe"], "bunny"),
        ("wireframe", ["--wireframe"], "fandisk"),
        ("smooth", ["--crease", "180"], "fandisk"),
    ):
        image = render(name, *options)[mesh]
        changed = (np.abs(image - default[mesh]).max(axis=2) > 4).mean()
        assert changed > 0.01, f"{options} changed {changed:.2%} of the pixels of {mesh}"


def test_the_bars_clock_starts_at_the_first_view_not_at_the_start_up():
    """Ray (or the workers) may take many seconds to start: the first estimate of the
    time left comes from the views, not from that wait."""
    from orbitview.cli.batch import ProgressBar

    progress = ProgressBar()
    progress.start(10)
    progress.bar.start_t -= 100.0  # as if the start-up had taken 100 s
    progress.bar.last_print_t -= 100.0
    progress.advance(1)
    assert progress.bar.n == 1 and progress.bar.format_dict["elapsed"] < 50.0
    assert "?" in str(progress.bar)  # no rate, no time left yet: one view is no rate
    progress.advance(2)
    assert progress.bar.n == 3
    progress.close()
