"""The mouse bindings, as data: which drag or wheel does what under which modifiers.

Inputs are the values of `orbitview.camera.inputs` (buttons, modifier bits). The window's
help, `--help` and the docs' keys page print `BINDINGS`; the manipulator looks drags up in it.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

from orbitview.camera.inputs import MODIFIER_MASK, Modifier, MouseButton


class Action(Enum):
    ROTATE = "rotate"
    PAN = "pan"
    ZOOM = "zoom"
    ZOOM_TO_CURSOR = "zoom to cursor"
    NONE = "none"


class Binding(NamedTuple):
    input: str
    mods: Modifier
    action: Action
    description: str


_NONE = Modifier(0)

#: The mouse bindings, as data: the window's help and the docs' keys page print this table.
BINDINGS: tuple[Binding, ...] = (
    Binding("left drag", _NONE, Action.ROTATE, "rotate (trackball, arcball or turntable mode)"),
    Binding("left drag", Modifier.SHIFT, Action.PAN, "pan: the point under the cursor follows it"),
    Binding("middle drag", _NONE, Action.PAN, "pan: the point under the cursor follows it"),
    Binding("right drag", _NONE, Action.ZOOM, "zoom: drag up moves closer, down moves away"),
    Binding("wheel", _NONE, Action.ZOOM, "zoom: one step per notch, up moves closer"),
    Binding(
        "wheel", Modifier.CONTROL, Action.ZOOM_TO_CURSOR, "zoom toward the point under the cursor"
    ),
)
#: The input name of each button's drag in `BINDINGS`.
BUTTON_INPUTS = {
    MouseButton.LEFT: "left drag",
    MouseButton.RIGHT: "right drag",
    MouseButton.MIDDLE: "middle drag",
}
_MOD_NAMES = (
    (Modifier.SHIFT, "Shift"),
    (Modifier.CONTROL, "Ctrl"),
    (Modifier.ALT, "Alt"),
    (Modifier.SUPER, "Super"),
)


_DEFAULT_TABLE = {(b.input, b.mods): b.action for b in BINDINGS}


def binding_for(input_name: str, mods: int) -> Action:
    """The action for an input under modifier bits: an exact match, else the plain binding."""
    mods &= MODIFIER_MASK
    return _DEFAULT_TABLE.get((input_name, mods), _DEFAULT_TABLE.get((input_name, 0), Action.NONE))


def mods_label(mods: int) -> str:
    """'Shift+Ctrl' style label for modifier bits; '' for none."""
    return "+".join(name for bit, name in _MOD_NAMES if mods & bit)


def binding_label(binding: Binding) -> str:
    """'Shift+left drag' style label of one binding."""
    return f"{mods_label(binding.mods)}+{binding.input}" if binding.mods else binding.input


def bindings_markdown(bindings: tuple[Binding, ...] = BINDINGS) -> str:
    """The mouse bindings alone as a markdown table (`keys.bindings_markdown` is the whole
    table that `--help` and the docs' keys page print)."""
    rows = ["| Input | Action |", "| --- | --- |"]
    rows += [f"| {binding_label(b)} | {b.description} |" for b in bindings]
    return "\n".join(rows) + "\n"
