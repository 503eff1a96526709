"""Camera maths and the manipulator: the camera (one unit quaternion), rotations, SLERP and
SQUAD, the trackball, inertia, the mouse state machine, standard views, tours, history.

May import: pyglm, numpy, orbitview.errors. No GL, no glfw, no files.
"""
