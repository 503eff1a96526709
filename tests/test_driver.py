"""CameraDriver without a window or GL: events as `camera.inputs` values, a clock, and a
`pick` function standing in for the depth buffer."""

from __future__ import annotations

import math

import pytest
from pyglm import glm

from orbitview.camera.camera import Camera
from orbitview.camera.driver import DOUBLE_CLICK_SECONDS, CameraDriver
from orbitview.camera.inputs import InputAction, Modifier, MouseButton
from orbitview.camera.manipulator import CameraManipulator
from orbitview.camera.trackball import Mode
from orbitview.camera.views import standard_orientation

SIZE = (400, 300)
LEFT, RIGHT = MouseButton.LEFT, MouseButton.RIGHT
PRESS, RELEASE = InputAction.PRESS, InputAction.RELEASE
HOME = Camera(distance=4.0)
CENTRE = glm.vec3(0.0)


def make(transition: float = 0.0, **options) -> tuple[CameraDriver, list[int]]:
    changes: list[int] = []
    driver = CameraDriver(
        SIZE, transition=transition, on_change=lambda: changes.append(1), **options
    )
    driver.start(HOME, SIZE, scene_radius=1.0, up="y", centre=CENTRE)
    return driver, changes


def drag(driver, button, points, mods=0, t0=0.0, dt=0.01, hold=1.0) -> float:
    t = t0
    driver.cursor_pos(*points[0], t)
    driver.mouse_button(button, PRESS, mods, t)
    for x, y in points[1:]:
        t += dt
        driver.cursor_pos(x, y, t)
    driver.mouse_button(button, RELEASE, mods, t + hold)
    return t + hold


def line(start, end, steps=10):
    (x0, y0), (x1, y1) = start, end
    return [(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps) for i in range(steps + 1)]


def test_a_left_drag_turns_as_the_manipulator_does_and_is_one_undo_step():
    driver, _ = make()
    reference = CameraManipulator(HOME, *SIZE, scene_radius=1.0)
    points = line((100, 100), (250, 180))
    drag(driver, LEFT, points)
    reference.cursor_pos(*points[0], 0.0)
    reference.mouse_button(LEFT, PRESS, 0, 0.0)
    for x, y in points[1:]:
        reference.cursor_pos(x, y)
    assert driver.camera.orientation == reference.camera.orientation
    assert not driver.interacting and not driver.animating  # held still: no spin
    assert driver.history.undo() == HOME


def test_interacting_while_a_button_is_down():
    driver, _ = make()
    driver.mouse_button(RIGHT, PRESS, 0, 0.0)
    assert driver.interacting
    driver.mouse_button(RIGHT, RELEASE, 0, 0.1)
    assert not driver.interacting


def test_a_view_jump_animates_over_its_transition_and_input_stops_it():
    driver, changes = make(transition=0.4)
    driver.view("right")
    assert changes and driver.animating and driver.camera == HOME
    assert driver.advance(0.2)
    halfway = math.degrees(glm.angle(driver.camera.orientation))
    assert halfway == pytest.approx(45.0, abs=0.5)  # smoothstep(0.5) of 90 degrees
    there = driver.camera
    driver.mouse_button(RIGHT, PRESS, 0, 1.0)  # any input stops it where it is
    assert driver.transition is None and driver.camera == there
    assert not driver.advance(0.2)


def test_jumps_are_immediate_without_transitions():
    driver, changes = make()
    driver.view("top")
    assert driver.camera.orientation == standard_orientation("top")
    assert changes == [1] and not driver.animating


@pytest.mark.parametrize(("picked", "target"), [(glm.vec3(0.3, 0.1, 0.2), None), (None, CENTRE)])
def test_a_double_click_sets_the_pivot_or_recentres(picked, target):
    asked = []

    def pick(x, y):
        asked.append((x, y))
        return picked

    driver, _ = make(pick=pick)
    drag(driver, MouseButton.MIDDLE, line((200, 150), (260, 150)))  # panned off the centre
    for t in (10.0, 10.0 + DOUBLE_CLICK_SECONDS / 2):
        driver.cursor_pos(120, 80, t)
        driver.mouse_button(LEFT, PRESS, 0, t)
        driver.mouse_button(LEFT, RELEASE, 0, t + 0.02)
    assert asked == [(120, 80)]
    assert driver.manipulator.pivot == picked
    if target is not None:
        assert driver.camera.target == target


def test_the_tour_plays_until_any_input():
    driver, changes = make()
    views = [HOME, HOME.with_orientation(standard_orientation("right"))]
    driver.play_tour(views)
    assert driver.animating
    assert driver.advance(1.0) and driver.camera != HOME
    driver.scroll(0.0, 1.0)
    assert driver.tour is None
    driver.play_tour(views)
    changes.clear()
    driver.stop_tour()
    assert driver.tour is None and changes == [1]


def test_snap_lands_a_drag_near_a_standard_view_on_it():
    driver, _ = make()
    driver.snap = True
    drag(driver, LEFT, line((200, 150), (206, 150)))
    assert driver.camera.orientation == standard_orientation("front")


def test_ctrl_wheel_zooms_toward_the_cursor_with_the_held_modifiers():
    driver, _ = make()
    driver.cursor_pos(50, 40, 0.0)
    driver.set_modifiers(Modifier.CONTROL)
    driver.scroll(0.0, 1.0)
    assert driver.camera.target != HOME.target
    assert driver.camera.distance == pytest.approx(HOME.distance / 1.2)


def test_a_new_start_keeps_the_mode_and_inertia_and_forgets_the_rest():
    driver, _ = make(inertia=False)
    driver.manipulator.set_mode(Mode.TURNTABLE)
    driver.view("top")
    other = Camera(distance=9.0)
    driver.start(other, SIZE, scene_radius=3.0, up="z", centre=glm.vec3(1.0))
    assert driver.camera == other and driver.manipulator.home == other
    assert driver.manipulator.mode is Mode.TURNTABLE
    assert not driver.manipulator.inertia_enabled
    assert driver.up == "z" and driver.history.undo() is None
    driver.view("top")
    assert driver.camera.orientation == standard_orientation("top", "z")
