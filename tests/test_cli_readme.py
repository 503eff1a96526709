"""The README's promises about the command line, checked as written."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).parent.parent
DATA = ROOT / "tests" / "data"


def readme_section(title: str) -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index(f"\n{title}\n")
    following = re.search(r"\n#{1,3} ", text[start + len(title) + 2 :])
    return text[start : start + len(title) + 2 + (following.start() if following else len(text))]


def saved_views_example() -> str:
    page = (ROOT / "docs" / "saved-views.md").read_text()  # the README's "Saved views", moved
    (example,) = re.findall(r"```json\n(.*?)```", page, re.S)
    return example


def test_the_documented_format_is_what_the_reader_reads(tmp_path):
    from orbitview.io.bookmarks import read_views

    views = tmp_path / "views.json"
    views.write_text(saved_views_example())
    first, empty, third = read_views(views)
    assert empty is None
    documented = json.loads(saved_views_example())
    for camera, written in ((first, documented[0]), (third, documented[2])):
        read = camera.to_dict()  # float32 inside: equal to 7 digits
        assert read.keys() == written.keys() and read["projection"] == written["projection"]
        for key in ("target", "distance", "orientation", "fov_y"):
            assert read[key] == pytest.approx(written[key], abs=1e-6), key
    q = third.orientation  # [w, x, y, z]: a 45-degree turn about x, w first
    assert (q.w, q.x, q.y, q.z) == pytest.approx((0.9238795, 0.3826834, 0.0, 0.0))
    eye = third.eye  # the README: from 45 degrees above
    assert eye.y - third.target.y == pytest.approx(eye.z - third.target.z)
    assert eye.y > third.target.y


@pytest.mark.egl
def test_a_tour_written_as_the_readme_says_renders(tmp_path):
    views = tmp_path / "views.json"
    views.write_text(saved_views_example())
    result = subprocess.run(
        [
            sys.executable, "-m", "orbitview", str(DATA / "fandisk.obj"), "--tour", str(views),
            "--frames", "4", "--output", str(tmp_path / "tour_%02d.png"), "--size", "96x72",
        ],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    frames = [np.asarray(Image.open(tmp_path / f"tour_{k:02d}.png")).astype(int) for k in range(4)]
    assert not (tmp_path / "tour_04.png").exists()
    for frame in frames:  # the model in the frame: the view looks at it, from near enough
        assert frame.std() > 10
    assert np.abs(frames[0] - frames[-1]).mean() > 3  # from the front to 45 degrees above


def test_the_readme_test_command_reuses_the_first_commands_venv():
    from test_project import readme_commands

    install, test = (
        next(c for c in readme_commands() if c.endswith(end))
        for end in ("pip install . && orbitview", "python -m pytest")
    )
    assert install.startswith("python3 -m venv .venv && ")
    assert test.startswith("[ -d .venv ] || python3 -m venv .venv && . .venv/bin/activate && ")


def test_the_readme_apt_line_installs_what_the_window_tests_use():
    fresh = readme_section("## On a fresh machine")
    (apt,) = re.findall(r"`apt-get install -y ([^`]*)`", fresh)
    ci = (ROOT / ".ci" / "run").read_text()
    for tool in ("xvfb", "xdotool", "xclip"):  # test_window_e2e skips without xclip
        assert tool in apt.split() and f"need+=({tool})" in ci
