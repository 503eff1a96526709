"""The interactive viewer: a thin facade (`viewer.py`) over the model session (`session.py`:
the file list, the model, its background refinements) and the camera driver (in camera/),
the key table and its commands, messages, the frame budget, the frame log, screenshots,
background work, and the GLFW window (`window.py`, the only module that imports glfw).

May import: glfw (window.py only), the layers below (camera, mesh, io, gl).
"""
