"""CameraDriver: where the camera goes, over time, from input events and a clock.

It picks, at each moment, what moves the camera: a drag or the wheel (the manipulator), an
animated jump (a `CameraTransition`: reset, fit, standard views, bookmarks, undo), the
looped bookmark tour, or the spin a flick leaves. It keeps the undo history of finished
moves, the double-click that sets the rotation centre, and snapping to standard views.

No window and no GL: events are the values of `orbitview.camera.inputs` (a GLFW window
passes its callbacks' arguments straight through), times are seconds, and what is drawn
under the cursor is asked of `pick` (the viewer reads the depth buffer). A notebook
widget or a second view drives one the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

from pyglm import glm

from orbitview.camera.animation import DEFAULT_DURATION, CameraTransition
from orbitview.camera.bindings import Action
from orbitview.camera.camera import Camera
from orbitview.camera.history import CameraHistory
from orbitview.camera.inputs import InputAction, MouseButton
from orbitview.camera.manipulator import ButtonState, CameraManipulator
from orbitview.camera.snapping import nearest_standard_view
from orbitview.camera.tour import LoopedTour
from orbitview.camera.views import standard_orientation, up_rotation

DOUBLE_CLICK_SECONDS = 0.35
DOUBLE_CLICK_PIXELS = 5.0


def _nothing_picked(_x: float, _y: float) -> glm.vec3 | None:
    return None


class CameraDriver:
    """The camera of one view: `camera` now, `advance(dt)` to move it on in time.

    `on_change()` is called whenever a frame should be drawn because of an event (a jump, a
    stopped tour); `advance` reports the changes that come with time. `pick(x, y)` gives
    the world point drawn at a pixel, or None (the background).
    """

    def __init__(
        self,
        size: tuple[float, float],
        *,
        inertia: bool = True,
        transition: float = DEFAULT_DURATION,
        pick: Callable[[float, float], glm.vec3 | None] = _nothing_picked,
        on_change: Callable[[], None] | None = None,
        on_pivot: Callable[[glm.vec3 | None], None] | None = None,
    ) -> None:
        self.manipulator = CameraManipulator(Camera(), *size, inertia_enabled=inertia)
        self.history = CameraHistory(self.manipulator.camera)
        self.transition: CameraTransition | None = None
        self.transition_clock = 0.0
        #: Seconds an animated jump takes (0: jumps are immediate).
        self.transition_seconds = transition
        self.tour: LoopedTour | None = None
        self.snap = False
        #: The model's up axis ("y" or "z"): standard views and snapping follow it.
        self.up = "y"
        #: Where a double-click on the background recentres (the model's centre).
        self.centre: glm.vec3 | None = None
        #: True while a mouse button is down.
        self.interacting = False
        self.pick = pick
        self._on_change = on_change or (lambda: None)
        #: Told the new rotation centre after a double-click (None: the model's centre).
        self.on_pivot = on_pivot or (lambda _point: None)
        self._last_click: tuple[float, float, float] | None = None
        self._cursor = (0.0, 0.0)

    @property
    def camera(self) -> Camera:
        return self.manipulator.camera

    def start(
        self,
        home: Camera,
        size: tuple[float, float],
        scene_radius: float,
        up: str,
        centre: glm.vec3,
    ) -> None:
        """A new model: `home` is its first camera (and reset's); the rotation mode and
        the inertia switch stay as they were, the history and any animation go."""
        self.up = up
        self.centre = centre
        self.manipulator = CameraManipulator(
            home,
            *size,
            scene_radius=scene_radius,
            mode=self.manipulator.mode,
            inertia_enabled=self.manipulator.inertia_enabled,
            up_rotation=up_rotation(up),
        )
        self.history = CameraHistory(home)
        self.transition = None
        self.tour = None

    # --- moves -------------------------------------------------------------------------
    def animate_to(self, camera: Camera, record: bool = True) -> None:
        """Move to `camera` along a SLERP transition (a jump when transitions are off).
        A move to another target (fit, reset, a saved view) ends turning about a pivot."""
        self.manipulator.stop_inertia()
        if camera.target != self.camera.target:
            self.manipulator.pivot = None
        self.tour = None
        if record:
            self.history.push(camera)
        if self.transition_seconds <= 0:
            self.manipulator.camera = camera
            self._on_change()
            return
        self.transition = CameraTransition(self.camera, camera, self.transition_seconds)
        self.transition_clock = 0.0
        self._on_change()

    def view(self, name: str) -> None:
        """Turn to the standard view `name` (front, top, iso, ...) of the model's up axis."""
        orientation = standard_orientation(name, self.up)
        self.animate_to(replace(self.camera, orientation=orientation))

    def set_pivot(self, x: float, y: float) -> None:
        """Double-click: the surface point under (x, y) becomes the rotation centre, and
        stays where it is on the screen while the model turns about it (as in f3d and
        three.js: moving it to the centre could push most of the model out of view)."""
        point = self.pick(x, y)
        if point is None:  # background: turn about the model's centre again, centred
            self.manipulator.pivot = None
            if self.centre is not None:
                self.animate_to(replace(self.camera, target=self.centre))
            self.on_pivot(None)
            return
        self.manipulator.pivot = point
        self.on_pivot(point)

    def play_tour(self, cameras: Sequence[Camera]) -> None:
        """Loop through `cameras` (two or more) until any input stops it."""
        self.manipulator.stop_inertia()
        self.transition = None
        self.tour = LoopedTour(cameras)

    def stop_tour(self) -> None:
        if self.tour is not None:
            self.tour = None
            self._on_change()

    def interrupt_animation(self) -> None:
        """Any user input stops a transition or a tour where it is."""
        if self.transition is not None:
            self.manipulator.camera = self.transition.at(self.transition_clock)
            self.transition = None
        self.tour = None

    # --- events ------------------------------------------------------------------------
    def set_modifiers(self, mods: int) -> None:
        """The modifier bits held now (from the key events; the wheel's have none)."""
        self.manipulator.set_modifiers(mods)

    def mouse_button(self, button: int, action: int, mods: int, now: float) -> None:
        """A button pressed or released (`now`: seconds); a second left press soon after
        the first, where it was, is a double-click."""
        drag_action = None
        if action == InputAction.PRESS:
            self.interrupt_animation()
            if button == MouseButton.LEFT and self._is_double_click(now):
                self._last_click = None
                self.set_pivot(*self._cursor)
                return
            if button == MouseButton.LEFT:
                self._last_click = (now, *self._cursor)
        elif action == InputAction.RELEASE:
            drag_action = self.manipulator.drag_action(button)
        self.manipulator.mouse_button(button, action, mods, now)
        self.interacting = any(
            self.manipulator.button_state(b) is not ButtonState.IDLE for b in MouseButton
        )
        if action == InputAction.RELEASE and drag_action is not None:
            self._finish_move(rotated=drag_action is Action.ROTATE)

    @property
    def cursor(self) -> tuple[float, float]:
        """Where the cursor was last (framebuffer pixels, top-left origin)."""
        return self._cursor

    def cursor_pos(self, x: float, y: float, now: float) -> None:
        self._cursor = (x, y)
        self.manipulator.cursor_pos(x, y, now)

    def scroll(self, dx: float, dy: float, mods: int | None = None) -> None:
        """The wheel; `mods` are the held modifiers if the window knows them (GLFW's
        callback has none), else the last ones `set_modifiers` saw."""
        self.interrupt_animation()
        self.manipulator.scroll(dx, dy, mods)
        self.history.push(self.camera, merge=True)

    def resize(self, width: float, height: float) -> None:
        self.manipulator.resize(width, height)

    def _is_double_click(self, now: float) -> bool:
        if self._last_click is None:
            return False
        t, x, y = self._last_click
        return (
            now - t <= DOUBLE_CLICK_SECONDS
            and abs(x - self._cursor[0]) <= DOUBLE_CLICK_PIXELS
            and abs(y - self._cursor[1]) <= DOUBLE_CLICK_PIXELS
        )

    def _finish_move(self, rotated: bool = True) -> None:
        """A drag (or its spin) ended: snap onto a nearby standard view, record for undo."""
        if self.manipulator.spinning:
            return  # recorded (and snapped) when the spin dies down
        if self.snap and rotated:
            snapped = nearest_standard_view(self.camera.orientation, self.up)
            if snapped is not None:
                self.animate_to(replace(self.camera, orientation=snapped))
                return
        self.history.push(self.camera)

    # --- time --------------------------------------------------------------------------
    @property
    def animating(self) -> bool:
        """A transition, the tour or a spin is under way (frames come without input)."""
        return self.transition is not None or self.tour is not None or self.manipulator.spinning

    def advance(self, dt: float) -> bool:
        """Move the animation on by dt seconds; True when the camera changed."""
        changed = False
        if self.transition is not None:
            self.transition_clock += dt
            self.manipulator.camera = self.transition.at(self.transition_clock)
            if self.transition.done(self.transition_clock):
                self.transition = None
            changed = True
        elif self.tour is not None:
            self.manipulator.camera = self.tour.advance(dt)
            changed = True
        elif self.manipulator.spinning:
            self.manipulator.step(dt)
            if not self.manipulator.spinning:  # the spin died down: like a release
                self._finish_move()
        return self.manipulator.take_changed() or changed
