"""`orbitview --screenshot` and the main parser: what each path and option combination does,
through real subprocesses."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from commandline import orbitview

DATA = Path(__file__).parent / "data"
TEAPOT = DATA / "teapot.stl"


def one_error_line(result: subprocess.CompletedProcess) -> str:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    return lines[0]


def test_the_positional_is_named_as_in_the_usage_line():
    help_text = orbitview("--help").stdout
    assert help_text.startswith("usage: orbitview [FILE_OR_FOLDER ...] [options]")
    positionals = help_text.split("positional arguments:")[1].split("options:")[0]
    assert positionals.split()[0] == "FILE_OR_FOLDER"


def test_help_says_which_image_formats_and_where_the_screenshot_key_writes():
    text = " ".join(orbitview("--help").stdout.split())
    assert "--screenshot IMAGE render headless to this image" in text
    assert "PNG, or JPEG, WebP, BMP or TIFF by the extension" in text
    assert "its folder must exist" in text
    assert "--output, --frames, --fps and --loop are for --turntable and --tour only" in text
    assert "default: your pictures folder, XDG_PICTURES_DIR in ~/.config/user-dirs.dirs or" in text


def test_a_missing_folder_is_an_error_and_is_not_made(tmp_path):
    target = tmp_path / "no" / "such" / "shot.png"
    line = one_error_line(orbitview(TEAPOT, "--screenshot", target, "--size", "64x48"))
    assert line == (
        f"orbitview: error: {target}: the folder {target.parent} does not exist (create it first)"
    )
    assert not (tmp_path / "no").exists()


def test_a_file_where_the_folder_should_be_is_an_error(tmp_path):
    (tmp_path / "plain").write_text("a file")
    target = tmp_path / "plain" / "shot.png"
    line = one_error_line(orbitview(TEAPOT, "--screenshot", target))
    assert line.endswith(f"{tmp_path / 'plain'} is not a folder (give a path in a folder)")


@pytest.mark.egl
def test_a_relative_name_writes_into_the_current_folder(tmp_path):
    result = orbitview(TEAPOT, "--screenshot", "shot.png", "--size", "64x48", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert Image.open(tmp_path / "shot.png").format == "PNG"


@pytest.mark.egl
@pytest.mark.parametrize(
    ("name", "kind"),
    [
        ("shot.png", "PNG"),
        ("shot.jpg", "JPEG"),
        ("shot.JPEG", "JPEG"),
        ("shot.webp", "WEBP"),
        ("shot.bmp", "BMP"),
        ("shot.tif", "TIFF"),
    ],
)
def test_the_extension_picks_the_format_written(tmp_path, name, kind):
    out = tmp_path / name
    result = orbitview(TEAPOT, "--screenshot", out, "--size", "64x48", "--background", "white")
    assert result.returncode == 0, result.stderr
    with Image.open(out) as image:
        assert image.format == kind and image.size == (64, 48)
        pixels = np.asarray(image.convert("RGB")).astype(int)
    assert pixels[0, 0].min() > 240 and pixels.min() < 150  # white, and the teapot on it
    assert [p.name for p in tmp_path.iterdir()] == [name]  # no hidden partial file left


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--frames", "10"], "--frames is for --turntable and --tour videos (add --turntable "
         "or --tour, or leave it out)"),
        (["--fps", "24"], "--fps is for --turntable and --tour videos"),
        (["--loop"], "--loop is for --turntable and --tour videos"),
        (["--frames", "10", "--fps", "24", "--loop"],
         "--frames, --fps and --loop are for --turntable and --tour videos (add --turntable "
         "or --tour, or leave them out)"),
        (["--output", "spin.gif"], "spin.gif: --output writes a video: it needs --turntable"),
    ],
)  # fmt: skip
def test_video_options_without_a_video_are_an_error(tmp_path, options, message):
    line = one_error_line(
        orbitview(TEAPOT, "--screenshot", tmp_path / "s.png", *options, cwd=tmp_path)
    )
    assert line.startswith("orbitview: error: ") and message in line
    assert not (tmp_path / "s.png").exists()


def test_video_options_are_an_error_for_the_window_too(tmp_path):
    """Refused before any window opens: no display is needed to get the message."""
    line = one_error_line(orbitview(TEAPOT, "--frames", "10", cwd=tmp_path))
    assert "--frames is for --turntable and --tour videos" in line


@pytest.mark.egl
def test_a_screenshot_draws_the_gpu_copy_alone_and_the_same_picture():
    """A one-shot screenshot empties the model's vertex arrays once uploaded (a big mesh's
    CPU copy would add to the peak of the draw): the picture is the same pixels."""
    from orbitview.gl.offscreen import OffscreenRenderer
    from orbitview.io.loader import load

    model = load(DATA / "fandisk.obj")
    with OffscreenRenderer((320, 240)) as offscreen:
        offscreen.set_model(model)
        camera = offscreen.default_camera()
        before = offscreen.render(camera)
        model.empty_vertex_arrays()  # what the screenshot command does once uploaded
        after = offscreen.render(camera)
    surface = model.primitives[0]
    assert len(surface.positions) == len(surface.indices) == 0
    assert surface.normals is not None and surface.normals.shape == (0, 3)
    assert (before != 0).any() and np.array_equal(before, after)
