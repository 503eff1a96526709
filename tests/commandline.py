"""The real command line in a child process, as the command-line tests run it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any


def orbitview(
    *args: object,
    timeout: float = 300,
    cwd: Path | None = None,
    stdin: str | None = None,
    **options: Any,
) -> subprocess.CompletedProcess:
    """`python -m orbitview ARGS`, output captured as text; stdin is empty unless given
    (a test must never wait on the terminal)."""
    feed = {"input": stdin} if stdin is not None else {"stdin": subprocess.DEVNULL}
    return subprocess.run(
        [sys.executable, "-m", "orbitview", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        **feed,
        **options,
    )
