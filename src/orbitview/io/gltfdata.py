"""The numbers of a checked glTF as trimesh reads them, for the fast reader (`gltffast`):
the buffers' bytes and their views, the accessors' arrays, and the one mesh node's world
transform, multiplied as trimesh's scene graph multiplies it (near-identity matrices
dropped, nearly rigid ones repaired). The JSON's shapes were checked before
(`gltfjson.check_tree`), so this module reads the tree with plain dict and list access;
what it finds in the data that the fast reader does not match trimesh on is `Refused`.
"""

from __future__ import annotations

import base64
import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.io.gltfcheck import GLB_BIN, GltfFile
from orbitview.io.gltfjson import DTYPES, SHAPES, Refused


class Missing(Refused):
    """A file a uri names is not there (trimesh goes on without an image)."""


# --- buffers and their views ------------------------------------------------------------
def buffer_views(document: GltfFile, folder: Path) -> list[bytes]:
    """Each buffer view's bytes, its buffers found as trimesh's `load_glb` finds them (each
    buffer without a uri takes the next chunk, chunks read to the file's end) or as its
    `load_gltf` does (each buffer's uri)."""
    tree = document.tree
    buffers = []
    if document.facts.ext == "glb":
        data = document.facts.path.read_bytes()
        infos = list(tree.get("buffers", []))
        length = struct.unpack_from("<I", data, 8)[0]
        start = offset = document.json_end
        while offset - start < length:
            if infos:
                info = infos.pop(0)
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
    else:
        buffers = [uri_bytes(buffer["uri"], folder) for buffer in tree.get("buffers", [])]
    views = []
    for view in tree["bufferViews"]:
        start, length = view.get("byteOffset", 0), view["byteLength"]
        views.append(buffers[view["buffer"]][start : start + length])
        if len(views[-1]) != length:
            raise Refused("a buffer view past its buffer")  # trimesh asserts
    return views


def uri_bytes(uri: str, folder: Path) -> bytes:
    """A buffer's or image's bytes as trimesh's `_uri_to_bytes` gets them: base64 after
    'base64,', else the file beside the model that orbitview's resolver would read."""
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


def arrays(tree: dict, views: list[bytes], indices: list[Any]) -> list[np.ndarray | None]:
    """The arrays of the accessors at `indices` (None where an index is None), as trimesh
    reads them."""
    found: list[np.ndarray | None] = []
    for index in indices:
        if index is None:
            found.append(None)
            continue
        accessor = tree["accessors"][index]
        count, dtype = accessor["count"], np.dtype(DTYPES[accessor["componentType"]])
        shape = SHAPES[accessor["type"]]
        data, start = views[accessor["bufferView"]], accessor.get("byteOffset", 0)
        per_row = int(np.prod(shape)) * dtype.itemsize
        stride = tree["bufferViews"][accessor["bufferView"]].get("byteStride")
        if stride is None:
            rows = np.frombuffer(data, dtype, count * per_row // dtype.itemsize, start)
            found.append(rows.reshape((count, *shape)))
            continue
        length = (count - 1) * stride + per_row
        rows = np.lib.stride_tricks.as_strided(
            np.frombuffer(data, dtype=np.uint8, offset=start, count=length),
            [count, per_row],
            [stride, 1],
        )
        found.append(np.array(rows.view(dtype).reshape((count, *shape))))
    return found


def outside_declared(accessor: dict, positions: np.ndarray) -> np.ndarray | None:
    """Which rows of a POSITION accessor lie outside the min/max it declares (by more than
    float rounding): garbage a broken writer left (2e9 from a bad buffer view), which would
    otherwise be framed and shrink the real triangles to nothing. None without a usable
    min/max, or when every row is inside."""
    bounds = [accessor.get("min"), accessor.get("max")]
    if not all(isinstance(b, list) and len(b) == 3 for b in bounds):
        return None
    try:
        lo, hi = (np.array(b, dtype=np.float64) for b in bounds)
    except (TypeError, ValueError):
        return None
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()) or (lo > hi).any():
        return None
    slack = 0.01 * float((hi - lo).max()) + 1e-5 * float(np.abs([lo, hi]).max())
    with np.errstate(invalid="ignore"):
        inside = ((positions >= lo - slack) & (positions <= hi + slack)).all(axis=1)
    return None if inside.all() else ~inside


# --- the one mesh node's world transform --------------------------------------------------
def placed(tree: dict, mesh_path: list[int], vertices: np.ndarray) -> tuple[np.ndarray, bool]:
    """(float64 world positions, whether the transform mirrors) of the mesh drawn by the
    last node of `mesh_path`, as trimesh's scene graph and orbitview's scene.py place it."""
    matrices = [_local_matrix(tree["nodes"][i]) for i in mesh_path]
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
    points = vertices.astype(np.float64)
    if not np.allclose(matrix, np.eye(4)):
        points = points @ matrix[:3, :3].T + matrix[:3, 3]
    return points, bool(np.linalg.det(matrix[:3, :3]) < 0)


def _local_matrix(node: dict) -> np.ndarray:
    """matrix * T * R * S, multiplied in trimesh's order."""
    matrix = np.eye(4)
    if "matrix" in node:
        matrix = np.array(node["matrix"], dtype=np.float64).reshape((4, 4)).T
    if "translation" in node:
        translation = np.eye(4)
        translation[:3, 3] = node["translation"]
        matrix = np.dot(matrix, translation)
    if "rotation" in node:
        rotation = np.array(node["rotation"], dtype=np.float64)[[3, 0, 1, 2]]
        matrix = np.dot(matrix, _quaternion_matrix(rotation))
    if "scale" in node:
        matrix = np.dot(matrix, np.diag([*np.array(node["scale"], dtype=np.float64), 1.0]))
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
