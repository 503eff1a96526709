"""Write docs/reference/options.md and keys.md from the tables `--help` and the help overlay
(H) read: the rows of src/orbitview/cli/schema.py, as the two commands' parsers add them,
and src/orbitview/app/keys.py's KEY_BINDINGS. Nothing in those pages is written by hand, so
they cannot drift from the program; tests/test_docs.py fails when they are out of date.

    python docs/gen_reference.py          # rewrite the pages
    python docs/gen_reference.py --check  # exit 1 if a page differs from what it would write
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orbitview.app import keys
from orbitview.cli import main, render_options

DOCS = Path(__file__).resolve().parent
REFRESH = "python docs/gen_reference.py"
#: argparse wraps to the terminal's width (COLUMNS); the pages are the same everywhere.
WIDTH = 88
GENERATED = f"<!-- Generated: do not edit; `{REFRESH}` writes it again. -->"


def _cell(text: str) -> str:
    """Text that stays inside one cell of a markdown table."""
    return " ".join(text.split()).replace("|", "\\|")


def _formatter(parser: argparse.ArgumentParser) -> argparse.HelpFormatter:
    return parser.formatter_class(prog=parser.prog, width=WIDTH)


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = _formatter(parser)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def _options_tables(parser: argparse.ArgumentParser) -> list[str]:
    """One table per argparse group, in the order --help lists them (hidden options left
    out, as --help leaves them out)."""
    formatter = _formatter(parser)
    lines: list[str] = []
    for group in parser._action_groups:
        shown = [a for a in group._group_actions if a.help != argparse.SUPPRESS]
        if not shown:
            continue
        title = {"positional arguments": "arguments"}.get(group.title or "", group.title)
        lines += ["", f"### {title}", ""]
        if group.description:
            lines += [_cell(group.description), ""]
        lines += ["| option | what it does |", "|---|---|"]
        for action in shown:
            invocation = formatter._format_action_invocation(action)
            lines.append(f"| `{_cell(invocation)}` | {_cell(formatter._expand_help(action))} |")
    return lines


def _command(parser: argparse.ArgumentParser, title: str, epilog: str) -> list[str]:
    lines = [f"## `{title}`", ""]
    lines += ["```text", _usage(parser), "```", ""]
    lines.append(_cell(parser.description or ""))
    lines += _options_tables(parser)
    return [*lines, "", "```text", epilog.strip("\n"), "```"]


def options_page() -> str:
    lines = [
        GENERATED,
        "",
        "# Command-line options",
        "",
        "Every option of both commands, as `orbitview --help` and `orbitview render --help`"
        " print them (one table in `src/orbitview/cli/schema.py` makes the parsers, the help"
        " and this page).",
        "",
        *_command(main.build_parser(), "orbitview FILE ...", main.EXAMPLES),
        "",
        *_command(render_options.build_parser(), "orbitview render ...", render_options.EPILOG),
    ]
    return "\n".join(lines) + "\n"


def keys_page() -> str:
    lines = [
        GENERATED,
        "",
        "# Keys and mouse",
        "",
        "The window's bindings (the notebook widget's too), as H shows them over the picture"
        " and `orbitview --help` prints them (`src/orbitview/app/keys.py` and the"
        " manipulator's mouse bindings).",
        "",
        keys.bindings_markdown(),
    ]
    return "\n".join(lines) + "\n"


def pages() -> dict[Path, str]:
    """Each generated page's path and the text it should hold now."""
    return {
        DOCS / "reference" / "options.md": options_page(),
        DOCS / "reference" / "keys.md": keys_page(),
    }


def main_(argv: list[str]) -> int:
    check = "--check" in argv
    stale = []
    for path, text in pages().items():
        if path.exists() and path.read_text(encoding="utf-8") == text:
            continue
        stale.append(path)
        if not check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path.relative_to(DOCS.parent)}")
    if check and stale:
        names = ", ".join(str(p.relative_to(DOCS.parent)) for p in stale)
        print(f"{names}: out of date; run `{REFRESH}`", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main_(sys.argv[1:]))
