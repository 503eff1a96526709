"""The `orbitview` command through a real subprocess: exit codes, messages, files."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

DATA = Path(__file__).parent / "data"


def orbitview(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orbitview", *args], capture_output=True, text=True, timeout=timeout
    )


def test_version():
    result = orbitview("--version")
    assert result.returncode == 0 and result.stdout.startswith("orbitview ")


def test_help_has_examples():
    result = orbitview("--help")
    assert result.returncode == 0
    assert "examples:" in result.stdout and "--screenshot" in result.stdout


def test_both_commands_say_the_crease_angle_that_is_used():
    from orbitview.cli.main import build_parser
    from orbitview.cli.options import crease_deg
    from orbitview.cli.render_options import build_parser as build_render_parser
    from orbitview.mesh.normals import DEFAULT_CREASE_DEG

    assert crease_deg(build_parser().parse_args([])) == DEFAULT_CREASE_DEG
    assert build_render_parser().parse_args(["x", "--out", "y"]).crease == DEFAULT_CREASE_DEG
    for parser in (build_parser(), build_render_parser()):
        assert f"default {DEFAULT_CREASE_DEG:g};" in " ".join(parser.format_help().split())


@pytest.mark.egl
def test_screenshot_of_the_bundled_model(tmp_path):
    out = tmp_path / "out.png"
    result = orbitview("--screenshot", str(out))
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out))
    assert image.shape == (720, 1280, 3)
    assert image.std() > 10  # a model, not a blank picture


@pytest.mark.egl
@pytest.mark.parametrize(
    "name",
    [
        "teapot.stl",
        "HalfDonut.stl",
        "fuze.obj",
        "cube_quads.ply",
        "pond.0.ply",
        "ballA.off",
        "BoxTextured.glb",
        "pyramids.3mf",
        "blue_cube.dae",
    ],
)
def test_screenshot_of_each_format(tmp_path, name):
    out = tmp_path / "shot.png"
    result = orbitview(
        str(DATA / name), "--screenshot", str(out), "--size", "200x150", "--background", "black"
    )
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out))
    assert image.shape == (150, 200, 3)
    assert (image.max(axis=2) > 30).mean() > 0.002  # something drawn on black


@pytest.mark.egl
def test_screenshot_from_a_zip_archive(tmp_path):
    import zipfile

    archive = tmp_path / "meshes.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.write(DATA / "teapot.stl", "teapot.stl")
    out = tmp_path / "zip.png"
    result = orbitview(str(archive), "--screenshot", str(out), "--size", "160x120")
    assert result.returncode == 0, result.stderr
    assert out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.stl", "--screenshot", "x.png"], "missing.stl: no such file"),
        ([str(DATA / "empty.stl"), "--screenshot", "x.png"], "contains no geometry"),
        ([str(DATA / "malformed.obj"), "--screenshot", "x.png"], "could not be read as .obj"),
        ([str(DATA / "README.md"), "--screenshot", "x.png"], "unknown file type '.md'"),
        ([str(DATA), "--screenshot", "x.png"], "is a directory"),
        (["--size", "12", "--screenshot", "x.png"], "size must look like 1280x720"),
        (["--background", "nocolour", "--screenshot", "x.png"], "colour must be"),
        ([str(DATA / "teapot.stl"), "--screenshot", "x.xyz"], "cannot write an image as '.xyz'"),
        ([str(DATA / "teapot.stl"), "--screenshot", str(DATA)], "is a folder, not an image file"),
        ([str(DATA / "teapot.stl"), "--crease", "nan"], "expected a finite number"),
        ([str(DATA / "teapot.stl"), "--crease", "-5"], "expected 0 to 180 degrees, got '-5'"),
        ([str(DATA / "teapot.stl"), "--point-size", "0"], "expected 1 to 40 pixels, got '0'"),
        ([str(DATA / "teapot.stl"), "--transition-ms", "nan"], "expected a finite number"),
        (
            [str(DATA / "teapot.stl"), "--turntable", "--fps", "inf", "--output", "x.gif"],
            "expected a finite number",
        ),
        (
            ["render", str(DATA / "teapot.stl"), "--out", str(DATA / "teapot.stl") + "/x"],
            "cannot make the output folder",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    result = subprocess.run(
        [sys.executable, "-m", "orbitview", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("orbitview: error: ") and message in lines[0]
    assert "Traceback" not in result.stderr


def test_debug_shows_the_traceback(tmp_path):
    result = orbitview(
        str(DATA / "malformed.obj"), "--screenshot", str(tmp_path / "x.png"), "--debug"
    )
    assert result.returncode == 2 and "Traceback" in result.stderr


@pytest.mark.egl
def test_unwritable_output_is_reported(tmp_path):
    result = orbitview(str(DATA / "teapot.stl"), "--screenshot", "/proc/x.png", "--size", "64x64")
    assert result.returncode == 2 and "/proc/x.png: cannot write the image" in result.stderr


def test_point_size_and_crease_ranges_match_the_renderer():
    from orbitview.cli.main import build_parser
    from orbitview.gl.frame import DEFAULT_POINT_SIZE, POINT_SIZE_RANGE

    parser = build_parser()
    option = next(a for a in parser._actions if "--point-size" in a.option_strings)
    assert f"default {DEFAULT_POINT_SIZE:g};" in option.help
    low, high = POINT_SIZE_RANGE
    assert option.type(str(low)) == low and option.type(str(high)) == high
    for bad in (str(low - 0.5), str(high + 1)):
        with pytest.raises(argparse.ArgumentTypeError, match="expected 1 to 40 pixels"):
            option.type(bad)


def test_the_usage_line_names_the_batch_command_and_folders():
    from orbitview.cli.main import build_parser

    usage = build_parser().format_usage()
    assert "orbitview [FILE_OR_FOLDER ...]" in usage
    assert "orbitview render DIR_OR_FILE ... --out DIR" in usage


def test_progress_updates_every_10_s_into_a_log_and_often_on_a_terminal(monkeypatch):
    import io

    from orbitview.io.progress import progress_bar

    for tty, interval in ((False, 10.0), (True, 0.1)):
        stream = io.StringIO()
        stream.isatty = lambda tty=tty: tty  # type: ignore[method-assign]
        monkeypatch.setattr(sys, "stderr", stream)
        bar = progress_bar(range(3), 3, "frames", "frame")
        assert bar.mininterval == interval
        assert list(bar) == [0, 1, 2]
        bar.close()


def test_a_big_file_says_it_is_loading_and_how_long_it_took(monkeypatch, capsys):
    from orbitview.cli import headless as cli
    from orbitview.cli.main import build_parser

    monkeypatch.setattr(cli, "BIG_FILE_BYTES", 1)  # the teapot counts as big
    args = build_parser().parse_args([str(DATA / "teapot.stl")])
    cli.load_model(DATA / "teapot.stl", args)
    err = capsys.readouterr().err
    assert "orbitview: loading teapot.stl (0 MiB)..." in err
    assert "orbitview: teapot.stl: 894 triangles loaded in " in err
    monkeypatch.setattr(cli, "BIG_FILE_BYTES", 256 * 2**20)
    cli.load_model(DATA / "teapot.stl", args)
    assert capsys.readouterr().err == ""  # small files load quietly


def test_the_old_views_file_option_says_its_new_name(tmp_path):
    """`orbitview FILE --views F.json` was the bookmarks file; `--views N` is now only
    `orbitview render`'s count of views."""
    for args in ([str(DATA / "teapot.stl"), "--views", "v.json"], ["--views"]):
        result = orbitview(*args)
        assert result.returncode == 2 and "Traceback" not in result.stderr
        (line,) = result.stderr.strip().splitlines()
        assert line.startswith("orbitview: error: --views FILE is now --bookmarks FILE")
    from orbitview.cli.main import build_parser

    assert build_parser().parse_args(["--bookmarks", "v.json"]).bookmarks == Path("v.json")


def test_both_commands_read_an_option_both_have_one_way():
    from orbitview.cli.main import build_parser
    from orbitview.cli.render_options import build_parser as build_render_parser

    for parser, before in ((build_parser(), []), (build_render_parser(), ["x", "--out", "y"])):
        for bad in ("95", "-90.5", "nan"):
            with pytest.raises(SystemExit):
                parser.parse_args([*before, "--elevation", bad])
        assert parser.parse_args([*before, "--elevation", "-90"]).elevation == -90
        assert parser.parse_args([*before]).up == "auto"


def test_the_render_commands_defaults_are_the_librarys():
    from orbitview.cli.render_options import build_parser, dataset_config
    from orbitview.dataset.config import DatasetConfig

    config = dataset_config(build_parser().parse_args(["meshes", "--out", "thumbs"]))
    assert config == DatasetConfig(["meshes"], "thumbs")
    given = build_parser().parse_args(
        ["m", "--out", "o", "--view", "iso", "--view", "top", "--manifest", "v.parquet", "-r"]
    )
    assert dataset_config(given) == DatasetConfig(
        ["m"], "o", standard_views=("iso", "top"), parquet=Path("v.parquet"), recursive=True
    )
