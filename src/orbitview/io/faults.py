"""How a failed load reaches the user (`loader.load_file` asks once the read is over): one
`LoadError` for a file that changed while it was read, one for running out of memory on
any path, a header check's "looks truncated" as the hint of a reader's error; and what
libraries warned meanwhile as one line (the model's warning, or an error's notes, which
`--debug` shows with the traceback), never raw on stderr.
"""

from __future__ import annotations

import warnings
from typing import Any

from orbitview.errors import LoadError, counted
from orbitview.io.headers import TRUNCATED
from orbitview.io.paths import first_line
from orbitview.io.probe import Probe


def too_large(where: Any) -> LoadError:
    """The one error for a file or an object too large for the memory there is."""
    return LoadError("too large to load into memory", where, "try a smaller or decimated copy")


def failure(
    facts: Probe,
    now: tuple[int, ...],
    error: Exception | None,
    notes: list[str],
    said: list[warnings.WarningMessage],
) -> Exception:
    """The exception to raise for a load that failed with `error` (None: it did not), or
    whose file's stamp is `now` (`()`: gone) where the probe's differs: it changed while it
    was read. `notes`: the header check's warnings, `said`: what was warned meanwhile."""
    if now != facts.stamp:
        if not now:
            how = "removed"
        elif now[0] != facts.size:
            how = f"{facts.size:,} bytes, now {now[0]:,}"
        else:
            how = "rewritten in place"
        changed = LoadError(
            f"changed while it was read ({how})",
            facts.path,
            "it is being written or replaced: wait until that has finished, then try again",
        )
        changed.__cause__ = error
        return changed
    assert error is not None
    for warning in said if hasattr(error, "add_note") else []:  # Python 3.11 and later
        error.add_note(f"warned meanwhile: {warning.category.__name__}: {warning.message}")
    if isinstance(error, MemoryError):
        return too_large(facts.path)
    truncated = [note for note in notes if note.startswith(TRUNCATED)]
    if isinstance(error, LoadError) and truncated:  # the check's "looks truncated"
        error.hint = "; ".join(truncated)  # explains it best
    return error


def said_line(said: list[warnings.WarningMessage]) -> str:
    """What libraries warned while a file was read, as one of its warnings."""
    more = f" (and {counted(len(said) - 1, 'more warning')})" if len(said) > 1 else ""
    return f"while it was read: {first_line(said[0].message)}{more}"
