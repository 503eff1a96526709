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

`gltfjson` reads the container, the accessors and the scene; this module reads the look
(materials, textures, colours) and puts the mesh together.
"""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.io.gltfjson import (
    Missing,
    Refused,
    accessor_reader,
    as_dict,
    as_index,
    as_list,
    as_numbers,
    buffer_views,
    check_tree,
    is_number,
    mirrors,
    parse_json,
    read_glb,
    the_primitive,
    transformed,
    uri_bytes,
    world_matrix,
)
from orbitview.io.probe import Probe, probed
from orbitview.mesh.model import WHITE, Appearance

#: trimesh's colour for a material without a baseColorFactor.
TRIMESH_DEFAULT_COLOR = (102, 102, 102, 255)
_TEXTURE_KEYS = (
    "baseColorTexture",
    "metallicRoughnessTexture",
    "normalTexture",
    "occlusionTexture",
    "emissiveTexture",
)
_NUMBER_KEYS = ("metallicFactor", "roughnessFactor", "alphaCutoff")
_MATERIAL_KEYS = frozenset(
    {*_TEXTURE_KEYS, *_NUMBER_KEYS, "name", "baseColorFactor", "emissiveFactor"}
    | {"alphaMode", "doubleSided", "extras", "extensions"}
)
_ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")


@dataclass
class GltfMesh:
    """The one drawn primitive of a glTF file, in world space."""

    vertices: np.ndarray  # (n, 3) float64, the node transforms applied
    faces: np.ndarray  # (m, 3) int64
    look: Appearance
    mirrored: bool  # the transform mirrors: the winding flips


def read_simple(source: Probe | Path) -> GltfMesh | None:
    """The drawn primitive of a common glTF file, as trimesh would give it, else None."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = _read(probed(source))
        return None if caught else mesh  # trimesh's path would report what warned
    except Exception:  # Refused, or anything a malformed file makes numpy or Pillow raise
        return None


def _read(facts: Probe) -> GltfMesh:
    data = facts.path.read_bytes()
    folder = Path(os.path.abspath(facts.path)).parent.resolve()
    if facts.ext == "glb":
        tree, buffers = read_glb(data, folder)
    else:
        tree = parse_json(data)
        buffers = [uri_bytes(as_dict(b).get("uri"), folder) for b in as_list(tree, "buffers")]
    check_tree(tree)
    views = buffer_views(tree, buffers)
    read = accessor_reader(tree, views)
    images = _images(tree, views, folder)
    materials = [_material(tree, m, images) for m in as_list(tree, "materials")]
    primitive, attributes = the_primitive(tree)
    matrix = world_matrix(tree)
    vertices = read(attributes.get("POSITION"))
    if vertices.dtype != np.float32 or vertices.shape[1:] != (3,) or not len(vertices):
        raise Refused("positions that are not float32 xyz")
    if "indices" in primitive:
        indices = read(primitive["indices"])
        if indices.dtype.kind != "u" or indices.shape[1:] != (1,):
            raise Refused("indices that are not unsigned scalars")
        faces = indices.astype(np.int64).reshape(-1, 3)
    else:
        faces = np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
    look = _look(primitive, attributes, materials, read, len(vertices))
    return GltfMesh(transformed(vertices, matrix), faces, look, mirrors(matrix))


# --- images and materials --------------------------------------------------------------
def _images(tree: dict, views: list[bytes], folder: Path) -> list[Any] | None:
    """Each image opened by Pillow (None where trimesh would skip it), or None without
    'images': trimesh then resolves no texture at all."""
    if "images" not in tree:
        return None
    from PIL import Image

    images: list[Any] = []
    for image in as_list(tree, "images"):
        image = as_dict(image)
        opened = None
        if image.get("mimeType", "") != "image/ktx2":
            if "bufferView" in image:
                blob: bytes | None = views[as_index(image["bufferView"], views)]
            else:
                try:
                    blob = uri_bytes(image.get("uri"), folder)
                except Missing:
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


def _material(tree: dict, material: Any, images: list[Any] | None) -> _Material:
    """What of a material the drawing needs, once checked to build trimesh's
    `PBRMaterial` without an error (else trimesh fails the whole file)."""
    flat = dict(as_dict(material))
    if flat.get("extensions"):
        raise Refused("material extensions")
    if "pbrMetallicRoughness" in flat:
        flat.update(as_dict(flat.pop("pbrMetallicRoughness")))
    if not set(flat) <= _MATERIAL_KEYS:
        raise Refused("material keys trimesh may not take")
    for key in _NUMBER_KEYS:
        if flat.get(key) is not None and not is_number(flat[key]):
            raise Refused("a material number that is not one")
    name, mode = flat.get("name"), flat.get("alphaMode")
    if name is not None and not isinstance(name, str):
        raise Refused("a material name that is not text")
    if mode is not None and (not isinstance(mode, str) or mode.upper().strip() not in _ALPHA_MODES):
        raise Refused("an odd alphaMode")
    if isinstance(flat.get("doubleSided"), (list, dict)) or not isinstance(
        flat.get("extras", {}), dict
    ):
        raise Refused("odd doubleSided or extras")
    emissive = flat.get("emissiveFactor")
    if emissive is not None and (as_numbers(emissive, (3,)) < 0).any():
        raise Refused("an odd emissiveFactor")
    factor = flat.get("baseColorFactor")
    texture = None
    for key in _TEXTURE_KEYS:
        if key in flat:
            image = _texture_image(tree, flat[key], images)
            texture = image if key == "baseColorTexture" else texture
    return _Material(None if factor is None else _factor(as_numbers(factor, (3, 4))), texture)


def _texture_image(tree: dict, info: Any, images: list[Any] | None) -> Any:
    """The image a texture info names (trimesh's lookup), or None if there are no images."""
    info = as_dict(info)
    if info.get("texCoord", 0) != 0 or "index" not in info or images is None:
        if images is None or "index" not in info:
            raise Refused("a texture trimesh may look up its own way")
        raise Refused("a texCoord other than 0")
    textures = as_list(tree, "textures")
    texture = as_dict(textures[as_index(info["index"], textures)])
    if texture.get("extensions") or "source" not in texture:
        raise Refused("a texture extension, or no source")
    image = images[as_index(texture["source"], images)]
    if image is None:
        raise Refused("an image trimesh skips")
    return image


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
    ones kept). 16-bit colours are trimesh's: the trimesh releases this project allows
    scale them down in different ways."""
    if colors.dtype.kind == "f":
        colors = colors.copy()
        colors[~np.isfinite(colors)] = 0.0
        colors = np.clip(colors * 255, 0.0, 255).round()
    elif colors.dtype != np.uint8:
        raise Refused("16-bit or signed colours")
    if colors.shape[1] == 3:
        colors = np.column_stack((colors, 255 * np.ones(len(colors))))
    return np.ascontiguousarray(colors.astype(np.uint8))


def _look(
    primitive: dict, attributes: dict, materials: list[_Material], read: Any, n: int
) -> Appearance:
    """The appearance orbitview's trimesh path gives the primitive (scene._read_visual)."""
    if "material" in primitive:
        material = materials[as_index(primitive["material"], materials)]
        uv = None
        if "TEXCOORD_0" in attributes:
            uv = read(attributes["TEXCOORD_0"])
            if uv.dtype != np.float32 or uv.shape[1:] != (2,):
                raise Refused("UVs that are not float32")
            uv = uv.copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # trimesh moves the origin to the lower left
        if "COLOR_0" in attributes:
            read(attributes["COLOR_0"])  # read, and kept apart by trimesh: not drawn
        if material.texture is None or uv is None or len(uv) != n:
            color = TRIMESH_DEFAULT_COLOR if material.factor is None else material.factor
            return Appearance(base_color=color)
        texture = np.asarray(material.texture.convert("RGBA"))
        if texture.ndim != 3 or 0 in texture.shape:
            raise Refused("an empty texture")
        return Appearance(
            base_color=WHITE if material.factor is None else material.factor,
            uvs=np.nan_to_num(uv.astype(np.float64), nan=0.0, posinf=0.0, neginf=0.0),
            texture=np.ascontiguousarray(np.flipud(texture)),
        )
    if "COLOR_0" in attributes:
        colors = read(attributes["COLOR_0"])
        if colors.ndim != 2 or colors.shape[1] not in (3, 4):
            raise Refused("colours that are not RGB or RGBA")
        if len(colors) == n:
            return Appearance(vertex_colors=_vertex_colors(colors))
    return Appearance()
