"""The mouse bindings, as data, and GLFW's integer codes for buttons and modifiers.

Codes are GLFW's (without importing glfw): buttons LEFT 0, RIGHT 1, MIDDLE 2; actions
RELEASE 0, PRESS 1; modifier bits SHIFT 1, CONTROL 2, ALT 4, SUPER 8. The window's help,
`--help` and the README print `BINDINGS`; the manipulator looks drags up in it.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

LEFT, RIGHT, MIDDLE = 0, 1, 2
RELEASE, PRESS = 0, 1
MOD_SHIFT, MOD_CONTROL, MOD_ALT, MOD_SUPER = 1, 2, 4, 8
MOD_MASK = MOD_SHIFT | MOD_CONTROL | MOD_ALT | MOD_SUPER  # caps/num lock bits ignored


class Action(Enum):
    ROTATE = "rotate"
    PAN = "pan"
    ZOOM = "zoom"
    ZOOM_TO_CURSOR = "zoom to cursor"
    NONE = "none"


class Binding(NamedTuple):
    input: str
    mods: int
    action: Action
    description: str


#: The mouse bindings, as data: the window's help and the README print this table.
BINDINGS: tuple[Binding, ...] = (
    Binding("left drag", 0, Action.ROTATE, "rotate (trackball, arcball or turntable mode)"),
    Binding("left drag", MOD_SHIFT, Action.PAN, "pan: the point under the cursor follows it"),
    Binding("middle drag", 0, Action.PAN, "pan: the point under the cursor follows it"),
    Binding("right drag", 0, Action.ZOOM, "zoom: drag up moves closer, down moves away"),
    Binding("wheel", 0, Action.ZOOM, "zoom: one step per notch, up moves closer"),
    Binding("wheel", MOD_CONTROL, Action.ZOOM_TO_CURSOR, "zoom toward the point under the cursor"),
)
_BUTTON_INPUTS = {LEFT: "left drag", RIGHT: "right drag", MIDDLE: "middle drag"}
_MOD_NAMES = ((MOD_SHIFT, "Shift"), (MOD_CONTROL, "Ctrl"), (MOD_ALT, "Alt"), (MOD_SUPER, "Super"))


_DEFAULT_TABLE = {(b.input, b.mods): b.action for b in BINDINGS}


def binding_for(input_name: str, mods: int) -> Action:
    """The action for an input under modifier bits: an exact match, else the plain binding."""
    mods &= MOD_MASK
    return _DEFAULT_TABLE.get((input_name, mods), _DEFAULT_TABLE.get((input_name, 0), Action.NONE))


def mods_label(mods: int) -> str:
    """'Shift+Ctrl' style label for modifier bits; '' for none."""
    return "+".join(name for bit, name in _MOD_NAMES if mods & bit)


def binding_label(binding: Binding) -> str:
    """'Shift+left drag' style label of one binding."""
    return f"{mods_label(binding.mods)}+{binding.input}" if binding.mods else binding.input


def bindings_markdown(bindings: tuple[Binding, ...] = BINDINGS) -> str:
    """The mouse bindings alone as a markdown table (`keys.bindings_markdown` is the whole
    table that `--help` and the README print)."""
    rows = ["| Input | Action |", "| --- | --- |"]
    rows += [f"| {binding_label(b)} | {b.description} |" for b in bindings]
    return "\n".join(rows) + "\n"
