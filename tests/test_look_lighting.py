"""The lights: a key above and to the left of the eye, a fill from the right and an ambient,
fixed to the camera, so faces of different directions get clearly different shades."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import trimesh
from pyglm import glm

from orbitview.camera.camera import Camera
from orbitview.camera.views import standard_orientation
from orbitview.gl.frame import RenderStyle

pytestmark = pytest.mark.egl

SIZE = (320, 240)
#: The centres of the unit cube's faces the 'iso' view sees: right (+x), top (+y), left (+z).
ISO_FACES = {"+x": (0.5, 0.0, 0.0), "+y": (0.0, 0.5, 0.0), "+z": (0.0, 0.0, 0.5)}
STYLES = {
    "smooth": RenderStyle(),
    "flat": RenderStyle(flat_shading=True),
    "wireframe": RenderStyle(wireframe=True),
}


def luminance(rgb: np.ndarray) -> float:
    """Rec. 709 luma of a mean sRGB colour, 0-255."""
    return float(np.dot(rgb, [0.2126, 0.7152, 0.0722]))


def pixel_of(fresh, camera: Camera, point: tuple[float, float, float]) -> tuple[int, int]:
    """(column, row) of a scene point in the picture, through the renderer's own matrices."""
    near, far = fresh.renderer.clip_planes(camera)
    clip = (
        camera.projection_matrix(SIZE[0] / SIZE[1], near, far)
        * camera.view_matrix()
        * glm.vec4(*point, 1.0)
    )
    x, y = clip.x / clip.w, clip.y / clip.w
    return int((x + 1.0) / 2.0 * SIZE[0]), int((1.0 - y) / 2.0 * SIZE[1])


def face_shades(fresh, orientation: glm.quat, faces: dict) -> dict[str, float]:
    """The luminance of each face: the mean of a 9x9 patch around its projected centre
    (away from the edges, so the wireframe's lines stay out of it)."""
    fresh.resize(SIZE)
    model = fresh.set_model(trimesh.creation.box((1.0, 1.0, 1.0)))
    camera = Camera(orientation=orientation).fit(model.bounds, aspect=SIZE[0] / SIZE[1])
    image = fresh.render(camera).astype(float)
    shades = {}
    for name, point in faces.items():
        column, row = pixel_of(fresh, camera, point)
        patch = image[row - 4 : row + 5, column - 4 : column + 5].reshape(-1, 3)
        shades[name] = luminance(patch.mean(axis=0))
    return shades


@pytest.mark.parametrize("style", list(STYLES))
def test_the_three_faces_of_a_cube_in_the_iso_view_differ_in_shade(fresh, style):
    fresh.style = STYLES[style]
    shades = face_shades(fresh, standard_orientation("iso"), ISO_FACES)
    for (a, la), (b, lb) in itertools.combinations(shades.items(), 2):
        assert abs(la - lb) >= 15, f"{style}: faces {a} and {b} both near {la:.0f}: {shades}"
    # The key comes from above: the top brightest, neither side black nor washed out.
    assert shades["+y"] == max(shades.values()) < 240
    assert min(shades.values()) > 60


def test_the_lights_turn_with_the_camera(fresh):
    """A face seen head-on gets the same shade whichever face of the model it is."""
    front = face_shades(fresh, standard_orientation("front"), {"+z": (0.0, 0.0, 0.5)})
    top = face_shades(fresh, standard_orientation("top"), {"+y": (0.0, 0.5, 0.0)})
    right = face_shades(fresh, standard_orientation("right"), {"+x": (0.5, 0.0, 0.0)})
    assert front["+z"] == pytest.approx(top["+y"], abs=1.5) == pytest.approx(right["+x"], abs=1.5)
    assert 100 < front["+z"] < 240


def test_a_dark_model_gets_a_lighter_background_and_keeps_its_colours(tmp_path):
    """blue_cube.dae (diffuse 0, 0.05, 0.38) was navy on the dark gradient: hard to see."""
    from pathlib import Path

    from PIL import Image

    from commandline import orbitview
    from orbitview.gl.frame import DARK_MODEL
    from orbitview.io.loader import load

    data = Path(__file__).parent / "data"
    assert (
        load(data / "blue_cube.dae").lightness() < DARK_MODEL < load(data / "bunny.ply").lightness()
    )

    def picture(*options: str) -> np.ndarray:
        out = tmp_path / f"cube{len(options)}.png"
        result = orbitview(
            data / "blue_cube.dae", "--screenshot", out, "--size", "160x120", *options
        )
        assert result.returncode == 0, result.stderr
        return np.asarray(Image.open(out).convert("RGB")).astype(int)

    def luma(rgb: np.ndarray) -> np.ndarray:
        return rgb @ np.array([0.2126, 0.7152, 0.0722])

    shown = picture()
    cube = shown[..., 2] > shown[..., 0] + 40  # the blue faces
    assert cube[40:80, 60:100].all()
    assert luma(shown[~cube]).mean() - luma(shown[cube]).mean() > 80  # contrast (was 40)
    chosen = picture("--background", "0.1,0.1,0.1")  # a background asked for is kept
    assert np.abs(chosen[0, 0] - 26).max() <= 1
    inside = (slice(40, 80), slice(60, 100))  # the faces, edges left out
    assert np.abs(chosen[inside] - shown[inside]).max() <= 2  # the cube's colours, the same


def test_a_dense_wireframe_on_a_white_background_keeps_its_surface(tmp_path):
    """The bunny's wireframe on white came out near black (mean 82 of 255 over the
    model, the plain surface's 161): the lines are blended there, and still show."""
    from pathlib import Path

    from PIL import Image

    from commandline import orbitview

    def model_grey(*options: str) -> float:
        out = tmp_path / f"bunny{len(options)}.png"
        bunny = Path(__file__).parent / "data" / "bunny.ply"
        result = orbitview(bunny, "--screenshot", out, "--size", "400x300", *options)
        assert result.returncode == 0, result.stderr
        grey = np.asarray(Image.open(out).convert("L")).astype(int)
        return float(grey[grey < 250].mean())

    plain = model_grey("--background", "white")
    lines = model_grey("--background", "white", "--wireframe")
    assert 105 < lines < plain - 20  # the surface's shading shows, and so do the lines
