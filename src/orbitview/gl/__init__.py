"""Rendering with moderngl on any context (a window's, or a headless EGL one): the
renderer, overlays, render targets, shaders, EGL contexts, the offscreen renderer.

May import: moderngl, the layers below (camera, mesh, io). No glfw.
"""
