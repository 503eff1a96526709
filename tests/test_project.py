"""The project's own promises: CI runs exactly the test command the README gives, and
the docs' From Python lists every public name, which `dir(orbitview)` shows."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).parent.parent


def readme_commands() -> list[str]:
    """The one-line shell commands of README.md's ```sh blocks."""
    blocks = re.findall(r"```sh\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    return [
        line.strip()
        for block in blocks
        for line in block.splitlines()
        if line.strip() and not line.startswith("#")
    ]


def test_ci_runs_the_readme_test_command_verbatim():
    test_command = next(c for c in readme_commands() if c.endswith("python -m pytest"))
    ci_lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_command in ci_lines


def test_the_readme_install_and_run_command_starts_the_bundled_viewer():
    assert (
        "python3 -m venv .venv && . .venv/bin/activate && pip install . && orbitview"
        in readme_commands()
    )


def test_every_public_name_imports_and_the_docs_list_it():
    import orbitview

    readme = (ROOT / "docs" / "python.md").read_text()
    section = readme[readme.index("# From Python\n") :]
    for name in orbitview.__all__:
        try:
            assert getattr(orbitview, name) is not None, name
        except ImportError as error:  # an optional extra's name, the extra not installed
            assert "pip install" in str(error), (name, error)
        assert re.search(rf"`(orbitview\.)?{re.escape(name)}[`(]", section), (
            f"orbitview.{name} is not in docs/python.md (From Python)"
        )


def test_dir_lists_the_public_names_before_any_is_imported():
    """Tab completion (IPython, the REPL) reads `dir()`: the lazy names must be in it while
    none of the heavy modules is loaded yet."""
    import subprocess
    import sys

    script = (
        "import sys, orbitview\n"
        "names = dir(orbitview)\n"
        "missing = set(orbitview.__all__) - set(names)\n"
        "assert not missing, missing\n"
        "assert 'import_module' not in names and 'Any' not in names, names\n"
        "assert not {'trimesh', 'moderngl', 'glfw'} & set(sys.modules), 'imported too early'\n"
        "print(len(names))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr


#: Packages orbitview may use but does not depend on (extras, the test extra).
OPTIONAL = ("scipy", "watchfiles", "ray", "pyarrow", "fsspec", "aiohttp", "imageio", "jupyter_rfb")


def test_a_screenshot_and_the_help_need_none_of_the_optional_packages(tmp_path):
    """The base install has none of the extras: with each of them made unimportable, a
    screenshot is drawn and `--help` prints (an import of one at start would break a
    plain `pip install .`, and slow every start: scipy alone is 0.3 s)."""
    import os
    import subprocess
    import sys

    hidden = tmp_path / "hidden"
    hidden.mkdir()
    for name in OPTIONAL:
        (hidden / f"{name}.py").write_text(f"raise ImportError('{name} is not installed')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(hidden), *sys.path])}
    data = Path(__file__).parent / "data"
    picture = tmp_path / "box.png"
    for command in (
        [str(data / "bunny.ply"), "--screenshot", str(picture), "--size", "160x120"],
        ["--help"],
    ):
        result = subprocess.run(
            [sys.executable, "-m", "orbitview", *command],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert result.returncode == 0, result.stderr
    assert picture.stat().st_size > 0
