"""The project's own promises: CI runs exactly the test command the README gives, and
the README lists every public name."""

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


def test_every_public_name_imports_and_the_readme_lists_it():
    import orbitview

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("\n### From Python\n") :]
    section = section[: section.index("\n### ", 1)]
    for name in orbitview.__all__:
        try:
            assert getattr(orbitview, name) is not None, name
        except ImportError as error:  # an optional extra's name, the extra not installed
            assert "pip install" in str(error), (name, error)
        assert re.search(rf"`(orbitview\.)?{re.escape(name)}[`(]", section), (
            f"orbitview.{name} is not in the README's From Python"
        )
