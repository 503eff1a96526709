"""The browser's events, as jupyter_rfb sends them, mapped onto the input values.

jupyter_rfb's vocabulary: buttons 1 (left), 2 (right), 3 (middle); modifiers as names
("Shift", "Control", "Alt", "Meta"); keys as the DOM's `KeyboardEvent.key` ("a", "A",
"1", "F3", "Escape", "ArrowLeft", "+"); positions in CSS pixels from the top-left
corner; the wheel's `dy` in CSS pixels, positive when it turns toward the user (about 100
a notch in Chromium). The manipulator and the key table speak `camera.inputs`: here the
one is turned into the other, nothing else. The browser reports the key itself, so the
keypad's digits arrive as the digits (the same commands).
"""

from __future__ import annotations

from collections.abc import Iterable

from orbitview.camera.inputs import Key, Modifier, MouseButton, function_key

#: jupyter_rfb's button numbers.
BUTTONS = {1: MouseButton.LEFT, 2: MouseButton.RIGHT, 3: MouseButton.MIDDLE}
MODIFIERS = {
    "Shift": Modifier.SHIFT,
    "Control": Modifier.CONTROL,
    "Alt": Modifier.ALT,
    "Meta": Modifier.SUPER,
}
#: The DOM's names of the keys that are not one character.
NAMED_KEYS = {
    "Escape": Key.ESCAPE,
    "Enter": Key.ENTER,
    "ArrowRight": Key.RIGHT,
    "ArrowLeft": Key.LEFT,
    "PageUp": Key.PAGE_UP,
    "PageDown": Key.PAGE_DOWN,
    "Shift": Key.LEFT_SHIFT,
    "Control": Key.LEFT_CONTROL,
    "Alt": Key.LEFT_ALT,
    "Meta": Key.LEFT_SUPER,
    **{f"F{n}": function_key(n) for n in range(1, 13)},
}
#: One-character keys that are not a letter or a digit ("+" is Shift and "=").
SYMBOL_KEYS = {"-": Key.MINUS, "=": Key.EQUAL, "+": Key.EQUAL}
#: The wheel's CSS pixels per notch (Chromium and Firefox scroll 100 a notch).
PIXELS_PER_NOTCH = 100.0


def button_of(number: int) -> MouseButton | None:
    """The mouse button of jupyter_rfb's number, None for the ones nothing binds."""
    return BUTTONS.get(number)


def modifiers_of(names: Iterable[str]) -> Modifier:
    """The modifier bits of jupyter_rfb's modifier names."""
    bits = Modifier(0)
    for name in names:
        bits |= MODIFIERS.get(name, Modifier(0))
    return bits


def key_of(name: str) -> int | None:
    """The key code of a DOM key name: a `Key`, a letter's or digit's upper-case ASCII
    code, or None (a key no binding can name)."""
    if name in NAMED_KEYS:
        return NAMED_KEYS[name]
    if name in SYMBOL_KEYS:
        return SYMBOL_KEYS[name]
    if len(name) == 1 and name.isascii() and name.isalnum():
        return ord(name.upper())
    return None


def wheel_notches(dy: float) -> float:
    """The wheel's turn in notches, GLFW's sign (up, away from the user, is positive)."""
    return -float(dy) / PIXELS_PER_NOTCH
