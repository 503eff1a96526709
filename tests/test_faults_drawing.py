"""Draws that take minutes (issue 32): a mesh of the same big triangle 200,000 times takes
minutes to draw on software OpenGL, and used to ignore SIGTERM, Ctrl-C and the window's Q
until it was done. Frames are now drawn in batches with a checkpoint between them: these
tests check the pictures stay the same, a checkpoint can stop a frame, and the command
line and the window end within seconds of a signal or a Q in the middle of a slow draw.
"""

from __future__ import annotations

import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from commandline import orbitview
from xvfb import wait_for

DATA = Path(__file__).parent / "data"
TIMEOUT = 120.0  # seconds for anything the program must do; the test boxes are slow
PROMPT = 10.0  # seconds within which a signal or a Q must end a slow draw (it takes minutes)


def slow_mesh(path: Path, copies: int = 200_000) -> Path:
    """A binary STL of one big triangle `copies` times over (10 MB for 200,000): quick to
    load, minutes to draw on llvmpipe (each copy covers a third of the picture)."""
    records = np.zeros(copies, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = [[-1, -1, 0], [1, -1, 0], [0, 1, 0]]
    records["n"] = [0, 0, 1]
    path.write_bytes(b"\0" * 80 + struct.pack("<I", copies) + records.tobytes())
    return path


# --- the renderer ---------------------------------------------------------------------
def _one_call(monkeypatch) -> None:
    """Draw every primitive in one call again, as before batches."""
    from orbitview.gl.batches import Batches

    monkeypatch.setattr(Batches, "draw", lambda self, array, mode, corners: array.render(mode))


@pytest.mark.parametrize(
    "name, style",
    [
        ("bunny.ply", {}),
        ("bunny.ply", {"wireframe": True}),
        ("pond.0.ply", {"point_size": 7.0}),
        ("CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", {"flat_shading": True}),
    ],
)
def test_batches_draw_the_same_pixels_as_one_call(fresh, monkeypatch, name, style):
    from orbitview.gl import batches
    from orbitview.gl.frame import RenderStyle

    monkeypatch.setattr(batches, "FIRST_BATCH_PIXELS", 1)  # a batch per primitive at first
    monkeypatch.setattr(batches, "MAX_GROWTH", 2)  # and many batches after
    fresh.set_model(DATA / name)
    look = RenderStyle(**style)
    calls: list[float] = []
    fresh.renderer.checkpoint = calls.append
    try:
        batched = fresh.render("iso", look)
    finally:
        fresh.renderer.checkpoint = None
    assert len(calls) > 5  # it really was drawn in batches
    with monkeypatch.context() as whole:
        _one_call(whole)
        assert np.array_equal(batched, fresh.render("iso", look))


def test_a_quick_frame_has_no_checkpoint(fresh):
    fresh.set_model(DATA / "box.obj")
    calls: list[float] = []
    fresh.renderer.checkpoint = calls.append
    try:
        fresh.render("iso")
    finally:
        fresh.renderer.checkpoint = None
    assert calls == []  # one draw call, nothing finished in between


def test_a_checkpoint_that_raises_stops_the_frame_and_the_next_one_is_whole(fresh, monkeypatch):
    from orbitview.gl import batches
    from orbitview.gl.frame import RenderStyle

    monkeypatch.setattr(batches, "FIRST_BATCH_PIXELS", 1)
    fresh.set_model(DATA / "bunny.ply")
    wireframe = RenderStyle(wireframe=True)  # its GL state (polygon offset) is put back
    expected = fresh.render("iso", wireframe)

    def stop(_seconds: float) -> None:
        raise KeyboardInterrupt

    fresh.renderer.checkpoint = stop
    try:
        with pytest.raises(KeyboardInterrupt):
            fresh.render("iso", wireframe)
    finally:
        fresh.renderer.checkpoint = None
    assert np.array_equal(fresh.render("iso", wireframe), expected)
    assert np.array_equal(fresh.render("front"), fresh.render("front"))


# --- the command line -----------------------------------------------------------------
def _start(tmp_path: Path, *args: str) -> tuple[subprocess.Popen, Path]:
    err = tmp_path / "stderr.txt"
    with open(err, "w") as stderr:
        child = subprocess.Popen(
            [sys.executable, "-m", "orbitview", *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
        )
    return child, err


def _wait_drawing(child: subprocess.Popen, err: Path) -> None:
    """Until the program says it is drawing slowly (it is in the middle of the draw)."""

    def drawing() -> bool:
        assert child.poll() is None, err.read_text()
        return "drawing slowly" in err.read_text()

    wait_for(drawing, TIMEOUT, "the slow draw to start", interval=0.05)


@pytest.mark.parametrize(
    "how, status, said",
    [
        (signal.SIGTERM, 143, "orbitview: terminated"),
        (signal.SIGINT, 130, "orbitview: interrupted"),
    ],
)
def test_a_signal_ends_a_slow_screenshot_at_once(tmp_path, how, status, said):
    mesh = slow_mesh(tmp_path / "slow.stl")
    child, err = _start(tmp_path, str(mesh), "--screenshot", str(tmp_path / "out.png"))
    try:
        _wait_drawing(child, err)
        sent = time.monotonic()
        child.send_signal(how)
        child.wait(timeout=TIMEOUT)
        took = time.monotonic() - sent
    finally:
        child.kill()
    text = err.read_text()
    assert child.returncode == status, text
    assert took < PROMPT, f"exited {took:.1f} s after the signal"
    assert said in text and "Traceback" not in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.stl", "stderr.txt"]


def test_sigterm_ends_a_slow_video_at_once(tmp_path):
    mesh = slow_mesh(tmp_path / "slow.stl")
    out = tmp_path / "spin.gif"
    child, err = _start(tmp_path, str(mesh), "--turntable", "--frames", "3", "--output", str(out))
    try:
        _wait_drawing(child, err)
        sent = time.monotonic()
        child.send_signal(signal.SIGTERM)
        child.wait(timeout=TIMEOUT)
        took = time.monotonic() - sent
    finally:
        child.kill()
    assert child.returncode == 143, err.read_text()
    assert took < PROMPT, f"exited {took:.1f} s after SIGTERM"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.stl", "stderr.txt"]


def test_draw_timeout_gives_up_on_a_slow_picture_with_one_line(tmp_path):
    mesh = slow_mesh(tmp_path / "slow.stl")
    started = time.monotonic()
    result = orbitview(
        mesh, "--screenshot", tmp_path / "out.png", "--draw-timeout", "3", timeout=TIMEOUT
    )
    took = time.monotonic() - started
    assert result.returncode == 2, result.stderr
    assert took < 3 + PROMPT + 30, f"took {took:.1f} s"  # the load and start-up, then 3 s
    errors = [line for line in result.stderr.splitlines() if "error" in line]
    assert errors == [
        f"orbitview: error: {mesh}: still drawing after 3 s; gave up (many overlapping "
        "faces draw slowly on software OpenGL; raise the limit with --draw-timeout "
        "SECONDS, or 0 for none)"
    ]
    assert not (tmp_path / "out.png").exists()


def test_draw_timeout_is_checked_with_the_other_options():
    result = orbitview("--draw-timeout", "-1", "--screenshot", "x.png")
    assert result.returncode == 2
    assert "--draw-timeout" in result.stderr and "Traceback" not in result.stderr


# --- the window -----------------------------------------------------------------------
@pytest.mark.display
@pytest.mark.parametrize("how", ["q", "sigterm"])
def test_the_window_closes_at_once_during_a_slow_draw(xserver, tmp_path, how):
    mesh = slow_mesh(tmp_path / "slow.stl")
    log = tmp_path / "frames.log"
    env = {**xserver.env(), "ORBITVIEW_FRAME_LOG": str(log)}
    err = tmp_path / "stderr.txt"
    with open(err, "w") as stderr:
        child = subprocess.Popen(
            [sys.executable, "-m", "orbitview", str(mesh), "--size", "800x600"],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
        )
    try:

        def drawing() -> bool:
            assert child.poll() is None, err.read_text()
            return log.exists() and " drawing " in log.read_text()

        wait_for(drawing, TIMEOUT, "the slow frame to start", interval=0.05)
        sent = time.monotonic()
        if how == "sigterm":
            child.send_signal(signal.SIGTERM)
        else:
            window = _window_of(child.pid, env)
            _xdotool(env, "windowfocus", window)
            _xdotool(env, "key", "q")  # to the focused window, as a keyboard would
        child.wait(timeout=TIMEOUT)
        took = time.monotonic() - sent
    finally:
        child.kill()
    text = err.read_text()
    assert child.returncode == (143 if how == "sigterm" else 0), text
    assert took < PROMPT, f"the window closed {took:.1f} s after {how}"
    assert "Traceback" not in text


def _xdotool(env: dict[str, str], *args: object) -> str:
    result = subprocess.run(
        ["xdotool", *map(str, args)],
        env=env,
        text=True,
        capture_output=True,
        timeout=TIMEOUT,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def _window_of(pid: int, env: dict[str, str]) -> str:
    def found() -> str:
        result = subprocess.run(
            ["xdotool", "search", "--all", "--pid", str(pid), "--name", "orbitview"],
            env=env,
            text=True,
            capture_output=True,
            timeout=TIMEOUT,
            check=False,
        )
        return result.stdout.split()[0] if result.stdout.split() else ""

    return wait_for(found, TIMEOUT, "the window")
