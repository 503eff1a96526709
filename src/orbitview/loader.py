"""Mesh files and trimesh objects -> GPU-ready numpy arrays. No GL here.

Everything trimesh reads becomes a `Model`: a list of `Primitive`s (triangles, points
or lines) in one scene-local frame. Each scene-graph transform is applied in float64,
then the whole scene is centred on its bounding-box centre before the cast to float32,
so a part modelled 1e7 units from the origin renders as crisply as one at the origin.
`Model.offset` keeps what was subtracted.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from orbitview import objfast, stl
from orbitview.chunks import chunks
from orbitview.errors import LoadError
from orbitview.files import check_path, extension, first_line, read_file, supported_formats
from orbitview.headers import check_header
from orbitview.model import DEFAULT_COLOR, LINES, POINTS, TRIANGLES, WHITE, Model, Primitive
from orbitview.normals import DEFAULT_CREASE_DEG, CreaseNormals, crease_normals
from orbitview.weld import weld


def load(source: Any, crease_deg: float = DEFAULT_CREASE_DEG, name: str | None = None) -> Model:
    """A `Model` from a path, a trimesh object, or a (vertices, faces) pair."""
    if isinstance(source, (str, os.PathLike)):
        path = check_path(source)
        notes, repaired = check_header(path)
        simple = objfast.read_simple(path) if extension(path) == "obj" else None
        if extension(path) == "stl" and stl.is_binary(path, repaired):
            model = _from_binary_stl(path, repaired, crease_deg, name or path.name)
        elif simple is not None:
            model = _from_arrays(*simple, crease_deg, name or path.name, path)
        else:
            model = from_trimesh(read_file(path, repaired), crease_deg, name or path.name,
                                 path)
        model.warnings[:0] = notes
        return model
    if isinstance(source, tuple) and len(source) == 2:
        import trimesh

        vertices, faces = (np.asarray(a) for a in source)
        source = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    return from_trimesh(source, crease_deg, name or type(source).__name__)


def _from_arrays(vertices: np.ndarray, faces: np.ndarray, crease_deg: float, name: str,
                 path: Path) -> Model:
    """A model from plain vertex and face arrays read by a fast path (no trimesh)."""
    warnings: list[str] = []
    part = _triangle_part(vertices, faces, {"base_color": DEFAULT_COLOR}, False, warnings)
    del vertices, faces
    return _centred_model([part] if part else [], warnings, crease_deg, name, path, path)


def _from_binary_stl(path: Path, data: bytes | None, crease_deg: float, name: str) -> Model:
    """The fast path for the most common big file: numpy reads the triangles directly,
    without importing trimesh (half a second) or building its mesh object, and they are
    centred and welded in place: no second copy of a big mesh."""
    try:
        vertices = stl.read_binary(path, data).reshape(-1, 3)
        lo, hi = _column_bounds(vertices)
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):  # rare: drop bad faces
            faces = np.arange(len(vertices)).reshape(-1, 3)
            return _from_arrays(vertices, faces, crease_deg, name, path)
        # A float32 offset makes the float32 subtraction exact-rounded, as float64 would be.
        offset = _frame(lo.astype(np.float64), hi.astype(np.float64), path, path)
        offset = offset.astype(np.float32)
        vertices -= offset
        for axis in np.flatnonzero(offset == 0):
            vertices[:, axis] += np.float32(0.0)  # -0.0 -> +0.0, so equal positions weld
        surface = _surface(vertices, None, {"base_color": DEFAULT_COLOR}, crease_deg)
        bounds = np.array([lo - offset, hi - offset], dtype=np.float64)
        return Model([surface], bounds, offset.astype(np.float64), name, [])
    except MemoryError:
        raise LoadError("too large to load into memory", path,
                        "try a smaller or decimated copy") from None


def _column_bounds(vertices: np.ndarray, fold: int = 1024) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis minimum and maximum of (n, 3) rows (NaN if any is NaN; inf if empty).

    numpy reduces rows of 3 slowly, so `fold` rows are first laid side by side.
    """
    whole = len(vertices) - len(vertices) % fold
    parts = [vertices[:whole].reshape(-1, 3 * fold), vertices[whole:]]
    lo = np.min([p.min(axis=0, initial=np.inf).reshape(-1, 3).min(axis=0) for p in parts], 0)
    hi = np.max([p.max(axis=0, initial=-np.inf).reshape(-1, 3).max(axis=0) for p in parts], 0)
    return lo, hi


__all__ = ["DEFAULT_COLOR", "LINES", "POINTS", "TRIANGLES", "WHITE", "Model", "Primitive",
           "check_path", "from_trimesh", "load", "read_file", "supported_formats"]


# --- trimesh objects -> primitives ----------------------------------------------------

def _geometries(obj: Any) -> list[tuple[np.ndarray, Any]]:
    """(world transform, geometry) for every instance in a scene or a lone geometry."""
    import trimesh

    if isinstance(obj, trimesh.Scene):
        out = []
        for node in obj.graph.nodes_geometry:
            transform, geom_name = obj.graph[node]
            geom = obj.geometry.get(geom_name)
            if geom is not None:
                out.append((np.asarray(transform, dtype=np.float64), geom))
        return out
    return [(np.eye(4), obj)]


def _xyz(vertices: Any) -> np.ndarray:
    """Vertices as (n, 3) float64; a `LoadError` (named by the caller) if they are not."""
    array = np.asarray(vertices, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 3:
        width = array.shape[1] if array.ndim == 2 else "?"
        raise LoadError(f"its vertices have {width} coordinates each, not 3",
                        hint="the file is corrupt")
    return array


def _transform(points: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if np.allclose(matrix, np.eye(4)):
        return points
    return points @ matrix[:3, :3].T + matrix[:3, 3]


_NO_GEOMETRY_HINTS = {
    "obj": "an OBJ file needs 'v' and 'f' lines; is it really .obj?",
    "stl": "an ASCII STL needs 'facet' blocks; is it really .stl?",
    "zip": "the archive holds no mesh file orbitview reads",
}


def from_trimesh(obj: Any, crease_deg: float = DEFAULT_CREASE_DEG, name: str = "model",
                 path: Path | None = None) -> Model:
    """Turn anything trimesh returns into a centred `Model`; raise `LoadError` if empty.

    Geometry that cannot be converted (a corrupt file can give trimesh objects with odd
    shapes) is a `LoadError` naming the file, never another exception.
    """
    where = path if path is not None else name
    try:
        return _from_trimesh(obj, crease_deg, name, path, where)
    except LoadError as error:
        if error.path is None:
            error.path = str(where)
        raise
    except MemoryError:
        raise LoadError("too large to convert in memory", where,
                        "try a smaller or decimated copy") from None
    except Exception as exc:
        detail = first_line(exc) or type(exc).__name__
        raise LoadError(f"its geometry could not be converted ({type(exc).__name__}: "
                        f"{detail})", where, "the file is corrupt; --debug shows the details"
                        ) from exc


def _from_trimesh(obj: Any, crease_deg: float, name: str, path: Path | None,
                  where: Any) -> Model:
    import trimesh

    if isinstance(obj, trimesh.path.path.Path2D) and not isinstance(obj, trimesh.Scene):
        obj = obj.to_3D()
    parts = []
    warnings: list[str] = []
    for matrix, geom in _geometries(obj):
        if not np.isfinite(matrix).all():
            warnings.append("a part with a NaN or infinite transform skipped")
            continue
        part = _raw_part(geom, matrix, warnings)
        if part is not None:
            parts.append(part)
    return _centred_model(parts, warnings, crease_deg, name, path, where)


def _centred_model(parts: list[dict], warnings: list[str], crease_deg: float, name: str,
                   path: Path | None, where: Any) -> Model:
    """Frame the world-space parts: centre them in float64, then build the primitives."""
    finite = [p["positions"] for p in parts if len(p["positions"])]
    if not finite and any("non-finite" in w for w in warnings):
        raise LoadError("all vertices are NaN or infinite", where, "the file is corrupt")
    bounds = [_column_bounds(p) for p in finite] or [(np.full(3, np.inf), np.full(3, -np.inf))]
    lo, hi = np.min([b[0] for b in bounds], axis=0), np.max([b[1] for b in bounds], axis=0)
    offset = _frame(lo, hi, path, where)
    del finite  # let each part's world-space arrays go as soon as it is converted
    primitives = [_primitive(part, offset, crease_deg) for part in parts]
    bounds = np.array([lo - offset, hi - offset])
    return Model([p for p in primitives if p is not None], bounds, offset, name, warnings)


def _frame(lo: np.ndarray, hi: np.ndarray, path: Path | None, where: Any) -> np.ndarray:
    """The centre to subtract, once the bounds show there is something drawable."""
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        ext = extension(path) if path is not None else ""
        raise LoadError("contains no geometry to draw", where, _NO_GEOMETRY_HINTS.get(
            ext, "the file is empty or holds only materials, cameras or metadata"))
    with np.errstate(over="ignore", invalid="ignore"):
        extent = hi - lo
    if not np.isfinite(extent).all() or extent.max() > 1e37:
        raise LoadError(f"the geometry spans {float(extent.max()):.3g} units, more than "
                        "32-bit floats can draw", where, "check the file's units")
    if np.all(extent <= np.maximum(np.abs(lo), np.abs(hi)) * 1e-12):
        raise LoadError("all geometry is at a single point, there is nothing to frame", where,
                        "check the file's units and contents")
    return lo / 2.0 + hi / 2.0


def _raw_part(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    """World-space float64 arrays of one geometry, with non-finite parts dropped."""
    import trimesh

    if isinstance(geom, trimesh.Trimesh):
        return _raw_triangles(geom, matrix, warnings)
    if isinstance(geom, trimesh.PointCloud):
        positions = _transform(_xyz(geom.vertices), matrix)
        good = np.isfinite(positions).all(axis=1)
        colors = _point_colors(geom, len(positions))
        if not good.all():
            warnings.append(f"{int((~good).sum())} points with non-finite coordinates skipped")
            positions = positions[good]
            colors = None if colors is None else colors[good]
        return {"mode": POINTS, "positions": positions, "colors": colors}
    if isinstance(geom, trimesh.path.path.Path):
        return _raw_lines(geom, matrix, warnings)
    return None


def _rgba_array(colors: Any, n: int) -> np.ndarray | None:
    """(n, 4) uint8 colours from what trimesh gives, or None if they do not fit."""
    if colors is None:
        return None
    colors = np.asarray(colors)
    if colors.ndim != 2 or len(colors) != n or colors.shape[1] not in (3, 4):
        return None
    if colors.dtype.kind == "f":
        colors = np.nan_to_num(colors, nan=1.0)
        colors = colors * 255.0 if colors.max(initial=0.0) <= 1.0 else colors
    colors = np.clip(colors, 0, 255).astype(np.uint8)
    if colors.shape[1] == 3:
        colors = np.column_stack([colors, np.full(n, 255, dtype=np.uint8)])
    return np.ascontiguousarray(colors)


def _rgba(color: Any, default: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    """One sRGB 0-255 colour, or `default` if `color` is not one."""
    try:
        array = _rgba_array(np.reshape(np.asarray(color), (1, -1)), 1)
    except (TypeError, ValueError):
        return default
    return default if array is None else tuple(int(c) for c in array[0])  # type: ignore


def _point_colors(geom: Any, n: int) -> np.ndarray | None:
    return _rgba_array(getattr(geom, "colors", None), n)


def _raw_lines(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    segments = []
    for polyline in geom.discrete:
        pts = np.asarray(polyline, dtype=np.float64).reshape(len(polyline), -1)
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        if len(pts) >= 2:
            segments.append(np.stack([pts[:-1], pts[1:]], axis=1).reshape(-1, 3))
    if not segments:
        return None
    positions = _transform(np.concatenate(segments), matrix)
    good = np.isfinite(positions).reshape(-1, 2, 3).all(axis=(1, 2))
    if not good.all():
        warnings.append(f"{int((~good).sum())} line segments with non-finite coordinates "
                        "skipped")
    positions = positions.reshape(-1, 2, 3)[good].reshape(-1, 3)
    return {"mode": LINES, "positions": positions}


def _raw_triangles(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    vertices = _transform(_xyz(geom.vertices), matrix)
    faces = np.asarray(geom.faces, dtype=np.int64).reshape(-1, 3)
    visual = _visual(geom, len(vertices), len(faces), warnings)
    mirrored = bool(np.linalg.det(matrix[:3, :3]) < 0)
    return _triangle_part(vertices, faces, visual, mirrored, warnings)


def _triangle_part(vertices: np.ndarray, faces: np.ndarray, visual: dict, mirrored: bool,
                   warnings: list[str]) -> dict | None:
    """World-space triangles with bad faces dropped (and reported)."""
    all_in_range = faces.size == 0 or (faces.min() >= 0 and faces.max() < len(vertices))
    if all_in_range and np.isfinite(vertices).all():  # the usual case: two flat passes
        return _used_part(vertices, faces, visual, mirrored)
    in_range = ((faces >= 0) & (faces < len(vertices))).all(axis=1)
    if not in_range.all():
        warnings.append(f"{int((~in_range).sum())} faces with out-of-range vertex indices "
                        "skipped")
    finite_vertex = np.isfinite(vertices).all(axis=1)
    good = in_range.copy()
    good[in_range] = finite_vertex[faces[in_range]].all(axis=1)
    if (in_range & ~good).any():
        warnings.append(f"{int((in_range & ~good).sum())} faces with non-finite vertices "
                        "skipped")
    if not good.all():
        faces = faces[good]
        if visual.get("face_colors") is not None:
            visual["face_colors"] = visual["face_colors"][good]
    return _used_part(vertices, faces, visual, mirrored)


def _used_part(vertices: np.ndarray, faces: np.ndarray, visual: dict,
               mirrored: bool) -> dict | None:
    if mirrored:
        faces = faces[:, ::-1]  # a mirroring transform flips the winding
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    if not used.any():
        return None
    return {"mode": TRIANGLES, "positions": vertices if used.all() else vertices[used],
            "vertices": vertices, "faces": faces, **visual}


def _visual(geom: Any, n_vertices: int, n_faces: int, warnings: list[str]) -> dict:
    """Colours, UVs and texture of a mesh; the default colour, with a warning, if broken."""
    try:
        return _read_visual(geom, n_vertices, n_faces)
    except Exception as exc:
        detail = first_line(exc) or type(exc).__name__
        warnings.append(f"colours or texture could not be read ({detail[:80]}); drawn in the "
                        "default colour")
        return {"base_color": DEFAULT_COLOR}


def _read_visual(geom: Any, n_vertices: int, n_faces: int) -> dict:
    """Colours, UVs and texture of a mesh, in the shapes the renderer wants."""
    visual = geom.visual
    kind = getattr(visual, "kind", None)
    out: dict = {"base_color": DEFAULT_COLOR}
    if kind == "vertex":
        colors = _rgba_array(visual.vertex_colors, n_vertices)
        if colors is not None:
            out["vertex_colors"] = colors
    elif kind == "face":
        colors = _rgba_array(visual.face_colors, n_faces)
        if colors is not None:
            out["face_colors"] = colors
    elif kind == "texture":
        material = visual.material
        image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        factor = getattr(material, "baseColorFactor", None)
        uv = getattr(visual, "uv", None)
        uv = None if uv is None else np.asarray(uv, dtype=np.float64)
        if (image is not None and uv is not None and uv.shape == (n_vertices, 2)
                and hasattr(image, "convert")):
            out["uvs"] = np.nan_to_num(uv, nan=0.0, posinf=0.0, neginf=0.0)
            texture = np.asarray(image.convert("RGBA"))
            if texture.ndim != 3 or 0 in texture.shape:
                raise ValueError(f"texture image of shape {texture.shape}")
            out["texture"] = np.ascontiguousarray(np.flipud(texture))
            out["base_color"] = WHITE if factor is None else _rgba(factor, WHITE)
        else:
            out["base_color"] = _rgba(getattr(material, "main_color", DEFAULT_COLOR),
                                      DEFAULT_COLOR)
    return out


def _primitive(part: dict, offset: np.ndarray, crease_deg: float) -> Primitive | None:
    if part["mode"] != TRIANGLES:
        positions = (part["positions"] - offset).astype(np.float32)
        colors = part.get("colors")
        return Primitive(part["mode"], positions, colors=colors,
                         base_color=DEFAULT_COLOR if colors is None else WHITE)
    vertices = _centred_float32(part.pop("vertices"), offset)
    part.pop("positions", None)  # the world-space copy is not needed any more: free it
    vertices += np.float32(0.0)  # -0.0 -> +0.0, so equal positions have equal bits
    return _surface(vertices, part["faces"], part, crease_deg)


def _surface(vertices: np.ndarray, faces: np.ndarray | None, part: dict,
             crease_deg: float) -> Primitive:
    """The triangles primitive: crease normals, and vertices shared wherever they can be.

    `vertices` are centred float32 without -0.0; `faces=None` means a triangle soup.
    """
    ids, first_vertex = weld(vertices, copy=False)
    normals = crease_normals(vertices, faces, crease_deg, ids)
    pid = ids if faces is None else ids[faces.ravel()]
    del ids
    # Vertices without attributes of their own are shared by position: this welds the
    # triangle soup of STL files. With UVs or colours, seams must stay split.
    has_own_attributes = part.get("uvs") is not None or part.get("vertex_colors") is not None
    corner_vertex = faces.ravel() if faces is not None else None
    welded = corner_vertex if has_own_attributes else pid
    face_colors = part.get("face_colors")
    # A soup's every vertex is a corner: each id is used, and its first vertex stands for it.
    first = first_vertex if faces is None and not has_own_attributes else None
    representative, indices, gpu_normals = _share_vertices(welded, pid, normals, face_colors,
                                                           first)
    del pid, welded, normals
    source = representative if corner_vertex is None else corner_vertex[representative]
    colors = None
    if part.get("vertex_colors") is not None:
        colors = part["vertex_colors"][source]
    elif face_colors is not None:
        colors = face_colors[representative // 3]
    uvs = part.get("uvs")
    return Primitive(
        TRIANGLES,
        positions=vertices[source],
        indices=indices,
        normals=gpu_normals,
        colors=colors,
        uvs=None if uvs is None else uvs[source].astype(np.float32),
        texture=part.get("texture"),
        base_color=part["base_color"] if colors is None else WHITE,
    )


def _centred_float32(vertices: np.ndarray, offset: np.ndarray,
                     chunk: int = 1 << 20) -> np.ndarray:
    """vertices - offset, computed in float64 and stored as float32, a chunk at a time
    (no full-size float64 copy of a big mesh): all later arithmetic is near the origin."""
    out = np.empty(vertices.shape, dtype=np.float32)
    for part in chunks(len(vertices), chunk):
        np.subtract(vertices[part], offset, out=out[part], casting="unsafe", dtype=np.float64)
    return out


def _as_indices(numbers: np.ndarray) -> np.ndarray:
    """An index buffer (uint32) of non-negative `numbers`, without a copy when int32."""
    if numbers.dtype == np.int32:
        return numbers.view(np.uint32)
    return numbers.astype(np.uint32)


def _share_vertices(weld: np.ndarray, pid: np.ndarray, normals: CreaseNormals,
                    face_colors: np.ndarray | None, first: np.ndarray | None = None,
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge corners into GPU vertices: (one corner per vertex, index buffer, normals).

    Smooth corners share one vertex per `weld` key; split (sharp) corners share only with
    corners of the same key, normal and face colour. `first`, when given, says that the
    keys are dense (0 to len(first) - 1, each used) and which corner has each key first.
    """
    n = len(weld)
    split, split_normals = normals.sharp, normals.sharp_normals
    if face_colors is not None:  # a vertex between two colours is two vertices
        split, split_normals = np.arange(n), normals.per_corner(pid)
    if first is not None and not len(split):  # the usual case for big meshes: no work
        return first, _as_indices(weld), normals.vertex[pid[first]]
    smooth_corners, smooth_weld = None, weld
    if len(split):
        smooth = np.ones(n, dtype=bool)
        smooth[split] = False
        smooth_corners = np.flatnonzero(smooth)
        smooth_weld = weld[smooth_corners]
    used = np.zeros(int(weld.max()) + 1 if n else 0, dtype=bool)
    used[smooth_weld] = True
    n_smooth = int(np.count_nonzero(used))
    if n_smooth < len(used):  # number the used keys 0, 1, 2, ...
        smooth_weld = (np.cumsum(used, dtype=np.int64) - 1)[smooth_weld]
    del used
    representative = np.empty(n_smooth, dtype=np.int64)
    if smooth_corners is None:  # every corner smooth
        indices = _as_indices(smooth_weld)
        for part in chunks(n, 1 << 20):  # in order (later corners win): no corner-sized arange
            representative[smooth_weld[part]] = np.arange(part.start, part.stop)
    else:
        indices = np.empty(n, dtype=np.uint32)
        indices[smooth_corners] = smooth_weld
        representative[smooth_weld] = smooth_corners
    gpu_normals = normals.vertex[pid[representative]] if n_smooth else np.zeros((0, 3), "f4")
    if len(split):
        columns = [weld[split].astype(np.uint32)[:, None], split_normals.view(np.uint32)]
        if face_colors is not None:
            columns.append(face_colors.view(np.uint32).reshape(-1)[split // 3][:, None])
        key = np.ascontiguousarray(np.hstack(columns))
        rows = key.view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        indices[split] = n_smooth + inverse.ravel()
        representative = np.concatenate([representative, split[first]])
        gpu_normals = np.concatenate([gpu_normals, split_normals[first]])
    return representative, indices, gpu_normals
