"""The interactive viewer: its state and commands, key bindings, the file list, background
work, and the GLFW window (`window.py`, the only module that imports glfw).

May import: glfw (window.py only), the layers below (camera, mesh, io, gl).
"""
