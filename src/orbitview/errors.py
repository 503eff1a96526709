"""Errors a user can act on, and how they are printed.

Every problem with the user's input becomes an `OrbitviewError` that the CLI prints as
one line: `orbitview: error: FILE: what is wrong (what to try)`, exit status 2. Anything
else is an internal error (exit status 1); `--debug` shows its traceback.
"""

from __future__ import annotations

import sys
from pathlib import Path

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2


class OrbitviewError(Exception):
    """A problem the user can fix: bad input, a missing file, no display or EGL."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, path: str | Path | None = None, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.path = None if path is None else str(path)
        self.hint = hint

    def __str__(self) -> str:
        text = self.message if self.path is None else f"{self.path}: {self.message}"
        return f"{text} ({self.hint})" if self.hint else text


class LoadError(OrbitviewError):
    """A mesh file that cannot be read or holds nothing to draw."""


class ContextError(OrbitviewError):
    """No OpenGL context could be made: no EGL library, no display, too old a driver."""


def warn(message: str, path: str | Path | None = None) -> None:
    """Print one recoverable problem: `orbitview: warning: FILE: message`."""
    text = message if path is None else f"{path}: {message}"
    print(f"orbitview: warning: {text}", file=sys.stderr)


def counted(number: int, noun: str) -> str:
    """'1 view', '2 views', '3 meshes': a count in a message."""
    if number == 1:
        return f"1 {noun}"
    plural = noun + "es" if noun.endswith(("s", "sh", "ch", "x")) else noun + "s"
    return f"{number:,} {plural}"


def format_error(error: BaseException | str) -> str:
    """The one line the user sees for `error`."""
    return f"orbitview: error: {error}"


def print_error(error: BaseException | str) -> None:
    """Print `format_error(error)` on stderr: an error the program survives or exits on."""
    print(format_error(error), file=sys.stderr)
