"""The key bindings table: the input values are GLFW's own codes, one command each, one
printed table."""

from __future__ import annotations

import glfw
import pytest

from orbitview.app import keys
from orbitview.camera.inputs import (
    MODIFIER_MASK,
    InputAction,
    Key,
    Modifier,
    MouseButton,
    function_key,
)


def test_key_codes_are_glfws():
    """The window passes GLFW's codes through as these values (app/window.py)."""
    for key in Key:
        assert key == getattr(glfw, f"KEY_{key.name.removeprefix('DIGIT_')}"), key.name
    for action in InputAction:
        assert action == getattr(glfw, action.name), action.name
    for bit in Modifier:
        assert bit == getattr(glfw, f"MOD_{bit.name}"), bit.name
    for n in range(1, 13):
        assert function_key(n) == getattr(glfw, f"KEY_F{n}")
    for digit in "1379":
        assert Key[f"KP_{digit}"] == getattr(glfw, f"KEY_KP_{digit}")
    assert MODIFIER_MASK == glfw.MOD_SHIFT | glfw.MOD_CONTROL | glfw.MOD_ALT | glfw.MOD_SUPER


def test_letters_and_digits_are_their_ascii_codes_as_in_glfw():
    for char in "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789":
        assert ord(char) == getattr(glfw, f"KEY_{char}")


def test_modifier_keys_hold_their_glfw_bits():
    expected = {
        glfw.KEY_LEFT_SHIFT: glfw.MOD_SHIFT,
        glfw.KEY_RIGHT_SHIFT: glfw.MOD_SHIFT,
        glfw.KEY_LEFT_CONTROL: glfw.MOD_CONTROL,
        glfw.KEY_RIGHT_CONTROL: glfw.MOD_CONTROL,
        glfw.KEY_LEFT_ALT: glfw.MOD_ALT,
        glfw.KEY_RIGHT_ALT: glfw.MOD_ALT,
        glfw.KEY_LEFT_SUPER: glfw.MOD_SUPER,
        glfw.KEY_RIGHT_SUPER: glfw.MOD_SUPER,
    }
    assert expected == keys.MODIFIER_KEYS


def test_manipulator_codes_are_glfws():
    assert MouseButton.LEFT == glfw.MOUSE_BUTTON_LEFT
    assert MouseButton.RIGHT == glfw.MOUSE_BUTTON_RIGHT
    assert MouseButton.MIDDLE == glfw.MOUSE_BUTTON_MIDDLE
    assert (InputAction.PRESS, InputAction.RELEASE) == (glfw.PRESS, glfw.RELEASE)
    assert Modifier.SHIFT == glfw.MOD_SHIFT
    assert Modifier.CONTROL == glfw.MOD_CONTROL
    assert Modifier.ALT == glfw.MOD_ALT
    assert Modifier.SUPER == glfw.MOD_SUPER


def test_every_bound_key_is_named():
    """Another front end maps its events to `Key`: every key of the table is one."""
    for binding in keys.KEY_BINDINGS:
        assert isinstance(binding.key, Key), binding
    assert set(keys.MODIFIER_KEYS) <= set(Key)


@pytest.mark.parametrize(
    ("key", "mods", "command"),
    [
        (glfw.KEY_R, 0, "reset"),
        (glfw.KEY_F, 0, "fit"),
        (glfw.KEY_1, 0, "view front"),
        (glfw.KEY_1, glfw.MOD_CONTROL, "view back"),
        (glfw.KEY_KP_7, 0, "view top"),
        (glfw.KEY_9, 0, "view iso"),
        (glfw.KEY_O, 0, "projection"),
        (glfw.KEY_M, 0, "mode"),
        (glfw.KEY_W, 0, "wireframe"),
        (glfw.KEY_S, 0, "shading"),
        (glfw.KEY_C, 0, "culling"),
        (glfw.KEY_C, glfw.MOD_CONTROL, "copy camera"),
        (glfw.KEY_V, glfw.MOD_CONTROL, "paste camera"),
        (glfw.KEY_Z, glfw.MOD_CONTROL, "undo"),
        (glfw.KEY_Y, glfw.MOD_CONTROL, "redo"),
        (glfw.KEY_Z, glfw.MOD_CONTROL | glfw.MOD_SHIFT, "redo"),
        (glfw.KEY_F3, 0, "recall 3"),
        (glfw.KEY_F3, glfw.MOD_CONTROL, "save 3"),
        (glfw.KEY_P, 0, "screenshot"),
        (glfw.KEY_T, 0, "tour"),
        (glfw.KEY_N, 0, "snap"),
        (glfw.KEY_I, 0, "inertia"),
        (glfw.KEY_X, 0, "axes"),
        (glfw.KEY_G, 0, "grid"),
        (glfw.KEY_RIGHT, 0, "next"),
        (glfw.KEY_PAGE_DOWN, 0, "next"),
        (glfw.KEY_LEFT, 0, "previous"),
        (glfw.KEY_PAGE_UP, 0, "previous"),
        (glfw.KEY_H, 0, "help"),
        (glfw.KEY_Q, 0, "quit"),
        (glfw.KEY_ESCAPE, 0, "quit"),
        # caps lock and num lock bits do not change what a key does
        (glfw.KEY_R, glfw.MOD_CAPS_LOCK | glfw.MOD_NUM_LOCK, "reset"),
    ],
)
def test_glfw_keys_map_to_commands(key, mods, command):
    assert keys.command_for(key, mods) == command


def test_unbound_keys_do_nothing():
    assert keys.command_for(glfw.KEY_LEFT_CONTROL, glfw.MOD_CONTROL) is None
    assert keys.command_for(glfw.KEY_R, glfw.MOD_ALT) is None


def test_no_key_is_bound_twice():
    seen: dict[tuple[int, int], str] = {}
    for binding in keys.KEY_BINDINGS:
        previous = seen.setdefault((binding.key, binding.mods), binding.command)
        assert previous == binding.command, binding


@pytest.mark.egl
def test_every_bound_command_exists(egl_viewer):
    viewer = egl_viewer()
    for binding in keys.KEY_BINDINGS:
        assert binding.command in viewer.commands, binding


def test_the_printed_table_has_every_binding():
    text = keys.bindings_text()
    markdown = keys.bindings_markdown()
    for binding in keys.KEY_BINDINGS:
        assert binding.label in text and binding.description in text
        assert binding.description in markdown
    for row in (
        "left drag",
        "right drag",
        "middle drag",
        "Shift+left drag",
        "Ctrl+wheel",
        "double-click",
    ):
        assert row in text and row in markdown


def test_help_prints_the_table():
    from orbitview.cli.main import build_parser

    assert keys.bindings_text() in build_parser().format_help()


def test_the_docs_have_the_table_as_the_code_prints_it():
    from pathlib import Path

    readme = (Path(__file__).parent.parent / "docs" / "reference" / "keys.md").read_text()
    assert keys.bindings_markdown() in readme  # refresh: python docs/gen_reference.py


@pytest.mark.egl
def test_the_viewer_has_everything_the_commands_use(egl_viewer):
    from orbitview.app.commands import COMMANDS, ViewerLike

    viewer = egl_viewer()
    wanted = set(ViewerLike.__annotations__) | {
        name for name in vars(ViewerLike) if not name.startswith("_")
    }
    assert wanted and all(hasattr(viewer, name) for name in wanted), sorted(
        name for name in wanted if not hasattr(viewer, name)
    )
    assert viewer.commands is COMMANDS
