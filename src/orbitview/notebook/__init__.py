"""orbitview in a notebook: the same trackball inline, as a jupyter_rfb widget.

`widget.py` holds `NotebookViewer`, a `jupyter_rfb.RemoteFrameBuffer` that draws with the
EGL `OffscreenRenderer` and sends the kernel's frames to the page (JPEG while moving, PNG
at rest); `view.py` is everything it does without GL or jupyter_rfb (the camera driver,
the key table, the model session, which frame comes next), and `events.py` maps the
browser's events onto the input values of `camera.inputs`. `inline.py` is `orbitview.show`:
the widget under a kernel, the window elsewhere. jupyter_rfb is the optional extra
`orbitview[notebook]`; only widget.py imports it.

May import: jupyter_rfb and IPython (widget.py and inline.py only), app's GL-free parts
(keys, commands, messages, session, frame budget, screenshots; the window lazily, from
inline.py), the layers below (camera, mesh, io, gl).
"""
