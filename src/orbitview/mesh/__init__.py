"""Mesh preparation: the `Model` the renderer draws, welding, crease normals, GPU-ready
vertices, the closed-solid check, the reduced level of detail.

May import: numpy, orbitview.errors, orbitview.camera. No GL, no files, no trimesh.
"""
