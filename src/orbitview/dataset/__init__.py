"""Rendering datasets: many views of many meshes into a folder of images and a manifest,
on worker processes or a Ray cluster (`render_dataset`, what `orbitview render` runs).

May import: the layers below (camera, mesh, io, gl). Not app, not cli: a Python user
renders a dataset without the window or the command line.
"""
