"""Files: a file's facts found once (`probe.probe`), the header checks, the fast STL, OBJ,
PLY and glTF readers, trimesh scenes, the loader pipeline (file -> facts -> parts ->
centred float64 -> surface -> `Model`), saved views, image and video writers, progress
bars.

May import: trimesh, numpy, Pillow, tqdm, the layers below (camera, mesh). No GL, no glfw.
"""
