"""The real window, end to end: `python -m orbitview` under Xvfb, driven by xdotool.

Each test launches the app (--no-inertia --transition-ms 0, so every move is
deterministic), waits for its first frame (the title names the model only once a frame
was drawn), sends real X events, and takes screenshots with the app's own P key. The
pictures are checked against headless EGL renders of the camera the manipulator promises
for the same events. Every wait is a poll with a generous timeout; every launched process
is killed in teardown.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pyglm import glm

from imagecompare import difference_fraction
from orbitview.camera.camera import Camera
from orbitview.camera.inputs import InputAction, Modifier, MouseButton
from orbitview.camera.manipulator import CameraManipulator
from orbitview.camera.views import standard_orientation, up_rotation
from orbitview.io.loader import load
from xvfb import missing_tools, wait_for

pytestmark = pytest.mark.display
LEFT, MOD_CONTROL = MouseButton.LEFT, Modifier.CONTROL
PRESS, RELEASE = InputAction.PRESS, InputAction.RELEASE

DATA = Path(__file__).parent / "data"
SIZE = (800, 600)
TIMEOUT = 60.0  # seconds for anything the app must do; the CI boxes are slow
SAME = 0.002  # screenshot vs headless render of the same camera: the same pixels
CLOSE = 0.01  # after real mouse events: allow a few edge pixels to differ


class App:
    """One running `orbitview` process and its window."""

    def __init__(
        self,
        xserver,
        tmp_path: Path,
        files: list,
        *options: str,
        size: tuple[int, int] = SIZE,
        command: list[str] | None = None,
        inertia: bool = False,
    ) -> None:
        self.env = xserver.env()
        self.shots = tmp_path / "shots"
        self.shots.mkdir(exist_ok=True)
        self.stdout_path = tmp_path / "stdout.txt"
        self.stderr_path = tmp_path / "stderr.txt"
        if command is None:
            command = [
                sys.executable,
                "-m",
                "orbitview",
                *map(str, files),
                "--size",
                f"{size[0]}x{size[1]}",
                "--transition-ms",
                "0",
                "--screenshot-dir",
                str(self.shots),
                *options,
            ]
            command += [] if inertia else ["--no-inertia"]
            command += [] if "--view" in options else ["--view", "front"]  # the expected cameras'

        with open(self.stdout_path, "w") as out, open(self.stderr_path, "w") as err:
            self.process = subprocess.Popen(
                command, cwd=tmp_path, env=self.env, stdout=out, stderr=err
            )
        self.window = ""
        self._taken: set[str] = set()

    # --- X helpers ------------------------------------------------------------------
    def xdo(self, *args: object, check: bool = True) -> str:
        result = subprocess.run(
            ["xdotool", *map(str, args)],
            env=self.env,
            text=True,
            capture_output=True,
            timeout=TIMEOUT,
            check=False,
        )
        if check and result.returncode != 0:
            raise AssertionError(f"xdotool {args} failed: {result.stderr}")
        return result.stdout

    def alive(self) -> bool:
        return self.process.poll() is None

    def stderr(self) -> str:
        return self.stderr_path.read_text()

    def stdout(self) -> str:
        return self.stdout_path.read_text()

    def _check_alive(self) -> None:
        if not self.alive():
            raise AssertionError(
                f"orbitview exited with {self.process.returncode}:\n{self.stderr()}"
            )

    def wait_window(self, name: str) -> App:
        """Wait until the app's window shows `name` in its title (its first frame)."""

        def found() -> str:
            self._check_alive()
            ids = self.xdo(
                "search", "--all", "--pid", self.process.pid, "--name", re.escape(name), check=False
            ).split()
            return ids[0] if ids else ""

        self.window = wait_for(found, TIMEOUT, f"the window of {name}")
        self.wait_title(r"^(?!loading )")  # files load in the background: wait for the model
        self.xdo("windowfocus", self.window, check=False)
        self.xdo("mousemove", "--window", self.window, 5, 5)
        return self

    def title(self) -> str:
        return self.xdo("getwindowname", self.window).strip()

    def wait_title(self, pattern: str) -> str:
        def matches() -> str:
            self._check_alive()
            title = self.title()
            return title if re.search(pattern, title) else ""

        return wait_for(matches, TIMEOUT, f"a title matching {pattern!r}")

    def key(self, *names: str) -> None:
        self.xdo("key", "--delay", 20, *names)

    def drag(self, button: int, points: list[tuple[int, int]]) -> None:
        """Press at points[0], move through the rest, release: one xdotool chain."""
        chain: list[object] = [
            "mousemove",
            "--window",
            self.window,
            *points[0],
            "mousedown",
            button,
        ]
        for x, y in points[1:]:
            chain += ["mousemove", "--window", self.window, x, y]
        chain += ["mouseup", button]
        self.xdo(*chain)

    def window_image(self) -> np.ndarray:
        """What X shows in the window (ImageMagick's `import`)."""
        result = subprocess.run(
            ["import", "-window", self.window, "png:-"],
            env=self.env,
            capture_output=True,
            timeout=TIMEOUT,
            check=True,
        )
        from io import BytesIO

        return np.asarray(Image.open(BytesIO(result.stdout)).convert("RGB"))

    def screenshot(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """Press P and return the PNG the app writes (polled until complete)."""
        self.key("p")
        return self.wait_screenshot(size)

    def wait_screenshot(self, size: tuple[int, int] | None = None) -> np.ndarray:
        state: dict[str, object] = {}

        def ready() -> list[np.ndarray] | None:
            self._check_alive()
            new = sorted(  # not the hidden file a PNG is written to before its rename
                p
                for p in self.shots.glob("*.png")
                if p.name not in self._taken and not p.name.startswith(".")
            )
            if not new:
                return None
            path = new[0]
            length = path.stat().st_size
            if length == 0 or state.get(path.name) != length:
                state[path.name] = length  # wait for one more poll at the same size
                return None
            try:
                image = np.asarray(Image.open(path).convert("RGB"))
            except OSError:
                return None
            self._taken.add(path.name)
            return [image]

        (image,) = wait_for(ready, TIMEOUT, "the screenshot PNG", interval=0.1)
        if size is not None:
            assert image.shape == (size[1], size[0], 3)
        return image

    def clipboard(self) -> str:
        """The X clipboard's text if it is a picked point's line ("x=..."), else ""."""
        result = subprocess.run(
            ["xclip", "-o", "-selection", "clipboard"],
            env=self.env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            check=False,
        )
        return result.stdout if result.stdout.startswith("x=") else ""

    def idle_cpu_seconds(self, seconds: float = 3.0) -> float:
        """CPU seconds used over `seconds` once the app is up and idle (a screenshot
        answered, its message faded)."""
        shot = self.screenshot(SIZE)
        wait_for(
            lambda: np.array_equal(self.window_image()[-MESSAGE_ROWS:], shot[-MESSAGE_ROWS:]),
            TIMEOUT,
            "the message to fade",
            interval=0.2,
        )
        before = self.cpu_seconds()
        time.sleep(seconds)  # the measurement itself, not a wait for something
        return self.cpu_seconds() - before

    def cpu_seconds(self) -> float:
        fields = Path(f"/proc/{self.process.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def stop(self) -> None:
        if self.alive():
            self.process.kill()
        self.process.wait(timeout=TIMEOUT)


@pytest.fixture()
def launch(xserver, tmp_path):
    """launch(files, *options) -> a running App, killed at teardown."""
    apps: list[App] = []

    def start(files, *options, size=SIZE, name=None, command=None, inertia=False):
        folder = tmp_path / f"app{len(apps)}"
        folder.mkdir()
        app = App(xserver, folder, files, *options, size=size, command=command, inertia=inertia)
        apps.append(app)
        return app.wait_window(name or Path(files[0]).name)

    yield start
    for app in apps:
        app.stop()


#: Rows at the bottom of the window where a message shows for a couple of seconds after
#: a key (screenshots leave it out): window pictures are compared above them.
MESSAGE_ROWS = 60


def above_message(image: np.ndarray) -> np.ndarray:
    return image[:-MESSAGE_ROWS]


# --- the expected pictures: headless renders of the manipulator's cameras -----------------
@pytest.fixture(scope="module")
def headless(offscreen):
    """An OffscreenRenderer of any size on the shared EGL context."""
    from orbitview.gl.offscreen import OffscreenRenderer

    renderer = OffscreenRenderer(SIZE, ctx=offscreen.ctx)
    models: dict[str, object] = {}

    class Headless:
        def model(self, path: Path):
            key = str(path)
            if key not in models:
                models[key] = load(path)
            return models[key]

        def render(self, path: Path | None, camera: Camera, size=SIZE, style=None) -> np.ndarray:
            from orbitview.gl.frame import RenderStyle

            renderer.style = style if style is not None else RenderStyle()
            renderer.resize(size)
            renderer.renderer.set_model(None if path is None else self.model(path))
            return renderer.render(camera)

        def background(self, size=SIZE) -> np.ndarray:
            return self.render(None, Camera(), size)

        def depth_at(self, path: Path, camera: Camera, size, pixel) -> float | None:
            renderer.renderer.set_model(self.model(path))
            from orbitview.gl.frame import Frame

            return renderer.renderer.depth_at(Frame(camera, renderer.style), size, pixel)

        def clip_planes(self, path: Path, camera: Camera) -> tuple[float, float]:
            renderer.renderer.set_model(self.model(path))
            return renderer.renderer.clip_planes(camera)

        def home(self, path: Path, size=SIZE, view: str = "front", up: str = "y") -> Camera:
            camera = Camera(orientation=standard_orientation(view, up))
            return camera.fit(self.model(path).bounds, aspect=size[0] / size[1])

        def manipulator(self, path: Path, size=SIZE, up: str = "y") -> CameraManipulator:
            return CameraManipulator(
                self.home(path, size, up=up),
                *size,
                scene_radius=self.model(path).radius,
                up_rotation=up_rotation(up),
            )

    yield Headless()
    renderer.close()


def foreground(image: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Pixels that are not the background."""
    return np.abs(image.astype(np.int16) - background.astype(np.int16)).max(axis=2) > 24


def drag_path(start: tuple[int, int], end: tuple[int, int], steps: int = 12):
    (x0, y0), (x1, y1) = start, end
    return [
        (round(x0 + (x1 - x0) * i / steps), round(y0 + (y1 - y0) * i / steps))
        for i in range(steps + 1)
    ]


def feed_drag(manipulator: CameraManipulator, button: int, points, mods: int = 0) -> Camera:
    """The same events the X server sends for App.drag, into a CameraManipulator."""
    t = 0.0
    manipulator.cursor_pos(*points[0], t)
    manipulator.mouse_button(button, PRESS, mods, t)
    for x, y in points[1:]:
        t += 0.01
        manipulator.cursor_pos(x, y, t)
    manipulator.mouse_button(button, RELEASE, mods, t + 1.0)
    return manipulator.camera


BUNNY = DATA / "bunny.ply"


# --- tests --------------------------------------------------------------------------------
def test_screenshot_key_writes_the_same_picture_as_a_headless_render(launch, headless):
    app = launch([BUNNY])
    title = app.title()
    assert "bunny.ply" in title and "16,301 triangles" in title
    shot = app.screenshot(SIZE)
    expected = headless.render(BUNNY, headless.home(BUNNY))
    assert difference_fraction(shot, expected) <= SAME
    # and the window shows that picture too (the MSAA target is copied to the screen)
    assert difference_fraction(above_message(app.window_image()), above_message(shot)) <= SAME


def test_left_drag_turns_the_model_as_the_manipulator_promises(launch, headless):
    app = launch([BUNNY])
    before = app.screenshot(SIZE)
    points = drag_path((300, 300), (500, 340))
    app.drag(1, points)
    after = app.screenshot(SIZE)
    camera = feed_drag(headless.manipulator(BUNNY), LEFT, points)
    angle = math.degrees(glm.angle(camera.orientation))
    assert 50 < angle < 80  # ~200 px of a 600 px high window: ~60 degrees
    expected = headless.render(BUNNY, camera)
    assert difference_fraction(after, expected) <= CLOSE
    # the threshold means something: the unturned and the oppositely turned model fail it
    assert difference_fraction(before, expected) > 10 * CLOSE
    opposite = feed_drag(headless.manipulator(BUNNY), LEFT, points[::-1])
    assert difference_fraction(after, headless.render(BUNNY, opposite)) > 10 * CLOSE
    # Ctrl+Z goes back to the start (transitions are off: a jump)
    app.key("ctrl+z")
    assert difference_fraction(app.screenshot(SIZE), before) <= SAME
    app.key("ctrl+y")
    assert difference_fraction(app.screenshot(SIZE), after) <= SAME


def test_right_drag_up_and_wheel_up_enlarge_the_model(launch, headless):
    app = launch([BUNNY])
    background = headless.background()
    start = foreground(app.screenshot(SIZE), background).sum()
    app.drag(3, drag_path((400, 450), (400, 300)))
    zoomed = foreground(app.screenshot(SIZE), background).sum()
    assert zoomed > 1.3 * start
    app.xdo("mousemove", "--window", app.window, 400, 300, "click", 5, "click", 5)
    unzoomed = foreground(app.screenshot(SIZE), background).sum()
    assert unzoomed < 0.9 * zoomed
    app.xdo("click", 4)
    assert foreground(app.screenshot(SIZE), background).sum() > 1.1 * unzoomed


def test_ctrl_wheel_zooms_toward_the_cursor(launch, headless):
    app = launch([BUNNY])
    cursor = (250, 200)
    app.xdo("mousemove", "--window", app.window, *cursor)
    app.xdo("keydown", "ctrl", "click", 4, "click", 4, "keyup", "ctrl")
    shot = app.screenshot(SIZE)
    manipulator = headless.manipulator(BUNNY)
    manipulator.cursor_pos(*cursor)
    manipulator.scroll(0, 1, MOD_CONTROL)
    manipulator.scroll(0, 1, MOD_CONTROL)
    to_cursor = manipulator.camera
    plain = replace(headless.home(BUNNY), distance=to_cursor.distance)
    assert glm.length(to_cursor.target - plain.target) > 0.01 * plain.distance
    assert difference_fraction(shot, headless.render(BUNNY, to_cursor)) <= CLOSE
    assert difference_fraction(shot, headless.render(BUNNY, plain)) > 10 * CLOSE
    # without Ctrl the wheel zooms toward the centre again
    app.xdo("click", 5, "click", 5, "click", 4, "click", 4)
    manipulator.scroll(0, -1)
    manipulator.scroll(0, -1)
    manipulator.scroll(0, 1)
    manipulator.scroll(0, 1)
    shot = app.screenshot(SIZE)
    assert difference_fraction(shot, headless.render(BUNNY, manipulator.camera)) <= CLOSE


def test_resize_keeps_a_sphere_round(launch, headless, tmp_path):
    import trimesh

    sphere = tmp_path / "sphere.ply"
    trimesh.creation.icosphere(subdivisions=4).export(sphere)
    app = launch([sphere])
    # wide: the camera is kept, the sphere stays round; tall and narrow: F refits it
    for size, keys in (((900, 400), ()), ((400, 900), ("f",)), ((640, 640), ("f",))):
        app.xdo("windowsize", app.window, *size)
        if keys:
            app.key(*keys)
        shot = app.screenshot(size)
        mask = foreground(shot, headless.background(size))
        rows, cols = np.nonzero(mask)
        assert len(rows), f"nothing drawn at {size}"
        height = rows.max() - rows.min() + 1
        width = cols.max() - cols.min() + 1
        assert abs(width - height) <= 3, (size, width, height)
        assert rows.min() > 0 and rows.max() < size[1] - 1  # the whole sphere is in view
        assert cols.min() > 0 and cols.max() < size[0] - 1


def test_resize_storm_and_minimise_restore_survive(launch, headless):
    app = launch([BUNNY])
    storm: list[object] = []
    for size in (
        (1, 1),
        (300, 200),
        (2, 2),
        (1, 600),
        (1200, 1),
        (50, 50),
        (1500, 950),
        (1, 1),
        (333, 777),
        (10, 10),
        (800, 600),
        (1, 2),
    ) * 3:
        storm += ["windowsize", app.window, *size]
    app.xdo(*storm)
    app.xdo("windowminimize", app.window, check=False)  # a no-op without a window manager
    app.xdo("windowunmap", app.window)
    app.xdo("windowmap", app.window)
    app.xdo("windowactivate", app.window, check=False)  # needs a window manager too
    app.xdo("windowfocus", app.window, check=False)
    app.xdo("windowsize", app.window, 640, 480)
    assert app.alive()
    shot = app.screenshot((640, 480))
    # the camera is unchanged, and at 640x480 the picture is the 800x600 one scaled down
    expected = headless.render(BUNNY, headless.home(BUNNY), (640, 480))
    assert difference_fraction(shot, expected) <= SAME
    assert difference_fraction(above_message(app.window_image()), above_message(shot)) <= SAME


def test_a_bad_next_file_is_reported_and_leaves_the_model_shown(launch, tmp_path):
    bad = tmp_path / "bad.stl"
    bad.write_bytes(b"solid nonsense\n this is not an STL file\n" * 3)
    app = launch([BUNNY, bad])
    before = app.screenshot(SIZE)
    app.key("Right")
    wait_for(lambda: "bad.stl" in app.stderr(), TIMEOUT, "the error about bad.stl")
    assert "error" in app.stderr()
    app.wait_title(r"^bunny\.ply")  # files load in the background: the title follows

    assert difference_fraction(app.screenshot(SIZE), before) <= SAME
    app.key("Right")  # the bad file was dropped from the list: nothing else to step to
    assert app.stderr().count("bad.stl") == 1
    assert app.alive()


def test_next_and_previous_skip_a_bad_file(launch, tmp_path):
    missing = tmp_path / "missing.obj"
    app = launch([BUNNY, missing, DATA / "box.obj"])
    app.key("Right")
    app.wait_title(r"^box\.obj")
    assert "missing.obj" in app.stderr()
    app.key("Right")
    app.wait_title(r"^bunny\.ply")
    app.key("Prior")  # PageUp: previous, wrapping round
    app.wait_title(r"^box\.obj")
    app.key("Left")
    app.wait_title(r"^bunny\.ply")
    assert app.stderr().count("missing.obj") == 1


def test_double_click_sets_the_rotation_centre_without_moving_the_view(launch, headless):
    app = launch([BUNNY])
    home = headless.home(BUNNY)
    pixel = (330, 280)  # on the bunny, off the centre
    app.xdo("mousemove", "--window", app.window, *pixel, "click", "--repeat", 2, "--delay", 60, 1)
    assert difference_fraction(app.screenshot(SIZE), headless.render(BUNNY, home)) <= SAME
    app.drag(1, [(330, 280), (360, 250), (390, 230)])  # turns about the clicked point
    turned = app.screenshot(SIZE)
    assert difference_fraction(turned, headless.render(BUNNY, home)) > 2 * CLOSE
    # double-click on the background: about the model's centre again, centred on it
    app.xdo("mousemove", "--window", app.window, 20, 20, "click", "--repeat", 2, "--delay", 60, 1)
    app.key("r")
    assert difference_fraction(app.screenshot(SIZE), headless.render(BUNNY, home)) <= SAME


def test_keys_toggle_the_style_and_the_views(launch, headless):
    from orbitview.gl.frame import RenderStyle

    app = launch([BUNNY])
    home = headless.home(BUNNY)
    app.key("w")
    shot = app.screenshot(SIZE)
    wire = RenderStyle(wireframe=True)
    assert difference_fraction(shot, headless.render(BUNNY, home, style=wire)) <= SAME
    assert difference_fraction(shot, headless.render(BUNNY, home)) > 10 * SAME
    app.key("w", "7")  # wireframe off, top view
    top = replace(home, orientation=standard_orientation("top"))
    assert difference_fraction(app.screenshot(SIZE), headless.render(BUNNY, top)) <= SAME
    app.key("r")
    assert difference_fraction(app.screenshot(SIZE), headless.render(BUNNY, home)) <= SAME


def section_cube(tmp_path: Path, centre=(1000.0, -2000.0, 500.0)) -> Path:
    """A 2-unit cube far from the origin, y-up (PLY): the section's coordinates are its."""
    import trimesh

    path = tmp_path / "cube.ply"
    trimesh.creation.box(extents=(2.0, 2.0, 2.0)).apply_translation(centre).export(path)
    return path


def test_k_cuts_the_model_as_a_headless_section_screenshot_does(launch, headless, tmp_path):
    """K, then Shift+K (along x) through the rotation centre: the window's picture is the
    headless one of `--section x=1000`, the command line's and the library's."""
    from orbitview.gl.frame import RenderStyle, Section

    cube = section_cube(tmp_path)
    app = launch([cube])
    home = headless.home(cube)
    app.key("k")
    facing = RenderStyle(section=Section((1000.0, -2000.0, 500.0), (0.0, 0.0, 1.0)))
    shot = app.screenshot(SIZE)
    assert difference_fraction(shot, headless.render(cube, home, style=facing)) <= SAME
    assert difference_fraction(shot, headless.render(cube, home)) > 10 * SAME  # the cap
    app.key("shift+k", "9")  # along x, then the iso view: the cap in sight
    shot = app.screenshot(SIZE)
    along_x = RenderStyle(section=Section.along("x", 1000.0))
    iso = replace(home, orientation=standard_orientation("iso"))
    assert difference_fraction(shot, headless.render(cube, iso, style=along_x)) <= SAME
    out = tmp_path / "headless.png"
    result = subprocess.run(
        [sys.executable, "-m", "orbitview", str(cube), "--screenshot", str(out), "--size",
         f"{SIZE[0]}x{SIZE[1]}", "--view", "front", "--section", "x=1000"],
        capture_output=True, text=True, timeout=TIMEOUT, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    app.key("1")  # the front view again: the command line's --view front
    expected = np.asarray(Image.open(out).convert("RGB"))
    assert difference_fraction(app.screenshot(SIZE), expected) <= SAME
    app.key("k")
    assert difference_fraction(app.screenshot(SIZE), headless.render(cube, home)) <= SAME


def test_alt_drag_and_alt_wheel_move_the_section_plane(launch, headless, tmp_path):
    from orbitview.app.section import WHEEL_STEP
    from orbitview.gl.frame import RenderStyle, Section

    cube = section_cube(tmp_path)
    app = launch([cube], "--section", "z=500.5")  # the window starts with the cut
    home = headless.home(cube)

    def cut(section: Section) -> np.ndarray:
        return headless.render(cube, home, style=RenderStyle(section=section))

    start = Section.along("z", 500.5)
    assert difference_fraction(app.screenshot(SIZE), cut(start)) <= SAME
    app.xdo("keydown", "alt")
    app.drag(1, drag_path((400, 300), (400, 260), steps=8))  # 40 pixels up: deeper
    app.xdo("keyup", "alt")
    dragged = start.moved(-40 * home.units_per_pixel(SIZE[1]))
    assert difference_fraction(app.screenshot(SIZE), cut(dragged)) <= SAME
    assert difference_fraction(cut(dragged), cut(start)) > 10 * SAME
    app.xdo("keydown", "alt", "click", "--repeat", 3, 4, "keyup", "alt")  # 3 notches: deeper
    wheeled = dragged.moved(-3 * WHEEL_STEP * 2.0 * headless.model(cube).radius)
    assert difference_fraction(app.screenshot(SIZE), cut(wheeled)) <= SAME
    assert difference_fraction(cut(wheeled), cut(dragged)) > 10 * SAME


def _until_still(app: App, what: str) -> np.ndarray:
    """Grab the window (no input: that would stop a tour) until it stops changing."""
    state = {"last": app.window_image()}

    def still() -> list[np.ndarray] | None:
        shot = app.window_image()
        same = np.array_equal(shot, state["last"])
        state["last"] = shot
        return [shot] if same else None

    return wait_for(still, TIMEOUT, what, interval=0.3)[0]


def test_tour_plays_through_the_bookmarks_until_a_key(launch, headless):
    app = launch([BUNNY])
    app.key("1", "ctrl+F1", "3", "ctrl+F2", "7", "ctrl+F3", "t")
    first = app.window_image()
    wait_for(
        lambda: not np.array_equal(app.window_image(), first),
        TIMEOUT,
        "the tour to move the camera",
        interval=0.2,
    )
    app.wait_title("ms/frame")  # animating: the title shows the frame time
    moving = app.screenshot(SIZE)  # P takes a picture of the tour and does not stop it
    wait_for(
        lambda: not np.array_equal(app.window_image(), moving),
        TIMEOUT,
        "the tour to go on after the screenshot",
        interval=0.2,
    )
    app.key("a")  # any other input stops it
    stopped = _until_still(app, "the tour to stop")
    app.wait_title(r"orbitview$")
    assert difference_fraction(above_message(app.screenshot(SIZE)), above_message(stopped)) <= SAME


def test_a_flick_keeps_spinning_and_slows_to_a_stop(launch, headless):
    app = launch([BUNNY], inertia=True)
    points = drag_path((300, 300), (420, 300), steps=12)
    chain: list[object] = ["mousemove", "--window", app.window, *points[0], "mousedown", 1]
    for x, y in points[1:]:
        chain += ["sleep", 0.01, "mousemove", "--window", app.window, x, y]
    app.xdo(*chain, "mouseup", 1)
    final = _until_still(app, "the spin to die down")
    assert difference_fraction(app.screenshot(SIZE), final) <= SAME
    dragged = feed_drag(headless.manipulator(BUNNY), LEFT, points)
    # it turned on after the release, further than the drag itself
    assert difference_fraction(final, headless.render(BUNNY, dragged)) > 10 * CLOSE
    assert difference_fraction(final, headless.render(BUNNY, headless.home(BUNNY))) > 0.05


def test_copy_and_paste_the_camera_through_the_x_clipboard(launch, headless):
    if missing_tools("xclip"):
        pytest.skip("needs xclip")
    app = launch([BUNNY])
    points = drag_path((300, 300), (420, 300))
    app.drag(1, points)
    app.key("ctrl+c")
    env = app.env

    def clipboard_camera() -> Camera | None:
        result = subprocess.run(
            ["xclip", "-o", "-selection", "clipboard"],
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            check=False,
        )
        try:
            return Camera.from_dict(json.loads(result.stdout))
        except (ValueError, TypeError):
            return None

    copied = wait_for(clipboard_camera, TIMEOUT, "the camera JSON on the clipboard", 0.2)
    expected = feed_drag(headless.manipulator(BUNNY), LEFT, points)
    assert abs(glm.dot(copied.orientation, expected.orientation)) > 1 - 1e-6
    assert copied.distance == pytest.approx(expected.distance, rel=1e-6)
    # paste a camera another program put on the clipboard
    wanted = replace(headless.home(BUNNY), orientation=standard_orientation("iso"))
    owner = subprocess.Popen(
        ["xclip", "-quiet", "-i", "-selection", "clipboard"],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        owner.stdin.write(json.dumps(wanted.to_dict()).encode())
        owner.stdin.close()
        wait_for(lambda: clipboard_camera() == wanted or None, TIMEOUT, "xclip to own it", 0.2)
        app.key("ctrl+v")
        shot = app.screenshot(SIZE)
    finally:
        owner.kill()
        owner.wait(timeout=TIMEOUT)
    assert difference_fraction(shot, headless.render(BUNNY, wanted)) <= SAME


def test_bookmarks_survive_a_restart(launch, headless, tmp_path):
    views = tmp_path / "views.json"
    app = launch([BUNNY], "--bookmarks", str(views))
    app.key("3", "ctrl+F2")  # right view into slot 2
    wait_for(
        lambda: views.exists() and views.read_text().strip().endswith("]"),
        TIMEOUT,
        "the bookmarks file",
    )
    saved = json.loads(views.read_text())
    assert saved[0] is None and len(saved) == 2
    right = replace(headless.home(BUNNY), orientation=standard_orientation("right"))
    assert Camera.from_dict(saved[1]) == right
    app.key("q")
    app.process.wait(timeout=TIMEOUT)
    again = launch([BUNNY], "--bookmarks", str(views))
    again.key("F2")
    assert difference_fraction(again.screenshot(SIZE), headless.render(BUNNY, right)) <= SAME


def test_q_quits_with_status_0(launch):
    app = launch([BUNNY])
    app.key("q")  # background work (reduced copy, closed check) runs on daemon threads:
    app.process.wait(timeout=TIMEOUT)  # nothing waits for it (benchmarks time the exit)
    assert app.process.returncode == 0, app.stderr()


def test_escape_quits_too(launch):
    app = launch([DATA / "box.obj"])
    app.key("Escape")
    assert app.process.wait(timeout=TIMEOUT) == 0


def test_an_idle_window_uses_next_to_no_cpu(launch):
    app = launch([BUNNY])
    used = app.idle_cpu_seconds()
    assert used <= 0.5, f"{used:.2f} CPU seconds in 3 s of idling"
    assert app.alive()


def test_show_from_python_opens_the_window_and_returns_when_closed(launch, tmp_path):
    script = (
        "import trimesh, orbitview\n"
        "orbitview.show(trimesh.creation.annulus(0.5, 1.0, 0.5), size=(640, 480))\n"
        "print('closed', flush=True)\n"
        "box = trimesh.creation.box()\n"
        "orbitview.show((box.vertices, box.faces), size=(320, 240))\n"
        "print('closed again', flush=True)\n"
    )
    app = launch([], name="Trimesh", command=[sys.executable, "-c", script])
    assert "triangles" in app.title()
    app.key("q")
    wait_for(lambda: "closed" in app.stdout(), TIMEOUT, "show() to return")
    app.wait_window("Trimesh")  # the first window is gone: this is the second one
    app.key("q")
    assert app.process.wait(timeout=TIMEOUT) == 0, app.stderr()
    assert "closed again" in app.stdout()


def test_the_readme_python_example_runs_as_written(launch, tmp_path):
    """Its headless render comes first, so the window's GLX context is made while an EGL
    one is current: X used to refuse that and end the process (BadAccess)."""
    readme = (Path(__file__).parent.parent / "README.md").read_text()
    example = re.search(r"```python\n(import orbitview\n.*?)```", readme, re.S).group(1)
    (tmp_path / "bunny.ply").write_bytes((DATA / "bunny.ply").read_bytes())
    (tmp_path / "example.py").write_text(
        example + "print('shapes', image.shape, len(images), images[0].shape, flush=True)\n"
    )
    command = [
        sys.executable,
        "-c",
        f"import os; os.chdir({str(tmp_path)!r}); exec(open('example.py').read())",
    ]
    app = launch([], name="fandisk.obj", command=command)  # orbitview.bundled_model()
    app.key("q")
    assert app.process.wait(timeout=TIMEOUT) == 0, app.stderr()
    assert "shapes (480, 640, 3) 12 (512, 512, 3)" in app.stdout()


def test_wide_lines_only_where_the_context_draws_them(xserver):
    """A forward-compatible context reports a line-width range but refuses widths above
    1 (a GL error every frame): the renderer must find that out, not trust the range."""
    script = (
        "import glfw, moderngl\n"
        "from orbitview.gl.renderer import _widest_line\n"
        "glfw.init()\n"
        "for forward in (True, False):\n"
        "    glfw.default_window_hints()\n"
        "    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)\n"
        "    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)\n"
        "    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)\n"
        "    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, forward)\n"
        "    glfw.window_hint(glfw.VISIBLE, False)\n"
        "    window = glfw.create_window(64, 64, 'probe', None, None)\n"
        "    glfw.make_context_current(window)\n"
        "    ctx = moderngl.create_context(require=330)\n"
        "    print(forward, _widest_line(ctx), ctx.error)\n"
        "    glfw.destroy_window(window)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        env=xserver.env(),
        text=True,
        capture_output=True,
        timeout=TIMEOUT,
    )
    assert result.returncode == 0, result.stderr
    forward, plain = result.stdout.splitlines()
    assert forward == "True 1.0 GL_NO_ERROR"
    assert plain.startswith("False ") and float(plain.split()[1]) > 1.0


def test_a_callers_own_headless_context_is_current_again_after_show(launch, tmp_path):
    script = (
        "import numpy as np, trimesh, orbitview\n"
        "from orbitview.gl.context import create_context\n"
        "from orbitview.gl.offscreen import OffscreenRenderer\n"
        "ctx = create_context()\n"
        "offscreen = OffscreenRenderer((64, 48), ctx=ctx)\n"
        "offscreen.set_model(trimesh.creation.box())\n"
        "before = offscreen.render()\n"
        "orbitview.show(trimesh.creation.annulus(0.5, 1.0, 0.5), size=(320, 240))\n"
        "after = offscreen.render()\n"
        "print('same', np.array_equal(before, after), before.mean() > 20, flush=True)\n"
    )
    app = launch([], name="Trimesh", command=[sys.executable, "-c", script])
    app.key("q")
    assert app.process.wait(timeout=TIMEOUT) == 0, app.stderr()
    assert "same True True" in app.stdout()


@pytest.mark.parametrize(
    ("name", "status", "said"), [("SIGTERM", 143, "terminated"), ("SIGINT", 130, "interrupted")]
)
def test_sigterm_and_ctrl_c_close_the_window_cleanly(launch, name, status, said):
    import signal

    app = launch([BUNNY])
    app.drag(1, [(200, 150), (240, 170)])  # callbacks have run: where Ctrl-C used to be lost
    app.process.send_signal(getattr(signal, name))
    app.process.wait(timeout=TIMEOUT)
    assert app.process.returncode == status, app.stderr()
    assert app.stderr().strip().endswith(f"orbitview: {said}")
    assert "Exception ignored" not in app.stderr() and "Traceback" not in app.stderr()


# --- feedback in the window ---------------------------------------------------------------
def bright_text_pixels(image: np.ndarray, box: tuple[slice, slice]) -> int:
    """Near-white pixels (glyphs) in a region where the model and background are greyer."""
    return int((image[box].min(axis=2) > 225).sum())


def test_a_toggle_shows_a_message_that_fades(launch):
    app = launch([DATA / "box.obj"])
    corner = (slice(SIZE[1] - 60, SIZE[1]), slice(0, 360))  # bottom-left
    assert bright_text_pixels(app.window_image(), corner) == 0
    app.key("w")
    wait_for(lambda: bright_text_pixels(app.window_image(), corner) > 50, TIMEOUT, "message")
    assert "wireframe on" in app.stdout()  # the terminal line stays
    wait_for(lambda: bright_text_pixels(app.window_image(), corner) == 0, TIMEOUT, "fade")


def test_h_shows_the_key_table_in_the_window_and_h_again_hides_it(launch):
    app = launch([DATA / "box.obj"])
    middle = (slice(SIZE[1] // 4, 3 * SIZE[1] // 4), slice(SIZE[0] // 4, 3 * SIZE[0] // 4))
    before = bright_text_pixels(app.window_image(), middle)
    app.key("h")
    wait_for(lambda: bright_text_pixels(app.window_image(), middle) > before + 500, TIMEOUT, "help")
    app.key("h")
    wait_for(lambda: bright_text_pixels(app.window_image(), middle) <= before, TIMEOUT, "hidden")


def test_stepping_to_a_bad_file_shows_its_error_in_the_window(launch, tmp_path):
    (tmp_path / "bad.obj").write_bytes(b"\0\0\0 not an obj")
    app = launch([DATA / "box.obj", tmp_path / "bad.obj"])
    strip = (slice(SIZE[1] - 60, SIZE[1]), slice(0, SIZE[0]))
    before = app.window_image()[strip].astype(int)
    app.key("Right")  # the bad one is skipped: the list wraps to box.obj, shown still

    def changed() -> float:
        return float(
            (np.abs(app.window_image()[strip].astype(int) - before).max(axis=2) > 40).mean()
        )

    wait_for(lambda: changed() > 0.02, TIMEOUT, "the error in the window")  # a text panel
    assert "bad.obj" in app.stderr()


def test_pick_copies_the_files_coordinates_and_measure_draws_a_ruler(launch, headless, tmp_path):
    """D, a click: the point under the cursor on the X clipboard, in the file's coordinates
    (a cube 1e6 from the origin); U, two clicks by its corners: the edge, snapped, drawn."""
    if missing_tools("xclip"):
        pytest.skip("needs xclip")
    import trimesh

    offset = np.array([1e6, -2e6, 1e6])
    path = tmp_path / "far-cube.stl"
    trimesh.creation.box(extents=(2.0, 2.0, 2.0)).apply_translation(offset).export(path)
    app = launch([path])

    app.key("d")
    app.xdo("mousemove", "--window", app.window, SIZE[0] // 2, SIZE[1] // 2, "click", 1)
    text = wait_for(app.clipboard, TIMEOUT, "the picked point on the clipboard", 0.2)
    point = np.array([float(re.search(rf"{a}=(\S+)", text)[1]) for a in "xyz"])
    # the front view of a z-up STL sees its -y face: y is the face's, x and z inside it
    assert abs(point[1] - (offset[1] - 1.0)) < 2e-3
    assert np.all(np.abs((point - offset)[[0, 2]]) < 1.0)
    normal = re.search(r"normal \((\S+), (\S+), (\S+)\)", text).groups()
    np.testing.assert_allclose([float(v) for v in normal], (0.0, -1.0, 0.0), atol=1e-3)
    app.key("d", "u")
    camera = headless.home(path, up=headless.model(path).up)
    for corner in ((1.0, -1.0, 1.0), (-1.0, -1.0, 1.0)):  # the top edge, clicked just inside
        x, y = camera.project(corner, SIZE)
        inside = (round(x - 2 * corner[0]), round(y + 2 * corner[2]))
        app.xdo("mousemove", "--window", app.window, *inside, "click", 1)
    wait_for(lambda: "measure: 2 units" in app.stdout(), TIMEOUT, "the measured edge")
    shot = app.screenshot(SIZE)  # the ruler is in screenshots
    from orbitview.gl.rulers import RULER_COLOR

    ruler = np.abs(shot.astype(int) - np.array(RULER_COLOR[:3])).max(axis=2) < 40
    assert ruler.sum() > 100


def test_a_click_on_a_sphere_picks_its_front_point(launch, tmp_path):
    """D, a click on the middle of a sphere (radius 10, far from the origin): the point on
    the clipboard is the sphere's point facing the front view, within its facets' sag,
    and its normal points at the viewer."""
    if missing_tools("xclip"):
        pytest.skip("needs xclip")
    import trimesh

    centre = np.array([500.0, 250.0, -300.0])
    path = tmp_path / "sphere.obj"  # OBJ: y up, the front view looks along -z
    trimesh.creation.icosphere(subdivisions=5, radius=10.0).apply_translation(centre).export(path)
    app = launch([path])

    app.key("d")
    app.xdo("mousemove", "--window", app.window, SIZE[0] // 2, SIZE[1] // 2, "click", 1)
    text = wait_for(app.clipboard, TIMEOUT, "the picked point on the clipboard", 0.2)
    point = np.array([float(re.search(rf"{a}=(\S+)", text)[1]) for a in "xyz"])
    assert abs(np.linalg.norm(point - centre) - 10.0) < 0.05  # on it: a facet sags 0.1%
    np.testing.assert_allclose(point, centre + np.array([0.0, 0.0, 10.0]), atol=0.2)  # facing us
    normal = [float(v) for v in re.search(r"normal \((\S+), (\S+), (\S+)\)", text).groups()]
    assert normal[2] > 0.99
