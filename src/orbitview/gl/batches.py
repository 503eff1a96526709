"""One frame's draw calls in bounded batches, so that a frame that takes minutes can be
stopped within a fraction of a second.

A draw call only queues work: the GL does it later, in one stretch that Python cannot
interrupt (20,000 full-screen triangles took a minute on llvmpipe, deaf to SIGTERM). So
a frame is drawn in batches of primitives, in their order (the same pixels as one call),
and after each batch the GL is finished and the frame's `checkpoint` called: Python's
signal handlers run there, and a checkpoint may raise to stop the frame (a deadline, a
closed window). The first batch is small enough to be quick even if every triangle
covered the whole picture; each next one is sized by the time the last took, growing
fast, so a quick frame of a big mesh takes a handful of batches, and a small mesh one
call with no finish at all.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

#: Called between the batches of a frame with the seconds the frame has taken so far;
#: it may raise to stop the frame there.
Checkpoint = Callable[[float], None]

#: Seconds the command line lets one picture (or video frame) draw (`--draw-timeout`).
DEFAULT_DRAW_TIMEOUT = 300.0
#: How long one batch should take, in seconds: a signal is answered within about this.
BATCH_SECONDS = 0.1
#: Pixels the first batch may fill if each of its primitives covered the whole picture:
#: a tenth of a second on software GL at worst.
FIRST_BATCH_PIXELS = 1 << 26
#: The most a batch grows by over the last (the time of a small one is mostly overhead).
MAX_GROWTH = 16


class Batches:
    """The draw calls of one frame into a framebuffer of `pixels` pixels."""

    def __init__(self, ctx: Any, pixels: int, checkpoint: Checkpoint | None = None) -> None:
        self.ctx = ctx
        self.checkpoint = checkpoint
        self.started = time.perf_counter()
        self._since = self.started  # when the batch in hand began
        self._size = max(1, FIRST_BATCH_PIXELS // max(1, pixels))  # primitives a batch
        self._queued = 0  # primitives queued in the batch in hand

    def draw(self, vertex_array: Any, mode: int, corners: int) -> None:
        """`vertex_array.render(mode)`, in pieces that close batches where they fill up:
        `corners` vertices (or indices) make one primitive (3 for triangles)."""
        total = vertex_array.vertices // corners
        first = 0
        while first < total:
            count = min(total - first, self._size - self._queued)
            if first == 0 and count == total:
                vertex_array.render(mode)
            else:
                vertex_array.render(mode, vertices=count * corners, first=first * corners)
            first += count
            self._queued += count
            if self._queued >= self._size:
                self._close_batch()

    def _close_batch(self) -> None:
        """Finish the GL's work, size the next batch by how long this one took, and let
        the checkpoint (and Python's signal handlers) run."""
        self.ctx.finish()
        now = time.perf_counter()
        took = max(now - self._since, 1e-6)
        self._size = max(1, min(int(self._size * BATCH_SECONDS / took), self._size * MAX_GROWTH))
        self._queued = 0
        if self.checkpoint is not None:
            self.checkpoint(now - self.started)
        self._since = time.perf_counter()
