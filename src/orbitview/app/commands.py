"""What each key of the window does: the command table and the commands behind it.

A mixin of `Viewer` (viewer.py), kept apart so that the viewer itself holds the state,
the events and the drawing; every command here is named in `keys.KEY_BINDINGS`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace

from orbitview.app import keys
from orbitview.camera.camera import ORTHOGRAPHIC, PERSPECTIVE, Camera
from orbitview.camera.manipulator import Mode
from orbitview.camera.views import VIEW_NAMES
from orbitview.errors import print_error
from orbitview.gl.renderer import POINT_SIZE_RANGE

MODES = (Mode.TRACKBALL, Mode.ARCBALL, Mode.TURNTABLE)
POINT_SIZE_STEP = 1.25


class ViewerCommands:
    """The keyboard commands; they use the `Viewer`'s state (camera, style, bookmarks)."""

    def _command_table(self) -> dict[str, Callable[[], None]]:
        table: dict[str, Callable[[], None]] = {
            "reset": lambda: self.animate_to(self.manipulator.home),
            "fit": lambda: self.animate_to(self.fitted(self.camera)),
            "projection": self.toggle_projection,
            "mode": self.cycle_mode,
            "wireframe": lambda: self._toggle_style("wireframe"),
            "shading": lambda: self._toggle_style("flat_shading"),
            "culling": lambda: self._toggle_style("cull_backfaces"),
            "axes": lambda: self._toggle_style("show_axes"),
            "grid": lambda: self._toggle_style("show_grid"),
            "inertia": self.toggle_inertia,
            "bigger points": lambda: self.scale_points(POINT_SIZE_STEP),
            "smaller points": lambda: self.scale_points(1.0 / POINT_SIZE_STEP),
            "screenshot": self.screenshot,
            "copy camera": self.copy_camera,
            "paste camera": self.paste_camera,
            "undo": lambda: self._history_step(self.history.undo()),
            "redo": lambda: self._history_step(self.history.redo()),
            "tour": self.toggle_tour,
            "snap": self.toggle_snap,
            "next": lambda: self.step_file(+1),
            "previous": lambda: self.step_file(-1),
            "help": lambda: print(f"orbitview controls:\n{keys.bindings_text()}", flush=True),
            "quit": self.on_quit,
        }
        for name in VIEW_NAMES:
            table[f"view {name}"] = lambda n=name: self.view(n)
        for n in range(1, 10):
            table[f"save {n}"] = lambda n=n: self.save_bookmark(n)
            table[f"recall {n}"] = lambda n=n: self.recall_bookmark(n)
        return table

    def run_command(self, name: str) -> None:
        command = self.commands.get(name)
        if command is not None:
            command()
            self.dirty = True

    def _toggle_style(self, field_name: str) -> None:
        style = self.renderer.style
        setattr(style, field_name, not getattr(style, field_name))
        print(f"orbitview: {field_name.replace('_', ' ')} "
              f"{'on' if getattr(style, field_name) else 'off'}")

    def toggle_projection(self) -> None:
        projection = ORTHOGRAPHIC if self.camera.projection == PERSPECTIVE else PERSPECTIVE
        self.manipulator.camera = replace(self.camera, projection=projection)
        self.history.push(self.camera)
        print(f"orbitview: {projection} projection")

    def cycle_mode(self) -> None:
        mode = MODES[(MODES.index(self.manipulator.mode) + 1) % len(MODES)]
        self.manipulator.set_mode(mode)
        print(f"orbitview: {mode.name.lower()} rotation")

    def scale_points(self, factor: float) -> None:
        style = self.renderer.style
        low, high = POINT_SIZE_RANGE
        style.point_size = min(max(style.point_size * factor, low), high)
        print(f"orbitview: point size {style.point_size:.1f} pixels")

    def toggle_inertia(self) -> None:
        self.manipulator.inertia_enabled = not self.manipulator.inertia_enabled
        self.manipulator.stop_inertia()
        print(f"orbitview: inertia {'on' if self.manipulator.inertia_enabled else 'off'}")

    def toggle_snap(self) -> None:
        self.snap = not self.snap
        print(f"orbitview: snap to standard views {'on' if self.snap else 'off'}")

    def _history_step(self, camera: Camera | None) -> None:
        if camera is not None:
            self.animate_to(camera, record=False)

    def copy_camera(self) -> None:
        if self.clipboard is not None:
            self.clipboard[1](json.dumps(self.camera.to_dict()))
            print("orbitview: camera copied to the clipboard")

    def paste_camera(self) -> None:
        if self.clipboard is None:
            return
        text = self.clipboard[0]() or ""
        try:
            camera = Camera.from_dict(json.loads(text))
        except (ValueError, TypeError, KeyError) as error:
            print_error(f"the clipboard holds no camera: {error} (copy one with Ctrl+C, or "
                        "paste JSON like the views file's)")
            return
        if self.model is not None and not self._sees_model(camera):
            print("orbitview: the pasted camera does not look at the model; F fits it back")
        self.animate_to(camera)

    def _sees_model(self, camera: Camera) -> bool:
        """Whether the model's bounding sphere is in front of `camera` and not lost in
        the distance (farther than 1000 of its radii)."""
        radius = max(self.model.radius, 1e-30)
        return -radius < camera.depth_of(self.model.centre) < 1000.0 * radius

    def save_bookmark(self, slot: int) -> None:
        self.bookmarks[slot] = self.camera
        print(f"orbitview: view saved as bookmark {slot}")
        self.bookmark_file.save(self.bookmarks)

    def recall_bookmark(self, slot: int) -> None:
        camera = self.bookmarks.get(slot)
        if camera is None:
            print(f"orbitview: no bookmark {slot} yet (Ctrl+F{slot} saves the view as one)")
            return
        self.animate_to(camera)

    def toggle_tour(self) -> None:
        """Play (or stop) a looped SQUAD tour through the bookmarks; it needs two or more."""
        from orbitview.camera.tour import LoopedTour

        if self.tour is not None:
            self.tour = None
            return
        cameras = [self.bookmarks[k] for k in sorted(self.bookmarks)]
        if len(cameras) < 2:
            print("orbitview: a tour needs two or more bookmarks (Ctrl+F1-F9 saves one)")
            return
        self.manipulator.stop_inertia()
        self.transition = None
        self.tour = LoopedTour(cameras)
