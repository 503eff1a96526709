"""The glTF JSON as trimesh reads it, for the fast reader (`gltffast`): the GLB container
and the buffers, the accessors' arrays, and the scene (one mesh of one triangle
primitive, drawn by one node, whose world transform is multiplied as trimesh's scene graph
multiplies it: near-identity matrices dropped, nearly rigid ones repaired). Every value is
checked as it is read; what the fast reader does not match trimesh on is `Refused`.
"""

from __future__ import annotations

import base64
import json
import os
import re
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.io.gltfcheck import GLB_BIN, GLB_JSON, GLB_MAGIC

_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_SHAPES = {"SCALAR": (1,), "VEC2": (2,), "VEC3": (3,), "VEC4": (4,)}
_SHAPES.update({"MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)})
_SUFFIXED = re.compile(r"(.*)_\d+")


class Refused(Exception):
    """The file is outside what the fast reader matches trimesh on."""


class Missing(Refused):
    """A file a uri names is not there (trimesh goes on without an image)."""


# --- the containers ---------------------------------------------------------------------
def read_glb(data: bytes, folder: Path) -> tuple[dict, list[bytes]]:
    """The JSON and the buffers of a GLB, found as trimesh's `load_glb` finds them: each
    buffer without a uri takes the next chunk, and chunks are read to the file's end."""
    if len(data) < 20:
        raise Refused("too short")
    version, length, json_length, json_type = struct.unpack_from("<4I", data, 4)
    if data[:4] != GLB_MAGIC or version != 2 or json_type != GLB_JSON:
        raise Refused("not a GLB 2 with its JSON first")
    if len(data) < 20 + json_length:
        raise Refused("JSON chunk cut short")
    tree = parse_json(data[20 : 20 + json_length])
    infos = list(as_list(tree, "buffers"))
    buffers = []
    start = offset = 20 + json_length
    while offset - start < length:
        if infos:
            info = as_dict(infos.pop(0))
            if "uri" in info:
                buffers.append(uri_bytes(info["uri"], folder))
                continue
        if offset + 8 > len(data):
            break
        chunk_length, chunk_type = struct.unpack_from("<2I", data, offset)
        offset += 8
        if offset + chunk_length > len(data):
            raise Refused("a chunk cut short")  # trimesh raises
        if chunk_type == GLB_BIN:
            buffers.append(data[offset : offset + chunk_length])
        offset += chunk_length
    return tree, buffers


def parse_json(data: bytes) -> dict:
    tree = json.loads(data.decode("utf-8"))
    if not isinstance(tree, dict):
        raise Refused("JSON that is not an object")
    return tree


def check_tree(tree: dict) -> None:
    """glTF 2 (as trimesh reads the version), with no extension it must understand."""
    asset = as_dict(tree.get("asset", {}))
    version = asset.get("version", "2.0")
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


def uri_bytes(uri: Any, folder: Path) -> bytes:
    """A buffer's or image's bytes as trimesh's `_uri_to_bytes` gets them: base64 after
    'base64,', else the file beside the model that orbitview's resolver would read."""
    if not isinstance(uri, str):
        raise Refused("a uri that is not text")
    index = uri.find("base64,")
    if index >= 0:
        return base64.b64decode(uri[index + 7 :])
    found = None
    for candidate in (uri.strip(), uri.strip().lstrip("/"), os.path.split(uri)[-1]):
        where = (folder / candidate.strip()).resolve()
        if not where.is_relative_to(folder):
            continue
        if where.exists() and not where.is_file():
            raise Refused("not a regular file")  # orbitview's resolver refuses it
        if found is None and where.exists():
            found = where
    if found is None:
        raise Missing("a missing file")
    return found.read_bytes()


def as_dict(value: Any) -> dict:
    if not isinstance(value, dict):
        raise Refused("an object expected")
    return value


def as_list(tree: dict, key: str) -> list:
    value = tree.get(key, [])
    if not isinstance(value, list):
        raise Refused(f"{key} is not a list")
    return value


def is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def as_count(value: Any) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise Refused("a count that is not a whole number")
    return value


def as_index(value: Any, items: list) -> int:
    if as_count(value) >= len(items):
        raise Refused("an index past its list")
    return value


def as_numbers(value: Any, lengths: tuple[int, ...]) -> np.ndarray:
    if not isinstance(value, list) or len(value) not in lengths:
        raise Refused("not a list of numbers of the right length")
    if not all(is_number(v) for v in value):
        raise Refused("not numbers")
    return np.array(value, dtype=np.float64)


# --- buffer views and accessors -------------------------------------------------------
def buffer_views(tree: dict, buffers: list[bytes]) -> list[bytes]:
    """Each buffer view's bytes; trimesh asserts that each has its full length."""
    if "bufferViews" not in tree:
        raise Refused("no buffer views")
    views = []
    for view in as_list(tree, "bufferViews"):
        view = as_dict(view)
        start = as_count(view.get("byteOffset", 0))
        length = as_count(view.get("byteLength"))
        data = buffers[as_index(view.get("buffer"), buffers)][start : start + length]
        if len(data) != length:
            raise Refused("a buffer view past its buffer")
        views.append(data)
    if "accessors" not in tree:
        raise Refused("buffer views but no accessors")  # trimesh raises
    return views


def accessor_reader(tree: dict, views: list[bytes]) -> Callable[[Any], np.ndarray]:
    """The function that reads an accessor's array by its index, once every accessor is
    checked to fit its view (trimesh reads them all)."""
    accessors = as_list(tree, "accessors")
    for accessor in accessors:
        _accessor(tree, views, accessor, materialize=False)

    def read(index: Any) -> np.ndarray:
        return _accessor(tree, views, accessors[as_index(index, accessors)], materialize=True)

    return read


def _accessor(tree: dict, views: list[bytes], accessor: Any, materialize: bool) -> np.ndarray:
    """An accessor's array as trimesh reads it (its bytes checked to fit the view
    whether read or not, as trimesh reads every accessor)."""
    accessor = as_dict(accessor)
    if "sparse" in accessor or "bufferView" not in accessor:
        raise Refused("a sparse or bufferless accessor")
    count = as_count(accessor.get("count"))
    dtype = np.dtype(_DTYPES[accessor.get("componentType")])
    shape = _SHAPES[accessor.get("type")]
    if count < 1:
        raise Refused("an empty accessor")
    view_index = as_index(accessor["bufferView"], views)
    data = views[view_index]
    start = as_count(accessor.get("byteOffset", 0))
    per_row = int(np.prod(shape)) * dtype.itemsize
    view = as_dict(tree["bufferViews"][view_index])
    if "byteStride" in view:
        stride = as_count(view["byteStride"])
        length = (count - 1) * stride + per_row
        if stride < 1 or start + length > len(data) or length < 0:
            raise Refused("an accessor past its view")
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
        raise Refused("an accessor past its view")
    if not materialize:
        return np.empty(0)
    return np.frombuffer(data, dtype=dtype, count=length // dtype.itemsize, offset=start).reshape(
        (count, *shape)
    )


# --- the scene: one mesh, one primitive, one node --------------------------------------
def the_primitive(tree: dict) -> tuple[dict, dict]:
    """The one primitive of the one mesh, and its attributes (accessor indices, checked)."""
    meshes = as_list(tree, "meshes")
    if len(meshes) != 1:
        raise Refused("not one mesh")
    mesh = as_dict(meshes[0])
    name = mesh.get("name", "GLTF")
    if not isinstance(name, str) or mesh.get("extensions"):
        raise Refused("an odd mesh")
    primitives = mesh.get("primitives")
    if not isinstance(primitives, list) or len(primitives) != 1:
        raise Refused("not one primitive")
    primitive = as_dict(primitives[0])
    if primitive.get("mode", 4) != 4 or isinstance(primitive.get("mode"), bool):
        raise Refused("not triangles")
    if primitive.get("extensions"):
        raise Refused("primitive extensions")
    attributes = as_dict(primitive.get("attributes"))
    for index in attributes.values():
        as_index(index, as_list(tree, "accessors"))
    return primitive, attributes


def world_matrix(tree: dict) -> np.ndarray:
    """The one mesh node's world transform, as trimesh's scene graph computes it."""
    nodes = [as_dict(node) for node in as_list(tree, "nodes")]
    names = {"world"}
    for i, node in enumerate(nodes):
        name = node.get("name", str(i))
        if not isinstance(name, str):
            raise Refused("a node name that is not text")
        names.add(name)
    scenes = as_list(tree, "scenes")
    scene = as_dict(scenes[as_index(tree.get("scene", 0), scenes)])
    if len(scenes) > 1 and "scene" not in tree:
        raise Refused("several scenes and no default")
    roots = scene.get("nodes", [])
    if not isinstance(roots, list):
        raise Refused("odd scene nodes")
    paths: list[list[int]] = []
    queue = [[as_index(root, nodes)] for root in roots]
    local: dict[int, np.ndarray] = {}
    while queue:
        path = queue.pop()
        node = nodes[path[-1]]
        if path[-1] in local:
            raise Refused("a node with two parents, or a cycle")
        local[path[-1]] = _local_matrix(node)  # trimesh builds each one: a bad one fails
        children = node.get("children", [])
        if not isinstance(children, list):
            raise Refused("odd children")
        queue.extend([*path, as_index(child, nodes)] for child in children)
        if "camera" in node:
            _check_camera(tree, node, names)
        if "mesh" in node:
            as_index(node["mesh"], as_list(tree, "meshes"))
            paths.append(path)
    if len(paths) != 1:
        raise Refused("not one instance")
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
        raise Refused("a non-finite transform")
    return matrix


def _check_camera(tree: dict, node: dict, names: set[str]) -> None:
    """A camera node trimesh may take out of the graph: harmless where it is a leaf and
    its camera builds without a warning or a name that would move a node."""
    if "mesh" in node or node.get("children"):
        raise Refused("a camera node with a mesh or children")
    cameras = as_list(tree, "cameras")
    camera = as_dict(cameras[as_index(node["camera"], cameras)])
    if "perspective" not in camera:
        return
    name = camera.get("name")
    if name is not None and (not isinstance(name, str) or name in names):
        raise Refused("a camera name that may be a node's")
    suffixed = _SUFFIXED.fullmatch(name or "")
    if suffixed and suffixed.group(1) in names:
        raise Refused("a camera name that may be a node's")
    lens = as_dict(camera["perspective"])
    for key, high in (("znear", 1e30), ("aspectRatio", 100.0), ("yfov", np.pi)):
        value = lens.get(key, 1.0)
        if not is_number(value) or not 0 < value < high:
            raise Refused("an odd camera")
    if lens.get("aspectRatio", 1.0) * lens.get("yfov", 1.0) >= np.pi:
        raise Refused("an odd camera")


def _local_matrix(node: dict) -> np.ndarray:
    """matrix * T * R * S, multiplied in trimesh's order."""
    matrix = np.eye(4)
    if "matrix" in node:
        matrix = as_numbers(node["matrix"], (16,)).reshape((4, 4)).T
    if "translation" in node:
        translation = np.eye(4)
        translation[:3, 3] = as_numbers(node["translation"], (3,))
        matrix = np.dot(matrix, translation)
    if "rotation" in node:
        matrix = np.dot(
            matrix, _quaternion_matrix(as_numbers(node["rotation"], (4,))[[3, 0, 1, 2]])
        )
    if "scale" in node:
        matrix = np.dot(matrix, np.diag(np.concatenate((as_numbers(node["scale"], (3,)), [1.0]))))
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
            raise Refused("trimesh's repair asserts")
        return repaired
    return matrix


def transformed(vertices: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """float64 world positions, as orbitview's scene.py transforms trimesh's vertices."""
    points = vertices.astype(np.float64)
    if np.allclose(matrix, np.eye(4)):
        return points
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def mirrors(matrix: np.ndarray) -> bool:
    return bool(np.linalg.det(matrix[:3, :3]) < 0)
