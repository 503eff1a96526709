"""The keyboard bindings of the window, as one table of data.

Key codes are GLFW's integers (letters are their upper-case ASCII codes), so this module
needs no glfw import: the window passes its key callback's arguments straight through,
and the help screen, `--help` and the README print the same table.
"""

from __future__ import annotations

from typing import NamedTuple

from orbitview.camera.bindings import (  # noqa: F401  (RELEASE, PRESS: the window's codes too)
    BINDINGS,
    MOD_ALT,
    MOD_CONTROL,
    MOD_SHIFT,
    MOD_SUPER,
    PRESS,
    RELEASE,
    binding_label,
)
from orbitview.camera.bindings import MOD_MASK as _MODS  # not caps/num lock

REPEAT = 2

KEY_ESCAPE, KEY_ENTER = 256, 257
KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 262, 263, 264, 265
KEY_PAGE_UP, KEY_PAGE_DOWN = 266, 267
KEY_F1, KEY_F12 = 290, 301
KEY_KP_0 = 320
KEY_MINUS, KEY_EQUAL, KEY_KP_SUBTRACT, KEY_KP_ADD = 45, 61, 333, 334
KEY_LEFT_SHIFT, KEY_LEFT_CONTROL, KEY_LEFT_ALT, KEY_LEFT_SUPER = 340, 341, 342, 343
KEY_RIGHT_SHIFT, KEY_RIGHT_CONTROL, KEY_RIGHT_ALT, KEY_RIGHT_SUPER = 344, 345, 346, 347

#: The modifier keys and the GLFW modifier bit each one holds down.
MODIFIER_KEYS = {
    KEY_LEFT_SHIFT: MOD_SHIFT,
    KEY_RIGHT_SHIFT: MOD_SHIFT,
    KEY_LEFT_CONTROL: MOD_CONTROL,
    KEY_RIGHT_CONTROL: MOD_CONTROL,
    KEY_LEFT_ALT: MOD_ALT,
    KEY_RIGHT_ALT: MOD_ALT,
    KEY_LEFT_SUPER: MOD_SUPER,
    KEY_RIGHT_SUPER: MOD_SUPER,
}


def fkey(n: int) -> int:
    """GLFW code of function key Fn."""
    return KEY_F1 + n - 1


class KeyBinding(NamedTuple):
    key: int
    mods: int
    command: str
    label: str
    description: str


def _k(char: str) -> int:
    return ord(char.upper())


_VIEW_KEYS = (("1", "front"), ("3", "right"), ("7", "top"), ("9", "iso"))
_OPPOSITE = {"front": "back", "right": "left", "top": "bottom"}


def _view_bindings() -> list[KeyBinding]:
    out = []
    for digit, view in _VIEW_KEYS:
        out.append(KeyBinding(_k(digit), 0, f"view {view}", digit, f"{view} view"))
        out.append(
            KeyBinding(KEY_KP_0 + int(digit), 0, f"view {view}", f"keypad {digit}", f"{view} view")
        )
        if view in _OPPOSITE:
            other = _OPPOSITE[view]
            out.append(
                KeyBinding(
                    _k(digit), MOD_CONTROL, f"view {other}", f"Ctrl+{digit}", f"{other} view"
                )
            )
    return out


def _bookmark_bindings() -> list[KeyBinding]:
    out = []
    for n in range(1, 10):
        out.append(KeyBinding(fkey(n), 0, f"recall {n}", "F1-F9", "recall a bookmark (animated)"))
        out.append(
            KeyBinding(
                fkey(n), MOD_CONTROL, f"save {n}", "Ctrl+F1-F9", "save the view as a bookmark"
            )
        )
    return out


KEY_BINDINGS: tuple[KeyBinding, ...] = (
    KeyBinding(_k("r"), 0, "reset", "R", "reset the view to the start"),
    KeyBinding(KEY_ENTER, 0, "reset", "Enter", "reset the view to the start"),
    KeyBinding(_k("f"), 0, "fit", "F", "fit the model in the window, keep the direction"),
    *_view_bindings(),
    KeyBinding(_k("5"), 0, "projection", "5", "toggle perspective / orthographic"),
    KeyBinding(_k("o"), 0, "projection", "O", "toggle perspective / orthographic"),
    KeyBinding(_k("m"), 0, "mode", "M", "cycle rotation: trackball, arcball, turntable"),
    KeyBinding(_k("w"), 0, "wireframe", "W", "wireframe overlay on / off"),
    KeyBinding(_k("s"), 0, "shading", "S", "flat / smooth shading"),
    KeyBinding(_k("c"), 0, "culling", "C", "back-face culling on / off"),
    KeyBinding(_k("x"), 0, "axes", "X", "axes gizmo on / off"),
    KeyBinding(_k("g"), 0, "grid", "G", "ground grid on / off"),
    KeyBinding(_k("i"), 0, "inertia", "I", "spin after a flick on / off"),
    KeyBinding(KEY_EQUAL, 0, "bigger points", "+ / =", "bigger points (point clouds)"),
    KeyBinding(KEY_KP_ADD, 0, "bigger points", "+ / =", "bigger points (point clouds)"),
    KeyBinding(KEY_EQUAL, MOD_SHIFT, "bigger points", "+ / =", "bigger points (point clouds)"),
    KeyBinding(KEY_MINUS, 0, "smaller points", "-", "smaller points"),
    KeyBinding(KEY_KP_SUBTRACT, 0, "smaller points", "-", "smaller points"),
    KeyBinding(_k("p"), 0, "screenshot", "P", "screenshot (PNG named by time)"),
    KeyBinding(KEY_F12, 0, "screenshot", "F12", "screenshot (PNG named by time)"),
    KeyBinding(_k("c"), MOD_CONTROL, "copy camera", "Ctrl+C", "copy the camera as JSON"),
    KeyBinding(_k("v"), MOD_CONTROL, "paste camera", "Ctrl+V", "paste a camera from JSON"),
    KeyBinding(_k("z"), MOD_CONTROL, "undo", "Ctrl+Z", "undo the last camera move"),
    KeyBinding(_k("y"), MOD_CONTROL, "redo", "Ctrl+Y", "redo the camera move"),
    KeyBinding(_k("z"), MOD_CONTROL | MOD_SHIFT, "redo", "Ctrl+Shift+Z", "redo the camera move"),
    *_bookmark_bindings(),
    KeyBinding(_k("t"), 0, "tour", "T", "play / stop a looped tour through the bookmarks"),
    KeyBinding(_k("n"), 0, "snap", "N", "snap to standard views after a drag on / off"),
    KeyBinding(KEY_RIGHT, 0, "next", "Right / PageDown", "next file"),
    KeyBinding(KEY_PAGE_DOWN, 0, "next", "Right / PageDown", "next file"),
    KeyBinding(KEY_LEFT, 0, "previous", "Left / PageUp", "previous file"),
    KeyBinding(KEY_PAGE_UP, 0, "previous", "Left / PageUp", "previous file"),
    KeyBinding(_k("h"), 0, "help", "H", "show this table over the picture (H hides it)"),
    KeyBinding(_k("q"), 0, "quit", "Q / Esc", "quit"),
    KeyBinding(KEY_ESCAPE, 0, "quit", "Q / Esc", "quit"),
)

_LOOKUP = {(b.key, b.mods): b.command for b in KEY_BINDINGS}


def command_for(key: int, mods: int) -> str | None:
    """The command bound to a key with these GLFW modifier bits, if any."""
    return _LOOKUP.get((key, mods & _MODS))


def bindings_rows() -> list[tuple[str, str]]:
    """(keys, what they do), one row per distinct description, in table order."""
    rows: dict[str, list[str]] = {}
    for b in KEY_BINDINGS:
        labels = rows.setdefault(b.description, [])
        if b.label not in labels:
            labels.append(b.label)
    return [(" / ".join(labels), text) for text, labels in rows.items()]


def mouse_rows() -> list[tuple[str, str]]:
    """The manipulator's mouse bindings plus the window's double-click."""
    rows = [(binding_label(b), b.description) for b in BINDINGS]
    rows.append(
        (
            "double-click",
            "rotate about the clicked point, which stays put (background: the centre again)",
        )
    )
    return rows


def bindings_text() -> str:
    """The whole table (mouse, then keys) as plain text, for H and --help."""
    rows = mouse_rows() + bindings_rows()
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k.ljust(width)}  {text}" for k, text in rows)


def bindings_markdown() -> str:
    """The whole table as markdown, for the README."""
    lines = ["| input | action |", "|---|---|"]
    lines += [f"| {k} | {text} |" for k, text in mouse_rows() + bindings_rows()]
    return "\n".join(lines)
