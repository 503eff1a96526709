"""The benchmark's frame log: a timestamped line per event worth timing (ORBITVIEW_FRAME_LOG).

The benchmarks start the window with ORBITVIEW_FRAME_LOG=FILE and read the lines
back: `model N`, `crease-normals`, `reduced-detail N`, `solids N`, `moving|rest fast|full
SECONDS` per frame and `present SECONDS`, `drawing SECONDS` between the batches of a
slow frame, each after `time.monotonic()`. Without the variable nothing is written.
"""

from __future__ import annotations

import os
import time
from typing import TextIO

ENVIRONMENT = "ORBITVIEW_FRAME_LOG"


class FrameLog:
    """Lines appended (and flushed) to a file, or nowhere."""

    def __init__(self, file: TextIO | None = None) -> None:
        self.file = file

    @classmethod
    def from_environment(cls) -> FrameLog:
        """The log the ORBITVIEW_FRAME_LOG variable names (appended to), or none."""
        path = os.environ.get(ENVIRONMENT)
        return cls(open(path, "a", encoding="utf-8") if path else None)

    @property
    def enabled(self) -> bool:
        return self.file is not None

    def write(self, line: str) -> None:
        if self.file is not None:
            self.file.write(f"{time.monotonic():.4f} {line}\n")
            self.file.flush()

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None
