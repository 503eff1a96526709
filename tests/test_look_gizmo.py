"""The axes gizmo: axes thicker than a pixel, labelled X, Y and Z at their ends, sized by
the UI scale so that it reads the same at 100% and 200%."""

from __future__ import annotations

import numpy as np
import pytest

from orbitview.camera.camera import Camera
from orbitview.gl.frame import RenderStyle
from orbitview.gl.overlays import AXIS_LENGTH, GIZMO_PIXELS, LABEL_COLORS, LABEL_GAP

pytestmark = pytest.mark.egl

GREY = (0.5, 0.5, 0.5)


def gizmo(fresh, scale: float) -> np.ndarray:
    """The gizmo's square (first row at the top) of an empty scene seen from the front:
    x to the right, y up, z at the eye."""
    size = (int(320 * scale), int(240 * scale))
    fresh.resize(size)
    fresh.renderer.set_model(None)
    fresh.style = RenderStyle(show_axes=True, ui_scale=scale).with_background(GREY)
    image = fresh.render(Camera()).astype(int)
    side = int(GIZMO_PIXELS * scale)
    return image[-side:, :side]


def near(image: np.ndarray, color, tolerance: int = 40) -> np.ndarray:
    return np.abs(image - np.array(color[:3])).max(axis=2) < tolerance


def tinted(image: np.ndarray, channel: int) -> np.ndarray:
    """Pixels clearly of one axis's hue (its channel 40 above both others): the line's
    anti-aliased edges count, the grey background does not."""
    others = [c for c in range(3) if c != channel]
    return image[..., channel] > image[..., others].max(axis=2) + 40


def axis_pixels(square: np.ndarray, axis: int, scale: float) -> np.ndarray:
    """The axis's hue along its own stretch (x: right of the centre, y: above it), short
    of its letter."""
    side = square.shape[0]
    centre, length = side // 2, int(AXIS_LENGTH * scale)
    mask = tinted(square, axis)
    if axis == 0:
        return mask[centre - length // 2 : centre + length // 2, centre : centre + length]
    return mask[centre - length : centre, centre - length // 2 : centre + length // 2]


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_each_axis_is_a_thick_line(fresh, scale):
    square = gizmo(fresh, scale)
    for axis in (0, 1):  # x and y lie across the screen from the front
        stretch = axis_pixels(square, axis, scale)
        length = AXIS_LENGTH * scale
        assert stretch.sum() > 2.5 * length, (axis, stretch.sum())
        across = stretch.sum(axis=0 if axis == 0 else 1)  # per step along the axis
        assert np.median(across[2:-2]) >= 3 * scale, f"axis {axis}: {across}"


def test_the_gizmo_at_200_percent_covers_four_times_the_pixels(fresh):
    counts = [axis_pixels(gizmo(fresh, s), 0, s).sum() for s in (1.0, 2.0)]
    assert 3.0 < counts[1] / counts[0] < 5.0, counts


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_the_letters_sit_past_the_axis_ends(fresh, scale):
    square = gizmo(fresh, scale)
    side = square.shape[0]
    centre = np.array([side / 2.0, side / 2.0])  # (column, row from the bottom)
    reach = (AXIS_LENGTH + LABEL_GAP) * scale
    where = {
        0: centre + np.array([reach, 0.0]),  # X to the right of the x axis's end
        1: centre + np.array([0.0, reach]),  # Y above the y axis's end
        # Z, at the eye, beside the centre where the other two leave room: down and left
        2: centre - np.array([0.7, 0.7]) * LABEL_GAP * scale,
    }
    half = int(7 * scale)
    for axis, (column, row_up) in where.items():
        row = side - int(row_up)
        patch = square[
            max(row - half, 0) : row + half, max(int(column) - half, 0) : int(column) + half
        ]
        letter = near(patch, LABEL_COLORS[axis], 45).sum()
        outline = (patch.max(axis=2) < 50).sum()  # the dark edge around the letter
        assert letter >= 6 * scale * scale and outline >= 6 * scale, (axis, letter, outline)
