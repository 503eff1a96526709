"""Files: checking and sniffing paths, the fast STL/OBJ readers, trimesh scenes, the
loader pipeline (file -> parts -> centred float64 -> surface -> `Model`), saved views,
image and video writers, progress bars.

May import: trimesh, numpy, Pillow, tqdm, the layers below (camera, mesh). No GL, no glfw.
"""
