"""The sections of `benchmarks/run.py`, one module each (kernels, phases, whole, many,
window, first), and what they share: the meshes' names and labels and the table printer
(`shared`), timing child processes (`processes`), the peer programs (`peers`).

`run.py` puts `benchmarks/` on the path, so they import each other as `sections.NAME`.
"""
