"""What the window tells its user: one line at a time, and the key table on request.

A line (a mode toggled, a bookmark saved, a file that failed) goes to the terminal as
before and is shown over the picture for `MESSAGE_SECONDS`, then fades out over
`FADE_SECONDS`, where someone using the window looks. H shows the key table over the
picture until H is pressed again. Times are `time.monotonic()` seconds.
"""

from __future__ import annotations

import time

from orbitview.app.keys import KEY_BINDINGS, bindings_text
from orbitview.errors import print_error
from orbitview.gl.frame import Ruler, TextPanel
from orbitview.gl.text import FADE_SECONDS, MESSAGE_SECONDS, message_alpha


def help_hint() -> str:
    """The one line a window prints as it opens: the key table itself (40 lines) is for
    H and `--help`, not for every start."""
    key = next(b.label for b in KEY_BINDINGS if b.command == "help")
    return f"press {key} in the window for the keys and the mouse (orbitview --help lists them)"


class Messages:
    """The line last said (and when) and whether the help table is shown."""

    def __init__(self) -> None:
        #: The line last said to the user, and when: shown until it has faded.
        self.current: tuple[str, float] | None = None
        self.help_shown = False
        #: A point (the centred frame) the message is about, marked while it shows.
        self.mark: tuple[float, float, float] | None = None

    def say(self, text: str, error: bool = False, echo: bool = True) -> None:
        """One line for the user: on the terminal (stderr for an error; `echo` False when
        it was printed already), and over the picture for a couple of seconds."""
        if echo and error:
            print_error(text)
        elif echo:
            print(f"orbitview: {text}", flush=True)
        self.current = (("error: " if error else "") + text, time.monotonic())
        self.mark = None

    def toggle_help(self) -> None:
        """H: the key table over the picture (and on the terminal), H again hides it."""
        self.help_shown = not self.help_shown
        if self.help_shown:
            print(f"orbitview controls:\n{bindings_text()}", flush=True)

    def panels(self, now: float | None = None, axes: bool = False) -> list[TextPanel]:
        """What is drawn over the picture: the help table, the message while it shows. The
        message hides nothing that was just turned on: it sits at the bottom left, or the
        bottom right while the axes gizmo (`axes`) is in the bottom-left corner; while the
        help is shown, it is the table's first line (in a small window the table fills
        the height: a message anywhere would cover its rows)."""
        message = None
        if self.current is not None:
            text, since = self.current
            alpha = message_alpha((time.monotonic() if now is None else now) - since)
            message = (text, alpha) if alpha > 0.0 else None
        if self.help_shown:
            table = tuple(bindings_text().splitlines())
            above = (message[0], "") if message else ()
            return [TextPanel(above + table, corner="centre")]
        if message is None:
            return []
        corner = "bottom-right" if axes else "bottom-left"
        return [TextPanel((message[0],), corner=corner, alpha=message[1])]

    def marks(self) -> tuple[Ruler, ...]:
        """The message's point as a mark over the model (a new rotation centre), until
        the message has gone."""
        if self.mark is None or self.current is None:
            return ()
        return (Ruler((self.mark,), ""),)

    def fading(self, now: float | None = None) -> bool:
        """True while the message fades out (frames are drawn then)."""
        if self.current is None:
            return False
        age = (time.monotonic() if now is None else now) - self.current[1]
        return MESSAGE_SECONDS < age < MESSAGE_SECONDS + FADE_SECONDS

    def expire(self, now: float | None = None) -> bool:
        """Forget the message once it has faded out; True then (one more frame, without
        it)."""
        if self.current is None:
            return False
        if message_alpha((time.monotonic() if now is None else now) - self.current[1]) > 0:
            return False
        self.current = None
        return True
