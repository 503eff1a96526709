"""Turntable options decided on purpose: --elevation, a missing output folder, and a
screenshot asked for together with a video."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from commandline import orbitview

DATA = Path(__file__).parent / "data"


def first_frame(tmp_path: Path, name: str, *options: str) -> np.ndarray:
    pattern = tmp_path / f"{name}_%02d.png"
    result = orbitview(
        str(DATA / "fandisk.obj"), "--turntable", "--frames", "2", "--size", "160x120",
        "--output", str(pattern), *options,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    return np.asarray(Image.open(str(pattern) % 0).convert("RGB")).astype(int)


def test_elevation_sets_the_turntables_height(tmp_path):
    default = first_frame(tmp_path, "default")
    level = first_frame(tmp_path, "level", "--elevation", "0")
    again = first_frame(tmp_path, "again", "--elevation", "35.2643897")  # iso's own height
    assert np.abs(default - level).max() > 60  # seen from the equator: another picture
    assert np.abs(default - again).mean() < 1.0


def test_a_video_into_a_missing_folder_is_refused_before_any_work(tmp_path):
    result = orbitview(
        str(DATA / "box.obj"), "--turntable", "--output", str(tmp_path / "no" / "spin.gif")
    )
    assert result.returncode == 2
    assert result.stderr == (
        f"orbitview: error: {tmp_path / 'no' / 'spin.gif'}: the folder {tmp_path / 'no'} does "
        "not exist (create it first)\n"
    )
    assert not (tmp_path / "no").exists()


def test_a_screenshot_with_a_video_is_refused(tmp_path):
    result = orbitview(
        str(DATA / "box.obj"), "--turntable", "--output", str(tmp_path / "spin.gif"),
        "--screenshot", str(tmp_path / "a.png"),
    )  # fmt: skip
    assert result.returncode == 2
    assert "--screenshot takes one picture; --turntable and --tour write --output" in result.stderr
    assert not (tmp_path / "spin.gif").exists() and not (tmp_path / "a.png").exists()
