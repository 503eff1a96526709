"""A fast path for the commonest glTF 2.0 files (.glb, and .gltf with data: URIs or files
beside it): one mesh of one triangle primitive, drawn by one node of the scene, plain or
with COLOR_0 vertex colours (float or 8-bit), or with a material's base colour and its
base colour texture.

numpy reads the accessors and Pillow the texture, without importing trimesh (a second on
a small file). The reader copies trimesh's reading step by step, so that the model drawn
is the same to the bit: the node transforms are multiplied as trimesh's scene graph does
(near-identity matrices dropped, nearly rigid ones repaired), v of the UVs is flipped in
float32, the colours are rounded as `trimesh.visual.color.to_rgba` rounds them, and a file
trimesh would refuse is not read either. Anything else returns None and the file goes
through trimesh as usual: several meshes, primitives or instances (trimesh's order of the
parts), other modes than triangles, sparse, quantized or bufferless accessors, material,
texture or primitive extensions (Draco, meshopt, KTX2, WebP, specular-glossiness) and any
`extensionsRequired`, a texCoord other than 0, cameras that might move a frame, images
Pillow cannot decode, anything that warns, and every malformed value: the reader returns
None for those rather than guess, and never raises.

The file is checked first (`gltfcheck`: the container, the buffers' data, and the JSON's
shapes in one pass, `gltfjson`), so the reader takes the tree with plain dict and list
access; `gltfdata` reads the buffers, the accessors and the transform, this module the
look (materials, textures, colours) and puts the mesh together.
"""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.errors import counted
from orbitview.io import gltfdata
from orbitview.io.gltfcheck import GltfFile, check
from orbitview.io.gltfjson import TEXTURE_KEYS, Refused
from orbitview.io.probe import Probe, probed
from orbitview.mesh.model import WHITE, Appearance

#: trimesh's colour for a material without a baseColorFactor.
TRIMESH_DEFAULT_COLOR = (102, 102, 102, 255)


@dataclass
class GltfMesh:
    """The one drawn primitive of a glTF file, in world space."""

    vertices: np.ndarray  # (n, 3) float64, the node transforms applied
    faces: np.ndarray  # (m, 3) int64
    look: Appearance
    mirrored: bool  # the transform mirrors: the winding flips
    notes: list[str] = field(default_factory=list)  # what was left out, for the warnings


def read_simple(source: GltfFile | Probe | Path) -> GltfMesh | None:
    """The drawn primitive of a common glTF file, as trimesh would give it, else None.
    `source`: the header check's `GltfFile`, or the file (checked here)."""
    try:
        document = source if isinstance(source, GltfFile) else check(probed(source))[1]
        if document.verdict.refused is not None:
            return None
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = _read(document)
        return None if caught else mesh  # trimesh's path would report what warned
    except Exception:  # Refused, a LoadError, anything a malformed file makes numpy raise
        return None


def _read(document: GltfFile) -> GltfMesh:
    tree = document.tree
    folder = Path(os.path.abspath(document.facts.path)).parent.resolve()
    views = gltfdata.buffer_views(document, folder)
    images = _images(tree, views, folder)
    materials = [_material(tree, m, images) for m in document.verdict.materials]
    primitive = tree["meshes"][0]["primitives"][0]
    attributes = primitive["attributes"]
    wanted = ["POSITION", "TEXCOORD_0", "COLOR_0"]
    vertices, uv, colors, indices = gltfdata.arrays(
        tree, views, [attributes.get(name) for name in wanted] + [primitive.get("indices")]
    )
    if indices is not None:
        faces = indices.astype(np.int64).reshape(-1, 3)
    else:
        faces = np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
    look = _look(primitive, materials, uv, colors, len(vertices))
    faces, notes = _inside_declared(tree["accessors"][attributes["POSITION"]], vertices, faces)
    world, mirrored = gltfdata.placed(tree, document.verdict.mesh_path, vertices)
    return GltfMesh(world, faces, look, mirrored, notes)


def _inside_declared(
    accessor: dict, vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, list[str]]:
    """The faces without a vertex outside the accessor's declared min/max, and a note of
    what was left out (the rest is framed and drawn)."""
    outside = gltfdata.outside_declared(accessor, vertices)
    if outside is None:
        return faces, []
    in_range = ((faces >= 0) & (faces < len(vertices))).all(axis=1)
    bad = np.zeros(len(faces), dtype=bool)
    bad[in_range] = outside[faces[in_range]].any(axis=1)
    with np.errstate(invalid="ignore"):
        farthest = float(np.nanmax(np.abs(vertices[outside].astype(np.float64)), initial=0.0))
    many = int(outside.sum())
    vertices_out = "1 vertex" if many == 1 else f"{many:,} vertices"
    note = (
        f"{vertices_out} outside the bounds its POSITION accessor declares (min "
        f"{accessor['min']}, max {accessor['max']}; up to {farthest:.3g}): "
        f"{counted(int(bad.sum()), 'face')} using them left out, the rest framed"
    )
    return faces[~bad], [note]


# --- images and materials --------------------------------------------------------------
def _images(tree: dict, views: list[bytes], folder: Path) -> list[Any] | None:
    """Each image opened by Pillow (None where trimesh would skip it), or None without
    'images': trimesh then resolves no texture at all."""
    if "images" not in tree:
        return None
    from PIL import Image

    images: list[Any] = []
    for image in tree["images"]:
        opened = None
        if image.get("mimeType", "") != "image/ktx2":
            if "bufferView" in image:
                blob: bytes | None = views[image["bufferView"]]
            else:
                try:
                    blob = gltfdata.uri_bytes(image["uri"], folder)
                except gltfdata.Missing:
                    blob = None  # trimesh skips it (any other failure: a warning)
            if blob is not None:
                try:
                    opened = Image.open(io.BytesIO(blob))
                except Exception:
                    opened = None
        images.append(opened)
    return images


@dataclass
class _Material:
    factor: tuple[int, int, int, int] | None  # baseColorFactor as trimesh rounds it
    texture: Any  # the base colour image (Pillow), or None


def _material(tree: dict, flat: dict, images: list[Any] | None) -> _Material:
    """What of a checked material (its pbrMetallicRoughness folded in) the drawing needs;
    a texture whose image trimesh skips is `Refused`."""
    texture = None
    for key in TEXTURE_KEYS:
        if key in flat:
            image = images[tree["textures"][flat[key]["index"]]["source"]]  # type: ignore[index]
            if image is None:
                raise Refused("an image trimesh skips")
            texture = image if key == "baseColorTexture" else texture
    factor = flat.get("baseColorFactor")
    return _Material(None if factor is None else _factor(np.array(factor, np.float64)), texture)


def _factor(values: np.ndarray) -> tuple[int, int, int, int]:
    """A colour factor as `to_rgba` makes it, (4,) uint8."""
    values = values.copy()
    values[~np.isfinite(values)] = 0.0
    values = np.clip(values * 255, 0.0, 255).round()
    if values.shape == (3,):
        values = np.append(values, 255)
    return tuple(int(c) for c in values.astype(np.uint8))  # type: ignore[return-value]


def _vertex_colors(colors: np.ndarray) -> np.ndarray:
    """COLOR_0 as `to_rgba` turns it into (n, 4) uint8 (floats scaled and rounded, 8-bit
    ones kept; the check leaves 16-bit ones to trimesh: the trimesh releases this project
    allows scale them down in different ways)."""
    if colors.dtype.kind == "f":
        colors = colors.copy()
        colors[~np.isfinite(colors)] = 0.0
        colors = np.clip(colors * 255, 0.0, 255).round()
    if colors.shape[1] == 3:
        colors = np.column_stack((colors, 255 * np.ones(len(colors))))
    return np.ascontiguousarray(colors.astype(np.uint8))


def _look(
    primitive: dict,
    materials: list[_Material],
    uv: np.ndarray | None,
    colors: np.ndarray | None,
    n: int,
) -> Appearance:
    """The appearance orbitview's trimesh path gives the primitive (scene._read_visual),
    from its TEXCOORD_0 and COLOR_0 arrays (None where it has none)."""
    if "material" in primitive:
        material = materials[primitive["material"]]
        if uv is not None:
            uv = uv.copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # trimesh moves the origin to the lower left
        if material.texture is None or uv is None or len(uv) != n:
            color = TRIMESH_DEFAULT_COLOR if material.factor is None else material.factor
            return Appearance(base_color=color)  # COLOR_0 is kept apart by trimesh: not drawn
        texture = np.asarray(material.texture.convert("RGBA"))
        if texture.ndim != 3 or 0 in texture.shape:
            raise Refused("an empty texture")
        return Appearance(
            base_color=WHITE if material.factor is None else material.factor,
            uvs=np.nan_to_num(uv.astype(np.float64), nan=0.0, posinf=0.0, neginf=0.0),
            texture=np.ascontiguousarray(np.flipud(texture)),
        )
    if colors is not None and len(colors) == n:
        return Appearance(vertex_colors=_vertex_colors(colors))
    return Appearance()
