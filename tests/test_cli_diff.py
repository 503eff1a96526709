"""`orbitview A B --diff`: the distance heatmap's picture (B's colours, the colour bar),
its summary on stderr and its errors, through real subprocesses."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from PIL import Image

from commandline import orbitview
from test_cli_screenshot import one_error_line


@pytest.fixture
def pair(tmp_path):
    """A unit sphere (A) and the same sphere moved 0.05 along +x (B): B's right half is
    outside A (red), its left half inside (blue)."""
    a, b = tmp_path / "a.stl", tmp_path / "b.stl"
    trimesh.creation.icosphere(4, 1.0).export(a)
    moved = trimesh.creation.icosphere(4, 1.0)
    moved.apply_translation([0.05, 0.0, 0.0])
    moved.export(b)
    return a, b


def test_the_screenshot_has_the_colours_and_the_colour_bar(pair, tmp_path):
    out = tmp_path / "diff.png"
    result = orbitview(
        *pair,
        "--diff",
        "--screenshot",
        out,
        "--view",
        "front",
        "--size",
        "640x480",
        "--units",
        "mm",
    )
    assert result.returncode == 0, result.stderr
    assert "distance B to A: mean" in result.stderr
    assert "max |d| 0.05 mm; Hausdorff A->B 0.05, B->A 0.05 mm" in result.stderr
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    r, b = image[..., 0], image[..., 2]
    row = image.shape[0] // 2
    left, right = image[row, 170:230], image[row, 410:470]  # the sphere's outer thirds
    assert (left[:, 2] > left[:, 0] + 20).all(), left[:5]  # blue: inside A
    assert (right[:, 0] > right[:, 2] + 20).all(), right[:5]  # red: outside A
    # The colour bar, bottom right: a saturated red strip above a saturated blue one.
    corner = image[image.shape[0] // 2 :, -120:]
    reds = (corner[..., 0] > 150) & (corner[..., 2] < 70)
    blues = (corner[..., 2] > 150) & (corner[..., 0] < 70)
    assert reds.sum() > 50 and blues.sum() > 50
    assert np.nonzero(reds)[0].mean() < np.nonzero(blues)[0].mean()  # red above blue
    assert not ((r > 150) & (b < 70))[:, : image.shape[1] // 2].any()  # no red on the left


def test_diff_range_sets_the_colour_bar(pair, tmp_path):
    wide, narrow = tmp_path / "wide.png", tmp_path / "narrow.png"
    for out, limit in ((wide, "1"), (narrow, "0.05")):
        result = orbitview(
            *pair, "--diff", "--diff-range", limit, "--screenshot", out, "--view", "front"
        )
        assert result.returncode == 0, result.stderr
    pale = np.asarray(Image.open(wide).convert("RGB")).astype(int)
    strong = np.asarray(Image.open(narrow).convert("RGB")).astype(int)
    row, col = pale.shape[0] // 2, pale.shape[1] // 2 + 100
    # The same red spot, paler when 0.05 is a twentieth of the range.
    assert strong[row, col, 0] - strong[row, col, 2] > pale[row, col, 0] - pale[row, col, 2] + 30


@pytest.mark.parametrize("count", [1, 3])
def test_diff_needs_exactly_two_files(pair, tmp_path, count):
    files = [*pair, pair[0]][:count]
    line = one_error_line(orbitview(*files, "--diff", "--screenshot", tmp_path / "x.png"))
    assert f"--diff compares two files, got {count}" in line


def test_diff_range_without_diff_is_an_error(pair):
    line = one_error_line(orbitview(*pair, "--diff-range", "1"))
    assert "--diff-range is for --diff" in line
