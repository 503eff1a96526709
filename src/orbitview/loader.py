"""Mesh files and trimesh objects -> GPU-ready numpy arrays. No GL here.

Everything trimesh reads becomes a `Model`: a list of `Primitive`s (triangles, points
or lines) in one scene-local frame. Each scene-graph transform is applied in float64,
then the whole scene is centred on its bounding-box centre before the cast to float32,
so a part modelled 1e7 units from the origin renders as crisply as one at the origin.
`Model.offset` keeps what was subtracted.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.errors import LoadError
from orbitview.normals import DEFAULT_CREASE_DEG, corner_normals, position_ids

TRIANGLES = "triangles"
POINTS = "points"
LINES = "lines"

#: The colour of a surface whose file gives none (sRGB, 0-255).
DEFAULT_COLOR = (196, 200, 210, 255)
WHITE = (255, 255, 255, 255)


@dataclass
class Primitive:
    """One draw call's worth of geometry; attributes are per vertex, None when absent."""

    mode: str
    positions: np.ndarray  # (n, 3) float32, scene-local
    indices: np.ndarray | None = None  # (m,) uint32
    normals: np.ndarray | None = None  # (n, 3) float32, unit
    colors: np.ndarray | None = None  # (n, 4) uint8, sRGB
    uvs: np.ndarray | None = None  # (n, 2) float32, OpenGL convention (v up)
    texture: np.ndarray | None = None  # (h, w, 4) uint8 sRGB, first row = bottom
    base_color: tuple[int, int, int, int] = DEFAULT_COLOR

    @property
    def element_count(self) -> int:
        """Triangles, points or line segments this primitive draws."""
        n = len(self.indices) if self.indices is not None else len(self.positions)
        return {TRIANGLES: n // 3, LINES: n // 2}.get(self.mode, n)


@dataclass
class Model:
    """A whole scene ready to upload: primitives plus where they sit."""

    primitives: list[Primitive]
    bounds: np.ndarray  # (2, 3) float64, scene-local
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))  # world centre
    name: str = "model"
    warnings: list[str] = field(default_factory=list)

    @property
    def radius(self) -> float:
        """Half the bounding-box diagonal: the bounding sphere the camera frames."""
        return float(np.linalg.norm(self.bounds[1] - self.bounds[0]) / 2.0)

    def count(self, mode: str) -> int:
        return sum(p.element_count for p in self.primitives if p.mode == mode)

    @property
    def triangle_count(self) -> int:
        return self.count(TRIANGLES)

    def summary(self) -> str:
        """`12,345 triangles` or `70,051 points`, for titles and logs."""
        parts = [f"{self.count(m):,} {label}" for m, label in
                 ((TRIANGLES, "triangles"), (POINTS, "points"), (LINES, "line segments"))
                 if self.count(m)]
        return ", ".join(parts) or "empty"


@@READING@@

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


def _transform(points: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if np.allclose(matrix, np.eye(4)):
        return points
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def from_trimesh(obj: Any, crease_deg: float = DEFAULT_CREASE_DEG, name: str = "model",
                 path: Path | None = None) -> Model:
    """Turn anything trimesh returns into a centred `Model`; raise `LoadError` if empty."""
    import trimesh

    where = path if path is not None else name
    if isinstance(obj, trimesh.path.path.Path2D) and not isinstance(obj, trimesh.Scene):
        obj = obj.to_3D()
    parts = []
    warnings: list[str] = []
    for matrix, geom in _geometries(obj):
        part = _raw_part(geom, matrix, warnings)
        if part is not None:
            parts.append(part)
    finite = [p["positions"] for p in parts if len(p["positions"])]
    if not finite and any("non-finite" in w for w in warnings):
        raise LoadError("all vertices are NaN or infinite", where, "the file is corrupt")
    if not finite:
        raise LoadError("contains no geometry to draw", where,
                        "the file is empty or holds only materials, cameras or metadata")
    everything = np.concatenate(finite)
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    if not np.all(np.isfinite([lo, hi])):
        raise LoadError("all vertices are NaN or infinite", where, "the file is corrupt")
    if np.all(hi - lo <= np.abs(hi) * 1e-12):
        raise LoadError("all geometry is at a single point, there is nothing to frame", where,
                        "check the file's units and contents")
    offset = (lo + hi) / 2.0
    primitives = [_primitive(part, offset, crease_deg) for part in parts]
    bounds = np.array([lo - offset, hi - offset])
    return Model([p for p in primitives if p is not None], bounds, offset, name, warnings)


def _raw_part(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    """World-space float64 arrays of one geometry, with non-finite parts dropped."""
    import trimesh

    if isinstance(geom, trimesh.Trimesh):
        return _raw_triangles(geom, matrix, warnings)
    if isinstance(geom, trimesh.PointCloud):
        positions = _transform(geom.vertices, matrix)
        good = np.isfinite(positions).all(axis=1)
        colors = _point_colors(geom, len(positions))
        if not good.all():
            warnings.append(f"{int((~good).sum())} points with non-finite coordinates skipped")
            positions = positions[good]
            colors = None if colors is None else colors[good]
        return {"mode": POINTS, "positions": positions, "colors": colors}
    if isinstance(geom, trimesh.path.path.Path):
        return _raw_lines(geom, matrix)
    return None


def _point_colors(geom: Any, n: int) -> np.ndarray | None:
    colors = getattr(geom, "colors", None)
    if colors is None or len(colors) != n:
        return None
    return np.asarray(colors, dtype=np.uint8)


def _raw_lines(geom: Any, matrix: np.ndarray) -> dict | None:
    segments = []
    for polyline in geom.discrete:
        pts = np.asarray(polyline, dtype=np.float64)
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        if len(pts) >= 2:
            segments.append(np.stack([pts[:-1], pts[1:]], axis=1).reshape(-1, 3))
    if not segments:
        return None
    positions = _transform(np.concatenate(segments), matrix)
    good = np.isfinite(positions).reshape(-1, 2, 3).all(axis=(1, 2))
    positions = positions.reshape(-1, 2, 3)[good].reshape(-1, 3)
    return {"mode": LINES, "positions": positions}


def _raw_triangles(geom: Any, matrix: np.ndarray, warnings: list[str]) -> dict | None:
    vertices = _transform(geom.vertices, matrix)
    faces = np.asarray(geom.faces, dtype=np.int64).reshape(-1, 3)
    visual = _visual(geom, len(vertices), len(faces))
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
    if np.linalg.det(matrix[:3, :3]) < 0:
        faces = faces[:, ::-1]  # a mirroring transform flips the winding
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    if not used.any():
        return None
    return {"mode": TRIANGLES, "positions": vertices[used], "vertices": vertices,
            "faces": faces, **visual}


def _visual(geom: Any, n_vertices: int, n_faces: int) -> dict:
    """Colours, UVs and texture of a mesh, in the shapes the renderer wants."""
    visual = geom.visual
    kind = getattr(visual, "kind", None)
    out: dict = {"base_color": DEFAULT_COLOR}
    if kind == "vertex":
        colors = np.asarray(visual.vertex_colors, dtype=np.uint8)
        if len(colors) == n_vertices:
            out["vertex_colors"] = colors
    elif kind == "face":
        colors = np.asarray(visual.face_colors, dtype=np.uint8)
        if len(colors) == n_faces:
            out["face_colors"] = colors
    elif kind == "texture":
        material = visual.material
        image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        factor = getattr(material, "baseColorFactor", None)
        uv = getattr(visual, "uv", None)
        if image is not None and uv is not None and len(uv) == n_vertices:
            out["uvs"] = np.asarray(uv, dtype=np.float64)
            out["texture"] = np.ascontiguousarray(np.flipud(np.asarray(image.convert("RGBA"))))
            out["base_color"] = tuple(int(c) for c in factor) if factor is not None else (
                255, 255, 255, 255)
        else:
            out["base_color"] = tuple(int(c) for c in material.main_color)
    return out


def _primitive(part: dict, offset: np.ndarray, crease_deg: float) -> Primitive | None:
    if part["mode"] != TRIANGLES:
        positions = (part["positions"] - offset).astype(np.float32)
        colors = part.get("colors")
        return Primitive(part["mode"], positions, colors=colors,
                         base_color=DEFAULT_COLOR if colors is None else WHITE)
    vertices = part["vertices"] - offset
    faces = part["faces"]
    ids = position_ids(vertices)
    normals = corner_normals(vertices, faces, crease_deg, ids)
    corner_vertex = faces.ravel()
    # Vertices without attributes of their own are shared by position: this welds the
    # triangle soup of STL files. With UVs or colours, seams must stay split.
    has_own_attributes = part.get("uvs") is not None or part.get("vertex_colors") is not None
    weld = corner_vertex if has_own_attributes else ids[corner_vertex]
    columns = [weld.astype(np.uint32)[:, None], normals.view(np.uint32)]
    face_colors = part.get("face_colors")
    if face_colors is not None:
        packed = np.repeat(face_colors.view(np.uint32).reshape(-1), 3)
        columns.append(packed[:, None])
    key = np.ascontiguousarray(np.hstack(columns))
    rows = key.view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    source = corner_vertex[first]
    colors = None
    if part.get("vertex_colors") is not None:
        colors = part["vertex_colors"][source]
    elif face_colors is not None:
        colors = np.repeat(face_colors, 3, axis=0)[first]
    uvs = part.get("uvs")
    return Primitive(
        TRIANGLES,
        positions=vertices[source].astype(np.float32),
        indices=inverse.ravel().astype(np.uint32),
        normals=normals[first],
        colors=colors,
        uvs=None if uvs is None else uvs[source].astype(np.float32),
        texture=part.get("texture"),
        base_color=part["base_color"] if colors is None else WHITE,
    )
