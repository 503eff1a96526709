"""Point clouds with normals are lit like surfaces, in the colours their PLY file gives
(red/green/blue or diffuse_red/diffuse_green/diffuse_blue, with alpha when present)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from commandline import orbitview
from orbitview.camera.camera import Camera
from orbitview.gl.frame import DEFAULT_POINT_SIZE, SPARSE_POINT_SIZE, point_size_for
from orbitview.io.files import read_file
from orbitview.io.loader import load
from orbitview.io.scene import world_parts
from orbitview.mesh.model import DEFAULT_COLOR, POINTS, WHITE, Model, Primitive

SIZE = (240, 240)
_TYPES = {"f4": "float", "u1": "uchar"}


def sphere_points(n: int = 20000, seed: int = 1) -> np.ndarray:
    """Points spread over the unit sphere: each is its own outward normal."""
    points = np.random.default_rng(seed).normal(size=(n, 3))
    return points / np.linalg.norm(points, axis=1, keepdims=True)


def write_ply(path: Path, points, normals=None, colors=None, color_names=()) -> Path:
    """A binary little-endian PLY of points, with nx/ny/nz and the named uchar colours."""
    fields = [(axis, "<f4") for axis in "xyz"]
    if normals is not None:
        fields += [(name, "<f4") for name in ("nx", "ny", "nz")]
    fields += [(name, "u1") for name in color_names]
    data = np.zeros(len(points), dtype=fields)
    for axis, name in enumerate("xyz"):
        data[name] = points[:, axis]
    if normals is not None:
        for axis, name in enumerate(("nx", "ny", "nz")):
            data[name] = normals[:, axis]
    for column, name in enumerate(color_names):
        data[name] = colors[:, column]
    header = [
        "ply",
        "format binary_little_endian 1.0",
        f"element vertex {len(points)}",
        *(f"property {_TYPES[kind[-2:]]} {name}" for name, kind in fields),
        "end_header",
    ]
    path.write_bytes(("\n".join(header) + "\n").encode() + data.tobytes())
    return path


def the_part(path: Path):
    parts, warnings = world_parts(read_file(path))
    assert len(parts) == 1 and not warnings
    assert parts[0].mode == POINTS
    return parts[0]


def points_model(path: Path) -> Model:
    """The file's points as the loader makes a Primitive of a `Part`, normals passed on."""
    part = the_part(path)
    positions = part.positions.astype(np.float32)
    base = DEFAULT_COLOR if part.colors is None else WHITE
    primitive = Primitive(POINTS, positions, normals=part.normals, colors=part.colors)
    primitive.base_color = base
    return Model([primitive], np.array([positions.min(axis=0), positions.max(axis=0)], float))


def render(fresh, model: Model, point_size: float = 6.0) -> np.ndarray:
    fresh.resize(SIZE)
    fresh.set_model(model)
    fresh.style.point_size = point_size
    return fresh.render(Camera().fit(model.bounds)).astype(int)


def lit_and_dark_sides(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean colours of patches on the sphere's upper left (towards the key light) and its
    lower right (away from it), at 0.55 of its radius from its centre."""
    height, width = image.shape[:2]
    radius = _radius_pixels(image)
    offset = int(0.55 * radius / np.sqrt(2))
    cy, cx = height // 2, width // 2
    lit = image[cy - offset - 4 : cy - offset + 5, cx - offset - 4 : cx - offset + 5]
    dark = image[cy + offset - 4 : cy + offset + 5, cx + offset - 4 : cx + offset + 5]
    return lit.reshape(-1, 3).mean(axis=0), dark.reshape(-1, 3).mean(axis=0)


def _radius_pixels(image: np.ndarray) -> float:
    """Half the width of the sphere's row through the centre (differs from the corner)."""
    row = image[image.shape[0] // 2]
    covered = np.flatnonzero(np.abs(row - image[image.shape[0] // 2, 0]).max(axis=1) > 20)
    return (covered[-1] - covered[0]) / 2.0


def luminance(rgb: np.ndarray) -> float:
    return float(np.dot(rgb, [0.2126, 0.7152, 0.0722]))


def test_ply_point_normals_and_diffuse_colours_are_read(tmp_path):
    points = sphere_points(500)
    colors = np.tile([40, 90, 220, 128], (len(points), 1))
    names = ("diffuse_red", "diffuse_green", "diffuse_blue", "diffuse_alpha")
    part = the_part(write_ply(tmp_path / "s.ply", points, points, colors, names))
    assert part.normals is not None and part.normals.dtype == np.float32
    assert np.allclose(part.normals, points, atol=1e-6)
    assert part.colors is not None and (part.colors == [40, 90, 220, 128]).all()


def test_ply_points_without_normals_have_none(tmp_path):
    part = the_part(write_ply(tmp_path / "s.ply", sphere_points(500)))
    assert part.normals is None and part.colors is None


@pytest.mark.egl
def test_points_with_normals_are_lit_bright_towards_the_key_light(fresh, tmp_path):
    points = sphere_points()
    lit, dark = lit_and_dark_sides(
        render(fresh, points_model(write_ply(tmp_path / "n.ply", points, points)))
    )
    assert luminance(lit) > luminance(dark) + 40, (lit, dark)
    assert luminance(dark) > 40  # the fill and the ambient: dark, not black


@pytest.mark.egl
def test_points_without_normals_stay_one_flat_colour(fresh, tmp_path):
    lit, dark = lit_and_dark_sides(
        render(fresh, points_model(write_ply(tmp_path / "p.ply", sphere_points())))
    )
    assert abs(luminance(lit) - luminance(dark)) < 3


@pytest.mark.egl
@pytest.mark.parametrize(
    "names", [("red", "green", "blue"), ("diffuse_red", "diffuse_green", "diffuse_blue")]
)
def test_lit_points_keep_the_files_colours(fresh, tmp_path, names):
    points = sphere_points()
    colors = np.tile([40, 90, 220], (len(points), 1))
    path = write_ply(tmp_path / "c.ply", points, points, colors, names)
    lit, dark = lit_and_dark_sides(render(fresh, points_model(path)))
    for side in (lit, dark):  # blue (the lit side has a white highlight in it)
        r, g, b = side
        assert b > g > r and b > r + 80, side
    r, g, b = dark  # out of the highlight: the file's proportions
    assert b > 1.8 * g and g > 1.5 * r, dark
    assert luminance(lit) > luminance(dark) + 20


@pytest.mark.egl
def test_translucent_points_blend_with_what_is_behind_them(fresh, tmp_path):
    """A flat square of points facing the eye, in red with the file's alpha: at alpha 128
    the picture is halfway between the opaque square and the background."""
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 120), np.linspace(-1, 1, 120)), -1)
    points = np.column_stack([grid.reshape(-1, 2), np.zeros(grid.size // 2)])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    centre = {}
    for alpha in (255, 128, 0):
        colors = np.tile([230, 40, 30, alpha], (len(points), 1))
        path = write_ply(
            tmp_path / f"a{alpha}.ply", points, normals, colors, ("red", "green", "blue", "alpha")
        )
        image = render(fresh, points_model(path), point_size=8.0)
        centre[alpha] = image[110:131, 110:131].reshape(-1, 3).mean(axis=0)
    opaque, half, background = centre[255], centre[128], centre[0]
    assert opaque[0] > background[0] + 60  # the red square is there
    expected = (opaque + background) / 2.0
    assert np.abs(half - expected).max() < 12, (half, expected)


@pytest.mark.egl
def test_a_loaded_ply_point_cloud_with_normals_is_lit(fresh, tmp_path):
    points = sphere_points()
    model = load(write_ply(tmp_path / "n.ply", points, points))
    lit, dark = lit_and_dark_sides(render(fresh, model))
    assert luminance(lit) > luminance(dark) + 40


@pytest.mark.parametrize(
    ("points", "picture", "size"),
    [
        (0, (1280, 720), DEFAULT_POINT_SIZE),  # a mesh
        (70_051, (320, 240), DEFAULT_POINT_SIZE),  # pond.0.ply: dense
        (5_000, (1280, 720), DEFAULT_POINT_SIZE),
        (2_000, (1280, 720), pytest.approx(3.58, abs=0.01)),
        (100, (640, 480), pytest.approx(9.24, abs=0.01)),
        (100, (1280, 720), SPARSE_POINT_SIZE),  # never blobs
    ],
)
def test_a_sparse_clouds_default_point_size_follows_its_density(points, picture, size):
    assert point_size_for(points, picture) == size


@pytest.mark.egl
def test_a_tiny_cloud_is_drawn_visible_by_default(tmp_path):
    """100 points at 3 px were specks in a 640x480 picture."""
    cloud = tmp_path / "tiny.xyz"
    np.savetxt(cloud, np.random.default_rng(1).normal(size=(100, 3)))

    def lit(*options: str) -> int:
        out = tmp_path / f"tiny{len(options)}.png"
        result = orbitview(cloud, "--screenshot", out, "--size", "640x480", *options)
        assert result.returncode == 0, result.stderr
        picture = np.asarray(Image.open(out).convert("L")).astype(int)
        return int((picture > 150).sum())  # the light grey points on the dark gradient

    assert lit() > 5 * lit("--point-size", "3")
