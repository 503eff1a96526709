"""The real window tells its user what it did: under Xvfb, driven by xdotool, with the
helpers of test_window_e2e.py (a launched app, its title, its window's pixels)."""

from __future__ import annotations

import numpy as np
import pytest

from test_window_e2e import DATA, SIZE, TIMEOUT, App
from test_window_e2e import launch as launch  # the fixture, shared
from xvfb import wait_for

pytestmark = pytest.mark.display
MESSAGE = (slice(SIZE[1] - 60, SIZE[1]), slice(0, SIZE[0]))  # the bottom strip


def changed(app: App, before: np.ndarray, box: tuple[slice, slice]) -> float:
    """The fraction of `box`'s pixels that differ clearly from `before`."""
    now = app.window_image()[box].astype(int)
    return float((np.abs(now - before).max(axis=2) > 40).mean())


def test_a_bad_file_is_said_each_time_a_step_passes_over_it(launch, tmp_path):
    """Right past bad.obj: its error; Left back past it: 'skipped' again, never silent."""
    (tmp_path / "bad.obj").write_bytes(b"\0\0\0 not an obj")
    app = launch([DATA / "box.obj", tmp_path / "bad.obj", DATA / "teapot.stl"])
    strip = app.window_image()[MESSAGE].astype(int)  # box.obj, nothing said yet
    app.key("Right")
    app.wait_title(r"^teapot\.stl \(3/3\)")
    assert "bad.obj" in app.stderr()
    app.key("Right")  # round to box.obj, past no bad file
    app.wait_title(r"^box\.obj \(1/3\)")
    wait_for(lambda: changed(app, strip, MESSAGE) < 0.001, TIMEOUT, "the error faded")
    app.key("Left")
    app.wait_title(r"^teapot\.stl \(3/3\)")
    app.key("Left")  # past bad.obj again
    app.wait_title(r"^box\.obj \(1/3\)")
    wait_for(lambda: changed(app, strip, MESSAGE) > 0.02, TIMEOUT, "the skip in the window")
    assert f"orbitview: {tmp_path / 'bad.obj'}: contains binary data" in app.stdout()
    assert app.stdout().rstrip().endswith("; skipped")
    assert app.stderr().count("bad.obj") == 1  # the error itself is printed once


def test_the_window_says_in_one_line_how_to_see_the_keys_and_h_prints_them(launch):
    app = launch([DATA / "box.obj"])
    hint = "orbitview: press H in the window for the keys and the mouse"
    assert app.stdout().startswith(hint) and len(app.stdout().splitlines()) == 1
    app.key("h")
    wait_for(lambda: "orbitview controls:" in app.stdout(), TIMEOUT, "the table on H")
    assert len(app.stdout().splitlines()) > 30
