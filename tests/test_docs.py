"""The docs site's generated pages: the reference of every option and key is what
docs/gen_reference.py writes from the tables `--help` and the help overlay read now."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).parent.parent


def generator():
    spec = importlib.util.spec_from_file_location(
        "gen_reference", ROOT / "docs" / "gen_reference.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_reference_pages_are_what_the_tables_generate():
    gen = generator()
    for path, text in gen.pages().items():
        page = path.relative_to(ROOT)
        assert path.exists(), f"{page} is missing: run `{gen.REFRESH}`"
        assert path.read_text(encoding="utf-8") == text, (
            f"{page} is out of date (an option or a key changed): run `{gen.REFRESH}`"
        )


def test_the_reference_names_every_option_of_both_commands():
    """Not a copy of the page's text: the parsers' own flags, each in the options page."""
    import argparse

    from orbitview.app.keys import KEY_BINDINGS
    from orbitview.cli import main, render_options

    options = (ROOT / "docs" / "reference" / "options.md").read_text()
    for parser in (main.build_parser(), render_options.build_parser()):
        for action in parser._actions:
            if action.help == argparse.SUPPRESS:
                continue
            for flag in action.option_strings or [action.metavar]:
                assert f"`{flag}" in options or f", {flag}" in options, flag
    keys = (ROOT / "docs" / "reference" / "keys.md").read_text()
    for binding in KEY_BINDINGS:
        assert binding.label in keys and binding.description in keys, binding
