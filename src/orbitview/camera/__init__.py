"""Camera maths and the manipulator: the camera (one unit quaternion), rotations, SLERP and
SQUAD, the trackball, inertia, input events as values (`inputs.py`), the mouse state
machine, the camera driver (`driver.py`: drags, transitions, tours, spin, history),
standard views, tours, history.

May import: pyglm, numpy, orbitview.errors. No GL, no glfw, no files.
"""
