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
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import struct
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.io.paths import extension
from orbitview.mesh.model import WHITE, Appearance

_GLB_MAGIC, _GLB_JSON, _GLB_BIN = 0x46546C67, 0x4E4F534A, 0x004E4942
_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_SHAPES = {"SCALAR": (1,), "VEC2": (2,), "VEC3": (3,), "VEC4": (4,)}
_SHAPES.update({"MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)})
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
_SUFFIXED = re.compile(r"(.*)_\d+")


class _Refused(Exception):
    """The file is outside what this reader matches trimesh on."""


class _Missing(_Refused):
    """A file a uri names is not there (trimesh goes on without an image)."""


@dataclass
class GltfMesh:
    """The one drawn primitive of a glTF file, in world space."""

    vertices: np.ndarray  # (n, 3) float64, the node transforms applied
    faces: np.ndarray  # (m, 3) int64
    look: Appearance
    mirrored: bool  # the transform mirrors: the winding flips


def read_simple(path: Path) -> GltfMesh | None:
    """The drawn primitive of a common glTF file, as trimesh would give it, else None."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = _read(Path(path))
        return None if caught else mesh  # trimesh's path would report what warned
    except Exception:  # _Refused, or anything a malformed file makes numpy or Pillow raise
        return None


def _read(path: Path) -> GltfMesh:
    data = path.read_bytes()
    folder = Path(os.path.abspath(path)).parent.resolve()
    if extension(path) == "glb":
        tree, buffers = _glb(data, folder)
    else:
        tree = _json(data)
        buffers = [_uri_bytes(_dict(b).get("uri"), folder) for b in _list(tree, "buffers")]
    _check_tree(tree)
    views = _views(tree, buffers)
    accessors = _list(tree, "accessors")
    for accessor in accessors:
        _accessor(tree, views, accessor, materialize=False)
    images = _images(tree, views, folder)
    materials = [_material(tree, m, images) for m in _list(tree, "materials")]
    primitive = _the_primitive(tree)
    matrix = _world_matrix(tree)

    def read(index: Any) -> np.ndarray:
        return _accessor(tree, views, accessors[_index(index, accessors)], materialize=True)

    attributes = _dict(primitive.get("attributes"))
    for index in attributes.values():
        _index(index, accessors)
    vertices = read(attributes.get("POSITION"))
    if vertices.dtype != np.float32 or vertices.shape[1:] != (3,) or not len(vertices):
        raise _Refused("positions that are not float32 xyz")
    if "indices" in primitive:
        indices = read(primitive["indices"])
        if indices.dtype.kind != "u" or indices.shape[1:] != (1,):
            raise _Refused("indices that are not unsigned scalars")
        faces = indices.astype(np.int64).reshape(-1, 3)
    else:
        faces = np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
    look = _look(primitive, attributes, materials, read, len(vertices))
    return GltfMesh(_transformed(vertices, matrix), faces, look, _mirrors(matrix))


# --- the containers -----------------------------------------------------------------
def _glb(data: bytes, folder: Path) -> tuple[dict, list[bytes]]:
    """The JSON and the buffers of a GLB, found as trimesh's `load_glb` finds them: each
    buffer without a uri takes the next chunk, and chunks are read to the file's end."""
    if len(data) < 20:
        raise _Refused("too short")
    magic, version, length, json_length, json_type = struct.unpack_from("<5I", data)
    if magic != _GLB_MAGIC or version != 2 or json_type != _GLB_JSON:
        raise _Refused("not a GLB 2 with its JSON first")
    if len(data) < 20 + json_length:
        raise _Refused("JSON chunk cut short")
    tree = _json(data[20 : 20 + json_length])
    infos = list(_list(tree, "buffers"))
    buffers = []
    start = offset = 20 + json_length
    while offset - start < length:
        if infos:
            info = _dict(infos.pop(0))
            if "uri" in info:
                buffers.append(_uri_bytes(info["uri"], folder))
                continue
        if offset + 8 > len(data):
            break
        chunk_length, chunk_type = struct.unpack_from("<2I", data, offset)
        offset += 8
        if offset + chunk_length > len(data):
            raise _Refused("a chunk cut short")  # trimesh raises
        if chunk_type == _GLB_BIN:
            buffers.append(data[offset : offset + chunk_length])
        offset += chunk_length
    return tree, buffers


def _json(data: bytes) -> dict:
    tree = json.loads(data.decode("utf-8"))
    if not isinstance(tree, dict):
        raise _Refused("JSON that is not an object")
    return tree


def _check_tree(tree: dict) -> None:
    """glTF 2 (as trimesh reads the version), with no extension it must understand."""
    asset = _dict(tree.get("asset", {}))
    version = asset.get("version", "2.0")
    if isinstance(version, bool) or not isinstance(version, (str, int, float)):
        raise _Refused("odd version")
    major = int(version.split(".", 1)[0]) if isinstance(version, str) else int(float(version))
    if major < 2:
        raise _Refused("glTF 1")
    if tree.get("extensionsRequired"):
        raise _Refused("required extensions")
    used = tree.get("extensionsUsed") or []
    if not isinstance(used, list) or {"KHR_draco_mesh_compression", "EXT_meshopt_compression"} & {
        str(name) for name in used
    }:
        raise _Refused("compressed meshes")


def _uri_bytes(uri: Any, folder: Path) -> bytes:
    """A buffer's or image's bytes as trimesh's `_uri_to_bytes` gets them: base64 after
    'base64,', else the file beside the model that orbitview's resolver would read."""
    if not isinstance(uri, str):
        raise _Refused("a uri that is not text")
    index = uri.find("base64,")
    if index >= 0:
        return base64.b64decode(uri[index + 7 :])
    found = None
    for candidate in (uri.strip(), uri.strip().lstrip("/"), os.path.split(uri)[-1]):
        where = (folder / candidate.strip()).resolve()
        if not where.is_relative_to(folder):
            continue
        if where.exists() and not where.is_file():
            raise _Refused("not a regular file")  # orbitview's resolver refuses it
        if found is None and where.exists():
            found = where
    if found is None:
        raise _Missing("a missing file")
    return found.read_bytes()


# --- buffer views and accessors -------------------------------------------------------
def _views(tree: dict, buffers: list[bytes]) -> list[bytes]:
    """Each buffer view's bytes; trimesh asserts that each has its full length."""
    if "bufferViews" not in tree:
        raise _Refused("no buffer views")
    views = []
    for view in _list(tree, "bufferViews"):
        view = _dict(view)
        start = _count(view.get("byteOffset", 0))
        length = _count(view.get("byteLength"))
        data = buffers[_index(view.get("buffer"), buffers)][start : start + length]
        if len(data) != length:
            raise _Refused("a buffer view past its buffer")
        views.append(data)
    if "accessors" not in tree:
        raise _Refused("buffer views but no accessors")  # trimesh raises
    return views


def _accessor(tree: dict, views: list[bytes], accessor: Any, materialize: bool) -> np.ndarray:
    """An accessor's array as trimesh reads it (its bytes checked to fit the view
    whether read or not, as trimesh reads every accessor)."""
    accessor = _dict(accessor)
    if "sparse" in accessor or "bufferView" not in accessor:
        raise _Refused("a sparse or bufferless accessor")
    count = _count(accessor.get("count"))
    dtype = np.dtype(_DTYPES[accessor.get("componentType")])
    shape = _SHAPES[accessor.get("type")]
    if count < 1:
        raise _Refused("an empty accessor")
    view_index = _index(accessor["bufferView"], views)
    data = views[view_index]
    start = _count(accessor.get("byteOffset", 0))
    per_row = int(np.prod(shape)) * dtype.itemsize
    view = _dict(tree["bufferViews"][view_index])
    if "byteStride" in view:
        stride = _count(view["byteStride"])
        length = (count - 1) * stride + per_row
        if stride < 1 or start + length > len(data) or length < 0:
            raise _Refused("an accessor past its view")
        if not materialize:
            return np.empty(0)
        rows = np.lib.stride_tricks.as_strided(
            np.frombuffer(data, dtype=np.uint8, offset=start, count=length),
            [count, per_row],
            [stride, 1],
        )
        return np.array(rows.view(dtype).reshape((count, *shape)))
    length = count * per_row
    if start + length > len(data):
        raise _Refused("an accessor past its view")
    if not materialize:
        return np.empty(0)
    return np.frombuffer(data, dtype=dtype, count=length // dtype.itemsize, offset=start).reshape(
        (count, *shape)
    )


# --- images and materials --------------------------------------------------------------
def _images(tree: dict, views: list[bytes], folder: Path) -> list[Any] | None:
    """Each image opened by Pillow (None where trimesh would skip it), or None without
    'images': trimesh then resolves no texture at all."""
    if "images" not in tree:
        return None
    from PIL import Image

    images: list[Any] = []
    for image in _list(tree, "images"):
        image = _dict(image)
        opened = None
        if image.get("mimeType", "") != "image/ktx2":
            if "bufferView" in image:
                blob: bytes | None = views[_index(image["bufferView"], views)]
            else:
                try:
                    blob = _uri_bytes(image.get("uri"), folder)
                except _Missing:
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
    flat = dict(_dict(material))
    if flat.get("extensions"):
        raise _Refused("material extensions")
    if "pbrMetallicRoughness" in flat:
        flat.update(_dict(flat.pop("pbrMetallicRoughness")))
    if not set(flat) <= _MATERIAL_KEYS:
        raise _Refused("material keys trimesh may not take")
    for key in _NUMBER_KEYS:
        if flat.get(key) is not None and not _is_number(flat[key]):
            raise _Refused("a material number that is not one")
    name, mode = flat.get("name"), flat.get("alphaMode")
    if name is not None and not isinstance(name, str):
        raise _Refused("a material name that is not text")
    if mode is not None and (not isinstance(mode, str) or mode.upper().strip() not in _ALPHA_MODES):
        raise _Refused("an odd alphaMode")
    if isinstance(flat.get("doubleSided"), (list, dict)) or not isinstance(
        flat.get("extras", {}), dict
    ):
        raise _Refused("odd doubleSided or extras")
    emissive = flat.get("emissiveFactor")
    if emissive is not None and (_numbers(emissive, (3,)) < 0).any():
        raise _Refused("an odd emissiveFactor")
    factor = flat.get("baseColorFactor")
    texture = None
    for key in _TEXTURE_KEYS:
        if key in flat:
            image = _texture_image(tree, flat[key], images)
            texture = image if key == "baseColorTexture" else texture
    return _Material(None if factor is None else _factor(_numbers(factor, (3, 4))), texture)


def _texture_image(tree: dict, info: Any, images: list[Any] | None) -> Any:
    """The image a texture info names (trimesh's lookup), or None if there are no images."""
    info = _dict(info)
    if info.get("texCoord", 0) != 0 or "index" not in info or images is None:
        if images is None or "index" not in info:
            raise _Refused("a texture trimesh may look up its own way")
        raise _Refused("a texCoord other than 0")
    textures = _list(tree, "textures")
    texture = _dict(textures[_index(info["index"], textures)])
    if texture.get("extensions") or "source" not in texture:
        raise _Refused("a texture extension, or no source")
    image = images[_index(texture["source"], images)]
    if image is None:
        raise _Refused("an image trimesh skips")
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
        raise _Refused("16-bit or signed colours")
    if colors.shape[1] == 3:
        colors = np.column_stack((colors, 255 * np.ones(len(colors))))
    return np.ascontiguousarray(colors.astype(np.uint8))


def _look(
    primitive: dict, attributes: dict, materials: list[_Material], read: Any, n: int
) -> Appearance:
    """The appearance orbitview's trimesh path gives the primitive (scene._read_visual)."""
    if "material" in primitive:
        material = materials[_index(primitive["material"], materials)]
        uv = None
        if "TEXCOORD_0" in attributes:
            uv = read(attributes["TEXCOORD_0"])
            if uv.dtype != np.float32 or uv.shape[1:] != (2,):
                raise _Refused("UVs that are not float32")
            uv = uv.copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # trimesh moves the origin to the lower left
        if "COLOR_0" in attributes:
            read(attributes["COLOR_0"])  # read, and kept apart by trimesh: not drawn
        if material.texture is None or uv is None or len(uv) != n:
            color = TRIMESH_DEFAULT_COLOR if material.factor is None else material.factor
            return Appearance(base_color=color)
        texture = np.asarray(material.texture.convert("RGBA"))
        if texture.ndim != 3 or 0 in texture.shape:
            raise _Refused("an empty texture")
        return Appearance(
            base_color=WHITE if material.factor is None else material.factor,
            uvs=np.nan_to_num(uv.astype(np.float64), nan=0.0, posinf=0.0, neginf=0.0),
            texture=np.ascontiguousarray(np.flipud(texture)),
        )
    if "COLOR_0" in attributes:
        colors = read(attributes["COLOR_0"])
        if colors.ndim != 2 or colors.shape[1] not in (3, 4):
            raise _Refused("colours that are not RGB or RGBA")
        if len(colors) == n:
            return Appearance(vertex_colors=_vertex_colors(colors))
    return Appearance()


# --- the scene: one mesh, one primitive, one node ------------------------------------------
def _the_primitive(tree: dict) -> dict:
    meshes = _list(tree, "meshes")
    if len(meshes) != 1:
        raise _Refused("not one mesh")
    mesh = _dict(meshes[0])
    name = mesh.get("name", "GLTF")
    if not isinstance(name, str) or mesh.get("extensions"):
        raise _Refused("an odd mesh")
    primitives = mesh.get("primitives")
    if not isinstance(primitives, list) or len(primitives) != 1:
        raise _Refused("not one primitive")
    primitive = _dict(primitives[0])
    if primitive.get("mode", 4) != 4 or isinstance(primitive.get("mode"), bool):
        raise _Refused("not triangles")
    if primitive.get("extensions"):
        raise _Refused("primitive extensions")
    return primitive


def _world_matrix(tree: dict) -> np.ndarray:
    """The one mesh node's world transform, as trimesh's scene graph computes it."""
    nodes = [_dict(node) for node in _list(tree, "nodes")]
    names = {"world"}
    for i, node in enumerate(nodes):
        name = node.get("name", str(i))
        if not isinstance(name, str):
            raise _Refused("a node name that is not text")
        names.add(name)
    scenes = _list(tree, "scenes")
    scene = _dict(scenes[_index(tree.get("scene", 0), scenes)])
    if len(scenes) > 1 and "scene" not in tree:
        raise _Refused("several scenes and no default")
    roots = scene.get("nodes", [])
    if not isinstance(roots, list):
        raise _Refused("odd scene nodes")
    paths: list[list[int]] = []
    queue = [[_index(root, nodes)] for root in roots]
    local: dict[int, np.ndarray] = {}
    while queue:
        path = queue.pop()
        node = nodes[path[-1]]
        if path[-1] in local:
            raise _Refused("a node with two parents, or a cycle")
        local[path[-1]] = _local_matrix(node)  # trimesh builds each one: a bad one fails
        children = node.get("children", [])
        if not isinstance(children, list):
            raise _Refused("odd children")
        queue.extend([*path, _index(child, nodes)] for child in children)
        if "camera" in node:
            _check_camera(tree, node, names)
        if "mesh" in node:
            _index(node["mesh"], _list(tree, "meshes"))
            paths.append(path)
    if len(paths) != 1:
        raise _Refused("not one instance")
    matrices = [local[i] for i in paths[0]]
    if len(matrices) == 1:
        matrix = matrices[0]
    else:
        matrices = [m for m in matrices if np.abs(m - np.eye(4)).max() > 1e-8]
        if not matrices:
            matrix = np.eye(4)
        elif len(matrices) == 1:
            matrix = matrices[0]
        else:
            matrix = np.linalg.multi_dot(matrices)
    matrix = _fix_rigid(matrix)
    if not np.isfinite(matrix).all():
        raise _Refused("a non-finite transform")
    return matrix


def _check_camera(tree: dict, node: dict, names: set[str]) -> None:
    """A camera node trimesh may take out of the graph: harmless where it is a leaf and
    its camera builds without a warning or a name that would move a node."""
    if "mesh" in node or node.get("children"):
        raise _Refused("a camera node with a mesh or children")
    cameras = _list(tree, "cameras")
    camera = _dict(cameras[_index(node["camera"], cameras)])
    if "perspective" not in camera:
        return
    name = camera.get("name")
    if name is not None and (not isinstance(name, str) or name in names):
        raise _Refused("a camera name that may be a node's")
    suffixed = _SUFFIXED.fullmatch(name or "")
    if suffixed and suffixed.group(1) in names:
        raise _Refused("a camera name that may be a node's")
    lens = _dict(camera["perspective"])
    for key, high in (("znear", 1e30), ("aspectRatio", 100.0), ("yfov", np.pi)):
        value = lens.get(key, 1.0)
        if not _is_number(value) or not 0 < value < high:
            raise _Refused("an odd camera")
    if lens.get("aspectRatio", 1.0) * lens.get("yfov", 1.0) >= np.pi:
        raise _Refused("an odd camera")


def _local_matrix(node: dict) -> np.ndarray:
    """matrix * T * R * S, multiplied in trimesh's order."""
    matrix = np.eye(4)
    if "matrix" in node:
        matrix = _numbers(node["matrix"], (16,)).reshape((4, 4)).T
    if "translation" in node:
        translation = np.eye(4)
        translation[:3, 3] = _numbers(node["translation"], (3,))
        matrix = np.dot(matrix, translation)
    if "rotation" in node:
        matrix = np.dot(matrix, _quaternion_matrix(_numbers(node["rotation"], (4,))[[3, 0, 1, 2]]))
    if "scale" in node:
        matrix = np.dot(matrix, np.diag(np.concatenate((_numbers(node["scale"], (3,)), [1.0]))))
    return matrix


def _quaternion_matrix(quaternion: np.ndarray) -> np.ndarray:
    """trimesh.transformations.quaternion_matrix of one (w, x, y, z) quaternion."""
    q = np.array(quaternion, dtype=np.float64).reshape((-1, 4))
    n = np.dot(q * q, np.ones(4))
    if n[0] < np.finfo(float).eps * 4.0:
        return np.eye(4)
    q *= np.sqrt(2.0 / n[:, None])
    q = (q[:, None, :] * q[:, :, None])[0]
    return np.array(
        [
            [1.0 - q[2, 2] - q[3, 3], q[1, 2] - q[3, 0], q[1, 3] + q[2, 0], 0.0],
            [q[1, 2] + q[3, 0], 1.0 - q[1, 1] - q[3, 3], q[2, 3] - q[1, 0], 0.0],
            [q[1, 3] - q[2, 0], q[2, 3] + q[1, 0], 1.0 - q[1, 1] - q[2, 2], 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _fix_rigid(matrix: np.ndarray, max_deviance: float = 1e-5) -> np.ndarray:
    """trimesh.transformations.fix_rigid, which the scene graph applies to each lookup."""
    check = np.abs(np.dot(matrix[:3, :3], matrix[:3, :3].T) - np.eye(3)).max()
    if check > 1e-13 and check < max_deviance:
        u, _, v = np.linalg.svd(matrix[:3, :3])
        repaired = np.eye(4)
        repaired[:3, :3] = np.dot(u, v)
        repaired[:3, 3] = matrix[:3, 3]
        if not np.allclose(repaired, matrix, atol=max_deviance):
            raise _Refused("trimesh's repair asserts")
        return repaired
    return matrix


def _transformed(vertices: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """float64 world positions, as orbitview's scene.py transforms trimesh's vertices."""
    points = vertices.astype(np.float64)
    if np.allclose(matrix, np.eye(4)):
        return points
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def _mirrors(matrix: np.ndarray) -> bool:
    return bool(np.linalg.det(matrix[:3, :3]) < 0)


# --- checked JSON values ------------------------------------------------------------------
def _dict(value: Any) -> dict:
    if not isinstance(value, dict):
        raise _Refused("an object expected")
    return value


def _list(tree: dict, key: str) -> list:
    value = tree.get(key, [])
    if not isinstance(value, list):
        raise _Refused(f"{key} is not a list")
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _count(value: Any) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise _Refused("a count that is not a whole number")
    return value


def _index(value: Any, items: list) -> int:
    if _count(value) >= len(items):
        raise _Refused("an index past its list")
    return value


def _numbers(value: Any, lengths: tuple[int, ...]) -> np.ndarray:
    if not isinstance(value, list) or len(value) not in lengths:
        raise _Refused("not a list of numbers of the right length")
    if not all(_is_number(v) for v in value):
        raise _Refused("not numbers")
    return np.array(value, dtype=np.float64)
