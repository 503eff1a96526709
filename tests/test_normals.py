"""Crease normals against an oracle written plainly here, loop by loop, from the rule the
README states (smoothing groups), not from the module's own helpers.

The rule: at each vertex, a corner's normal is the area-weighted sum of the faces of its
smoothing group, the faces around that vertex reachable from the corner's face across
edges whose two faces are within the crease angle. A vertex where every face is within
half the crease angle of the vertex's average normal is smooth: all its faces are summed.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
import trimesh

from orbitview.mesh import normals as normals_module
from orbitview.mesh.graph import connected_components
from orbitview.mesh.groups import BYTES_PER_FACE
from orbitview.mesh.normals import crease_normals
from orbitview.mesh.weld import position_ids


def oracle(vertices: np.ndarray, faces: np.ndarray, crease_deg: float) -> np.ndarray:
    """(corners, 3) unit normals by the rule above, with Python loops and float64."""
    keys = [tuple(v) for v in np.asarray(vertices, np.float32).tolist()]
    pid = {}
    point = [pid.setdefault(k, len(pid)) for k in keys]
    tri = [[point[i] for i in face] for face in faces.tolist()]
    cross = []
    for a, b, c in faces.tolist():
        p = np.asarray(vertices, np.float64)
        cross.append(np.cross(p[b] - p[a], p[c] - p[a]))
    unit = [c / np.linalg.norm(c) if np.linalg.norm(c) > 0 else np.zeros(3) for c in cross]
    faces_at = defaultdict(list)
    for f, t in enumerate(tri):
        for v in set(t):
            faces_at[v].append(f)
    edge_faces = defaultdict(list)
    for f, t in enumerate(tri):
        for k in range(3):
            a, b = t[k], t[(k + 1) % 3]
            if a != b:
                edge_faces[frozenset((a, b))].append(f)
    cos_limit = np.cos(np.radians(crease_deg))

    def smooth(f: int, g: int) -> bool:
        no_area = not unit[f].any() or not unit[g].any()
        return no_area or float(unit[f] @ unit[g]) >= cos_limit - 1e-6

    out = np.zeros((3 * len(tri), 3))
    for v, around in faces_at.items():
        total = sum(cross[f] for f in around)
        average = total / max(np.linalg.norm(total), 1e-300)
        half = np.cos(np.radians(crease_deg) / 2)
        if all(float(unit[f] @ average) >= half - 1e-7 or not unit[f].any() for f in around):
            groups = [set(around)]
        else:  # flood fill across smooth edges at v
            groups, seen = [], set()
            for start in around:
                if start in seen:
                    continue
                group, todo = set(), [start]
                while todo:
                    f = todo.pop()
                    if f in group:
                        continue
                    group.add(f)
                    for w in tri[f]:
                        if w == v:
                            continue
                        for g in edge_faces[frozenset((v, w))]:
                            if g not in group and smooth(f, g):
                                todo.append(g)
                seen |= group
                groups.append(group)
        for group in groups:
            total = sum(cross[f] for f in group)
            for f in group:
                for k in range(3):
                    if tri[f][k] == v:
                        out[3 * f + k] = total
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return out / np.where(length > 0, length, 1)


def ours(vertices: np.ndarray, faces: np.ndarray, crease_deg: float) -> np.ndarray:
    normals = crease_normals(np.asarray(vertices, np.float32), faces, crease_deg)
    return normals.per_corner(position_ids(vertices)[faces.ravel()])


def noisy_patch(n: int = 14, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    z = 0.1 * np.sin(3 * x) + rng.normal(0, 0.03, x.shape)
    vertices = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a, b, c, d = i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1
    faces = np.concatenate(
        [
            np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
            np.column_stack([a.ravel(), c.ravel(), d.ravel()]),
        ]
    )
    return vertices, faces


def cone(sections: int) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.creation.cone(radius=1.0, height=1.5, sections=sections)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def non_manifold() -> tuple[np.ndarray, np.ndarray]:
    """Three fins on one edge (two nearly coplanar, one at 90 degrees), and a bowtie."""
    vertices = np.array(
        [
            [0, 0, 0],
            [0, 1, 0],
            [1, 0.5, 0],
            [-1, 0.5, 0.05],
            [0, 0.5, 1],
            [1, 2, 0],
            [0.5, 2.5, 0.2],
        ],
        float,
    )
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 5, 6]])
    return vertices, faces


def arrays(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


MESHES = {
    "noisy patch": noisy_patch(),
    "cube": arrays(trimesh.creation.box()),
    "cylinder with fan caps": arrays(trimesh.creation.cylinder(1.0, 2.0, sections=48)),
    "1000-section cone": cone(1000),
    "non-manifold edges": non_manifold(),
}


@pytest.fixture(params=["filter", "every corner", "compiled"])
def route(request, monkeypatch):
    """Every way through `crease_normals`: numpy's filter of bent vertices first (smooth
    meshes, CAD parts), or numpy's every corner straight to the smoothing groups (what a
    sample of a scan or a CAD soup chooses: nearly every vertex bent), or the compiled
    kernels (where the install built them)."""
    from orbitview.mesh import kernels

    if request.param == "compiled":
        if kernels._kernels is None:
            pytest.skip("the compiled kernels are not built in this install")
        monkeypatch.setenv("ORBITVIEW_KERNELS", "compiled")
        return request.param
    monkeypatch.setenv("ORBITVIEW_KERNELS", "numpy")
    if request.param == "filter":
        monkeypatch.setattr(normals_module, "MIN_SAMPLED", 2**62)
    else:
        monkeypatch.setattr(normals_module, "MIN_SAMPLED", 0)
        monkeypatch.setattr(normals_module, "MOSTLY_BENT", -1.0)
    return request.param


@pytest.mark.parametrize("crease_deg", [20.0, 35.0, 60.0])
@pytest.mark.parametrize("name", list(MESHES))
def test_crease_normals_match_the_oracle(name, crease_deg, route):
    vertices, faces = MESHES[name]
    np.testing.assert_allclose(
        ours(vertices, faces, crease_deg), oracle(vertices, faces, crease_deg), atol=2e-5
    )


@pytest.mark.parametrize("name", ["fandisk.obj", "bunny.ply", "20mm-xyz-cube.stl", "teapot.stl"])
def test_shared_meshes_match_the_oracle(data_dir, name, route):
    mesh = trimesh.load(data_dir / name, process=False)
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    np.testing.assert_allclose(
        ours(vertices, faces, 35.0), oracle(vertices, faces, 35.0), atol=2e-5
    )


def test_a_scan_takes_the_cheap_path_at_most_vertices(data_dir, kernel_path):
    mesh = trimesh.load(data_dir / "bunny.ply", process=False)
    normals = crease_normals(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces))
    assert len(normals.sharp) < 0.5 * mesh.faces.size


def test_triangle_soup_gets_the_same_normals_as_the_indexed_mesh(route):
    vertices, faces = noisy_patch(10, seed=3)
    soup = vertices[faces].reshape(-1, 3)
    soup_normals = crease_normals(soup.astype(np.float32), None, 35.0)
    pid = position_ids(soup)
    np.testing.assert_allclose(
        soup_normals.per_corner(pid), oracle(vertices, faces, 35.0), atol=2e-5
    )


def test_a_big_fan_apex_gets_the_axis_not_a_flat_face_normal(route):
    vertices, faces = cone(400)
    normals = ours(vertices, faces, 35.0)
    apex = int(np.argmax(vertices[:, 2]))
    at_apex = normals[faces.ravel() == apex]
    # The flat fallback gave each apex corner its own face's normal, 34 degrees off axis.
    np.testing.assert_allclose(at_apex, np.tile([0, 0, 1.0], (len(at_apex), 1)), atol=1e-5)


def test_cube_corners_keep_their_face_normals_and_cylinder_sides_are_smooth(route):
    box = trimesh.creation.box()
    normals = ours(box.vertices, box.faces, 35.0)
    np.testing.assert_allclose(normals, np.repeat(box.face_normals, 3, axis=0), atol=1e-6)
    cylinder = trimesh.creation.cylinder(1.0, 2.0, sections=48)
    normals = ours(cylinder.vertices, cylinder.faces, 35.0)
    side = np.abs(np.repeat(cylinder.face_normals, 3, axis=0)[:, 2]) < 0.5
    radial = cylinder.vertices[cylinder.faces.ravel()][side, :2]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    # smooth round: area weights lean up to 1.3 degrees towards a quad split in two
    np.testing.assert_allclose(normals[side, :2], radial, atol=0.025)
    np.testing.assert_allclose(normals[side, 2], 0.0, atol=1e-6)  # the caps' edge is sharp


def test_a_face_without_area_joins_the_faces_across_its_edges(route):
    """A sliver (its third corner halfway along an edge, exactly) has no normal: it joins
    the faces across its edges, here the two sides of a sharp edge, which then share one
    normal at the edge's ends; that edge has three faces."""
    vertices = np.array(
        [[0, 0, 0], [1, 0, 0], [0.5, 1, 0.1], [0.5, -1, 0.8], [0.5, 0, 0], [-1, 0.5, 0]], float
    )
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 2, 5]])
    at_middle = faces.ravel() == 4  # a group of the sliver alone: no normal to agree on
    normals = ours(vertices, faces, 35.0)
    np.testing.assert_allclose(
        normals[~at_middle], oracle(vertices, faces, 35.0)[~at_middle], atol=2e-5
    )
    np.testing.assert_allclose(normals[0], normals[4], atol=1e-6)  # joined through the sliver


def test_an_edge_of_three_faces_is_seen_within_a_chunk_and_across_chunks():
    from orbitview.mesh.groups import _has_edge_of_three

    def found(*runs):  # chunk start -> ((first match, last match, neighbours), joins)
        return {start: ((first, last, near), None, None) for start, first, last, near in runs}

    assert not _has_edge_of_three(found((0, 4, 99, False), (100, 102, 150, False)))
    assert _has_edge_of_three(found((0, 4, 99, False), (100, 100, 150, False)))  # 99, 100
    assert _has_edge_of_three(found((0, 4, 50, True), (100, 102, 150, False)))
    assert not _has_edge_of_three(found((0, 4, 99, False), (200, 200, 250, False)))
    assert not _has_edge_of_three({})


def test_connected_components_on_a_long_path_and_a_cycle():
    n = 100_000
    order = np.random.default_rng(1).permutation(n)  # labels out of path order
    a, b = order[:-1], order[1:]
    labels = connected_components(n + 3, np.r_[a, n, n + 1], np.r_[b, n + 1, n + 2])
    assert len(np.unique(labels[:n])) == 1 and labels[0] == 0
    assert set(labels[n:]) == {n}


def test_a_sample_sends_a_noisy_scan_past_the_filter_and_keeps_a_smooth_mesh_on_it(monkeypatch):
    monkeypatch.setenv("ORBITVIEW_KERNELS", "numpy")  # the numpy path's own choice
    vertices, faces = noisy_patch(300, seed=5)  # nearly every vertex bent
    scan = crease_normals(vertices.astype(np.float32), faces)
    assert len(scan.vertex) == 0 and len(scan.sharp) == faces.size  # every corner grouped
    sphere = trimesh.creation.icosphere(subdivisions=6)  # 81,920 faces, smooth
    smooth = crease_normals(np.asarray(sphere.vertices, np.float32), np.asarray(sphere.faces))
    assert len(smooth.vertex) == len(sphere.vertices) and len(smooth.sharp) == 0


@pytest.mark.parametrize("every_corner", [False, True])
def test_smoothing_groups_stay_within_the_stated_bytes_per_face(every_corner):
    import tracemalloc

    from orbitview.mesh.groups import smoothing_groups
    from orbitview.mesh.normals import face_normals

    vertices, faces = noisy_patch(300, seed=5)  # 178,802 faces, nearly every vertex bent
    ids = position_ids(vertices)
    pid = ids[faces.ravel()]
    weighted, unit = face_normals(vertices.astype(np.float32), faces)
    bent = None if every_corner else np.ones(int(ids.max()) + 1, dtype=bool)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        smoothing_groups(pid, bent, weighted, unit, 35.0)
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()
    assert peak <= BYTES_PER_FACE * len(faces), peak / len(faces)


def test_smoothing_groups_let_go_of_the_arrays_handed_over():
    """Handed over in lists, the corners' position ids and the unit face normals are freed
    inside once used (after the edges, after the joins), not after the call: the peak
    falls by at least the position ids (with both gone, the joins become the peak)."""
    import tracemalloc

    from orbitview.mesh.groups import smoothing_groups
    from orbitview.mesh.normals import face_normals

    vertices, faces = noisy_patch(300, seed=5)
    ids = position_ids(vertices)
    weighted = face_normals(vertices.astype(np.float32), faces)[0]

    def peak_above_inputs(hand_over: bool) -> int:
        tracemalloc.start()
        try:
            pid = ids[faces.ravel()]
            unit = face_normals(vertices.astype(np.float32), faces)[1]
            before = tracemalloc.get_traced_memory()[0]
            tracemalloc.reset_peak()
            if hand_over:
                pid_over, unit_over = [pid], [unit]
                del pid, unit
                smoothing_groups(pid_over, None, weighted, unit_over, 35.0)
                assert pid_over == [] and unit_over == []
            else:
                smoothing_groups(pid, None, weighted, unit, 35.0)
            return tracemalloc.get_traced_memory()[1] - before
        finally:
            tracemalloc.stop()

    position_ids_bytes = faces.size * 4  # int32, one a corner
    handed, kept = peak_above_inputs(True), peak_above_inputs(False)
    assert handed <= kept - 0.9 * position_ids_bytes, (handed, kept)
