"""Where the window's screenshot key writes by default: the pictures folder, found as
xdg-user-dirs says, in a home folder made for each test (real files, a real window)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from orbitview.cli.options import pictures_dir

DATA = Path(__file__).parent / "data"


def home_with(tmp_path: Path, user_dirs: str | None = None, *folders: str) -> dict[str, str]:
    """A fake HOME holding `folders` and, if given, ~/.config/user-dirs.dirs."""
    home = tmp_path / "home"
    home.mkdir()
    for folder in folders:
        (home / folder).mkdir(parents=True)
    if user_dirs is not None:
        (home / ".config").mkdir(exist_ok=True)
        (home / ".config" / "user-dirs.dirs").write_text(user_dirs)
    return {"HOME": str(home)}


USER_DIRS = """\
# This file is written by xdg-user-dirs-update
XDG_DESKTOP_DIR="$HOME/Desktop"
XDG_PICTURES_DIR="$HOME/Bilder"
"""


def test_the_folder_user_dirs_names(tmp_path):
    env = home_with(tmp_path, USER_DIRS, "Bilder", "Pictures")
    assert pictures_dir(env) == Path(env["HOME"]) / "Bilder"


def test_an_absolute_path_in_user_dirs(tmp_path):
    elsewhere = tmp_path / "shared pictures"
    elsewhere.mkdir()
    env = home_with(tmp_path, f'XDG_PICTURES_DIR="{elsewhere}"\n', "Pictures")
    assert pictures_dir(env) == elsewhere


def test_user_dirs_under_xdg_config_home(tmp_path):
    env = home_with(tmp_path, None, "Bilder", "Pictures")
    config = tmp_path / "config"
    config.mkdir()
    (config / "user-dirs.dirs").write_text(USER_DIRS)
    assert pictures_dir({**env, "XDG_CONFIG_HOME": str(config)}) == Path(env["HOME"]) / "Bilder"


def test_home_itself_where_user_dirs_says_home(tmp_path):
    """xdg-user-dirs writes "$HOME" for a folder the user turned off."""
    env = home_with(tmp_path, 'XDG_PICTURES_DIR="$HOME"\n', "Pictures")
    assert pictures_dir(env) == Path(env["HOME"])


def test_pictures_when_user_dirs_names_a_missing_folder(tmp_path):
    env = home_with(tmp_path, USER_DIRS, "Pictures")  # no Bilder
    assert pictures_dir(env) == Path(env["HOME"]) / "Pictures"


def test_the_environment_variable_without_user_dirs(tmp_path):
    shots = tmp_path / "shots"
    shots.mkdir()
    env = home_with(tmp_path, None, "Pictures")
    assert pictures_dir({**env, "XDG_PICTURES_DIR": str(shots)}) == shots


def test_pictures_without_user_dirs(tmp_path):
    env = home_with(tmp_path, None, "Pictures")
    assert pictures_dir(env) == Path(env["HOME"]) / "Pictures"


def test_the_current_folder_without_either(tmp_path, monkeypatch):
    env = home_with(tmp_path, "this line is not a variable\n")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert pictures_dir(env) == work


@pytest.mark.display
def test_the_screenshot_key_writes_into_pictures_by_default(xserver, tmp_path):
    """The real window, started in a 'repository' with a fake HOME: P writes to ~/Pictures,
    and nothing lands in the folder the window was started in."""
    from xvfb import missing_tools, wait_for

    if missing_tools("xdotool"):
        pytest.skip("needs xdotool")
    env = {**xserver.env(), **home_with(tmp_path, None, "Pictures"), "PYTHONUNBUFFERED": "1"}
    env.pop("XDG_CONFIG_HOME", None)
    env.pop("XDG_PICTURES_DIR", None)
    pictures = Path(env["HOME"]) / "Pictures"
    repository = tmp_path / "repository"
    repository.mkdir()
    out, err = tmp_path / "stdout.txt", tmp_path / "stderr.txt"
    with open(out, "w") as stdout, open(err, "w") as stderr:
        process = subprocess.Popen(
            [sys.executable, "-m", "orbitview", str(DATA / "teapot.stl"), "--size", "320x240"],
            cwd=repository,
            env=env,
            stdout=stdout,
            stderr=stderr,
        )
    try:

        def window() -> str:
            assert process.poll() is None, err.read_text()
            found = subprocess.run(
                ["xdotool", "search", "--pid", str(process.pid), "--name", "teapot.stl"],
                env=env, capture_output=True, text=True, check=False,
            )  # fmt: skip
            title = subprocess.run(
                ["xdotool", "getwindowname", found.stdout.split()[0]],
                env=env, capture_output=True, text=True, check=False,
            ).stdout if found.stdout.split() else ""  # fmt: skip
            return found.stdout.split()[0] if title.startswith("teapot.stl") else ""

        window_id = wait_for(window, 60, "the window's first frame")
        subprocess.run(["xdotool", "key", "--window", window_id, "p"], env=env, check=True)
        shot = wait_for(
            lambda: [p for p in pictures.glob("orbitview-*.png") if not p.name.startswith(".")],
            60,
            "the screenshot in ~/Pictures",
        )[0]
        wait_for(lambda: "screenshot saved to" in out.read_text(), 60, "its line on stdout")
        assert re.search(rf"screenshot saved to {re.escape(str(shot))}\n", out.read_text())
        assert list(repository.iterdir()) == []
    finally:
        process.kill()
        process.wait(timeout=30)
