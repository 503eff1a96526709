"""The progress bar of multi-frame work (videos, batch renders), on stderr."""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any


def progress_bar(
    iterable: Iterable[Any], total: int | None, desc: str, unit: str, delay: float = 0.0
) -> Any:
    """A tqdm bar on stderr (a count, if no `total`), shown after `delay` seconds. Where
    stderr is a log file rather than a terminal, it updates every 10 s instead of ten
    times a second: each update is a line's worth of text."""
    from tqdm import tqdm

    interactive = sys.stderr.isatty()
    return tqdm(
        iterable,
        total=total,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        leave=True,
        mininterval=0.1 if interactive else 10.0,
        dynamic_ncols=interactive,
        delay=delay,
    )
