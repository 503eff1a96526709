"""Which path the per-element loops take: the compiled kernels (`_kernels.pyx`) where the
install built them, else numpy. The numpy code stays as the fallback and as the tests'
oracle; `ORBITVIEW_KERNELS=numpy` chooses it on purpose (for a benchmark's baseline).
"""

from __future__ import annotations

import os
from types import ModuleType

try:
    from orbitview.mesh import _kernels
except ImportError:  # installed where no C compiler was found
    _kernels = None
try:
    from orbitview.mesh import _distance
except ImportError:
    _distance = None

#: The largest count of vertices or corners the kernels index (they use int32 indices).
MAX_ELEMENTS = 2**31 - 1


def _numpy_chosen() -> bool:
    return os.environ.get("ORBITVIEW_KERNELS", "").strip().lower() == "numpy"


def compiled() -> ModuleType | None:
    """The compiled kernels' module, or None where numpy does the work."""
    return None if _numpy_chosen() else _kernels


def compiled_distance() -> ModuleType | None:
    """The compiled closest-point search (`_distance.pyx`), or None where numpy does it."""
    return None if _numpy_chosen() else _distance


def description() -> str:
    """Which path is in use, in words (for `orbitview --version`)."""
    if _kernels is None:
        return "numpy kernels: the compiled ones were not built at install"
    if compiled() is None:
        return "numpy kernels: ORBITVIEW_KERNELS=numpy"
    return "compiled kernels"
