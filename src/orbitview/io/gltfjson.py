"""Whether the fast reader (`gltffast`, `gltfdata`) may read a glTF, decided from its JSON
in one pass once the header check (`gltfcheck`) has found nothing that cannot be right:
`verdict` checks everything that reader reads, each value's type, each index against its
list, each count a whole number, and says why the reader must leave the file to trimesh
(`Verdict.refused`), or gives it what it needs to read the tree with plain dict and list
access (the mesh node's path, the materials). Sizes are Python integers: a count of
10**100 is too big, never an overflow.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

#: An accessor's componentType -> its numpy dtype (the last digit: bytes), as trimesh's.
DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
#: An accessor's type -> the shape of one of its items.
SHAPES = {"SCALAR": (1,), "VEC2": (2,), "VEC3": (3,), "VEC4": (4,)}
SHAPES.update({"MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)})
#: The texture slots of a material, the base colour's first.
TEXTURE_KEYS = (
    "baseColorTexture",
    "metallicRoughnessTexture",
    "normalTexture",
    "occlusionTexture",
    "emissiveTexture",
)
_NUMBER_KEYS = ("metallicFactor", "roughnessFactor", "alphaCutoff")
_MATERIAL_KEYS = frozenset(
    {*TEXTURE_KEYS, *_NUMBER_KEYS, "name", "baseColorFactor", "emissiveFactor"}
    | {"alphaMode", "doubleSided", "extras", "extensions"}
)
_ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")
_SUFFIXED = re.compile(r"(.*)_\d+")
_FLOAT, _UNSIGNED, _UINT8 = 5126, (5121, 5123, 5125), 5121


class Refused(Exception):
    """The file is outside what the fast reader matches trimesh on."""


@dataclass
class Verdict:
    """What the pass found beyond the errors: why the fast reader leaves the file to
    trimesh (None: it reads it), and for that reader the nodes from a scene root to the
    one mesh node, and each material with its pbrMetallicRoughness folded in."""

    refused: str | None
    mesh_path: list[int] = field(default_factory=list)
    materials: list[dict] = field(default_factory=list)


def _dict(value: Any) -> dict:
    if not isinstance(value, dict):
        raise Refused("an object expected")
    return value


def _list(tree: dict, key: str) -> list:
    value = tree.get(key, [])
    if not isinstance(value, list):
        raise Refused(f"{key} is not a list")
    return value


def _index(value: Any, items: list) -> int:
    if type(value) is not int or not 0 <= value < len(items):  # not true or false
        raise Refused("an index past its list, or not a whole number")
    return value


def _is_number(value: Any) -> bool:
    """A number numpy takes as a float64 (not true or false, not an integer past 1e308)."""
    return isinstance(value, float) or (type(value) is int and abs(value) < 2**1023)


def _numbers(value: Any, lengths: tuple[int, ...]) -> list:
    if not isinstance(value, list) or len(value) not in lengths:
        raise Refused("not a list of numbers of the right length")
    if not all(_is_number(v) for v in value):
        raise Refused("not numbers")
    return value


def verdict(tree: dict, ext: str) -> Verdict:
    """Whether the fast reader may read a glTF whose JSON passed the header check, and
    what it needs to: every value it reads checked for its type, every index for its list."""
    try:
        return _fast(tree, ext)
    except Exception as refusal:  # Refused, or a shape no check foresaw: trimesh judges it
        return Verdict(str(refusal) or type(refusal).__name__)


def _fast(tree: dict, ext: str) -> Verdict:
    """The checks of everything the fast reader reads, in its order; a `Refused` says why
    it may not."""
    _check_version(tree)
    for buffer in tree.get("buffers") or []:
        if ("uri" in buffer or ext == "gltf") and not isinstance(buffer.get("uri"), str):
            raise Refused("a buffer's uri that is not text")
    views, accessors = _list(tree, "bufferViews"), _list(tree, "accessors")
    if "bufferViews" not in tree:
        raise Refused("no buffer views")
    for accessor in accessors:
        if "sparse" in accessor or "bufferView" not in accessor:
            raise Refused("a sparse or bufferless accessor")
        if accessor["count"] < 1:
            raise Refused("an empty accessor")
    images = _images(tree, views)
    materials = [_material(tree, material, images) for material in _list(tree, "materials")]
    _check_primitive(tree, accessors, materials)
    return Verdict(None, _mesh_path(tree), materials)


def _check_version(tree: dict) -> None:
    """glTF 2 (as trimesh reads the version), with no extension it must understand."""
    version = _dict(tree.get("asset", {})).get("version", "2.0")
    if isinstance(version, bool) or not isinstance(version, (str, int, float)):
        raise Refused("odd version")
    major = int(version.split(".", 1)[0]) if isinstance(version, str) else int(float(version))
    if major < 2:
        raise Refused("glTF 1")
    if tree.get("extensionsRequired"):
        raise Refused("required extensions")
    used = tree.get("extensionsUsed") or []
    if not isinstance(used, list) or {"KHR_draco_mesh_compression", "EXT_meshopt_compression"} & {
        str(name) for name in used
    }:
        raise Refused("compressed meshes")


def _images(tree: dict, views: list) -> list | None:
    """The images (None without 'images': trimesh then resolves no texture at all)."""
    if "images" not in tree:
        return None
    images = _list(tree, "images")
    for image in images:
        image = _dict(image)
        if image.get("mimeType", "") == "image/ktx2":
            continue
        if "bufferView" in image:
            _index(image["bufferView"], views)
        elif not isinstance(image.get("uri"), str):
            raise Refused("an image's uri that is not text")
    return images


def _material(tree: dict, material: Any, images: list | None) -> dict:
    """A material with its pbrMetallicRoughness folded in, once checked to build trimesh's
    `PBRMaterial` without an error (else trimesh fails the whole file)."""
    flat = dict(_dict(material))
    if flat.get("extensions"):
        raise Refused("material extensions")
    if "pbrMetallicRoughness" in flat:
        flat.update(_dict(flat.pop("pbrMetallicRoughness")))
    if not set(flat) <= _MATERIAL_KEYS:
        raise Refused("material keys trimesh may not take")
    for key in _NUMBER_KEYS:
        if flat.get(key) is not None and not _is_number(flat[key]):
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
    if emissive is not None and min(_numbers(emissive, (3,))) < 0:
        raise Refused("an odd emissiveFactor")
    if flat.get("baseColorFactor") is not None:
        _numbers(flat["baseColorFactor"], (3, 4))
    for key in TEXTURE_KEYS:
        if key in flat:
            _check_texture(tree, flat[key], images)
    return flat


def _check_texture(tree: dict, info: Any, images: list | None) -> None:
    """A texture info that names an image by trimesh's lookup."""
    info = _dict(info)
    if info.get("texCoord", 0) != 0 or "index" not in info or images is None:
        if images is None or "index" not in info:
            raise Refused("a texture trimesh may look up its own way")
        raise Refused("a texCoord other than 0")
    textures = _list(tree, "textures")
    texture = _dict(textures[_index(info["index"], textures)])
    if texture.get("extensions") or "source" not in texture:
        raise Refused("a texture extension, or no source")
    _index(texture["source"], images)


def _accessor(accessors: list, index: Any, kinds: tuple[int, ...], shapes: tuple[str, ...]) -> dict:
    """The accessor at `index`, of one of `kinds` (componentType) and `shapes` (type)."""
    accessor = accessors[_index(index, accessors)]
    if accessor["componentType"] not in kinds or accessor["type"] not in shapes:
        raise Refused("an accessor of a kind this reader does not draw")
    return accessor


def _check_primitive(tree: dict, accessors: list, materials: list) -> None:
    """The one primitive of the one mesh: triangles, float32 xyz positions, unsigned
    indices, and what its look reads (float32 UVs, RGB or RGBA colours)."""
    meshes = _list(tree, "meshes")
    if len(meshes) != 1:
        raise Refused("not one mesh")
    mesh = _dict(meshes[0])
    if not isinstance(mesh.get("name", "GLTF"), str) or mesh.get("extensions"):
        raise Refused("an odd mesh")
    primitives = mesh.get("primitives")
    if not isinstance(primitives, list) or len(primitives) != 1:
        raise Refused("not one primitive")
    primitive = _dict(primitives[0])
    if primitive.get("mode", 4) != 4 or isinstance(primitive.get("mode"), bool):
        raise Refused("not triangles")
    if primitive.get("extensions"):
        raise Refused("primitive extensions")
    attributes = _dict(primitive.get("attributes"))
    for index in attributes.values():
        _index(index, accessors)
    count = _accessor(accessors, attributes.get("POSITION"), (_FLOAT,), ("VEC3",))["count"]
    if "indices" in primitive:
        corners = _accessor(accessors, primitive["indices"], _UNSIGNED, ("SCALAR",))["count"]
    else:
        corners = count
    if corners % 3:
        raise Refused("corners that are not whole triangles")
    if "material" in primitive:
        _index(primitive["material"], materials)
        if "TEXCOORD_0" in attributes:
            _accessor(accessors, attributes["TEXCOORD_0"], (_FLOAT,), ("VEC2",))
    elif "COLOR_0" in attributes:
        colors = _accessor(accessors, attributes["COLOR_0"], tuple(DTYPES), ("VEC3", "VEC4"))
        if colors["count"] == count and colors["componentType"] not in (_FLOAT, _UINT8):
            raise Refused("16-bit or signed colours")


def _mesh_path(tree: dict) -> list[int]:
    """The nodes from a root of the scene to the one node that draws the mesh, each node
    of the scene checked to build in trimesh's scene graph."""
    nodes = [_dict(node) for node in _list(tree, "nodes")]
    names = {"world"}
    for i, node in enumerate(nodes):
        name = node.get("name", str(i))
        if not isinstance(name, str):
            raise Refused("a node name that is not text")
        names.add(name)
    scenes = _list(tree, "scenes")
    scene = _dict(scenes[_index(tree.get("scene", 0), scenes)])
    if len(scenes) > 1 and "scene" not in tree:
        raise Refused("several scenes and no default")
    roots = scene.get("nodes", [])
    if not isinstance(roots, list):
        raise Refused("odd scene nodes")
    paths: list[list[int]] = []
    queue = [[_index(root, nodes)] for root in roots]
    seen: set[int] = set()
    while queue:
        path = queue.pop()
        node = nodes[path[-1]]
        if path[-1] in seen:
            raise Refused("a node with two parents, or a cycle")
        seen.add(path[-1])
        for key, length in (("matrix", 16), ("translation", 3), ("rotation", 4), ("scale", 3)):
            if key in node:  # trimesh builds each node's matrix: a bad one fails
                _numbers(node[key], (length,))
        children = node.get("children", [])
        if not isinstance(children, list):
            raise Refused("odd children")
        queue.extend([*path, _index(child, nodes)] for child in children)
        if "camera" in node:
            _check_camera(tree, node, names)
        if "mesh" in node:
            _index(node["mesh"], _list(tree, "meshes"))
            paths.append(path)
    if len(paths) != 1:
        raise Refused("not one instance")
    return paths[0]


def _check_camera(tree: dict, node: dict, names: set[str]) -> None:
    """A camera node trimesh may take out of the graph: harmless where it is a leaf and
    its camera builds without a warning or a name that would move a node."""
    if "mesh" in node or node.get("children"):
        raise Refused("a camera node with a mesh or children")
    cameras = _list(tree, "cameras")
    camera = _dict(cameras[_index(node["camera"], cameras)])
    if "perspective" not in camera:
        return
    name = camera.get("name")
    if name is not None and (not isinstance(name, str) or name in names):
        raise Refused("a camera name that may be a node's")
    suffixed = _SUFFIXED.fullmatch(name or "")
    if suffixed and suffixed.group(1) in names:
        raise Refused("a camera name that may be a node's")
    lens = _dict(camera["perspective"])
    for key, high in (("znear", 1e30), ("aspectRatio", 100.0), ("yfov", math.pi)):
        value = lens.get(key, 1.0)
        if not _is_number(value) or not 0 < value < high:
            raise Refused("an odd camera")
    if lens.get("aspectRatio", 1.0) * lens.get("yfov", 1.0) >= math.pi:
        raise Refused("an odd camera")
