"""Normal-sized memory pages for big arrays: on virtual machines, huge ones are slow.

numpy asks Linux for transparent huge pages (`madvise(MADV_HUGEPAGE)`) on every array of
4 MiB and more. On a virtual machine whose host backs guest memory lazily and takes freed
memory back (Firecracker, cloud VMs with a balloon and free page reporting), each fresh
2 MiB page is compacted and backed while the program waits: filling 1 GiB of fresh
memory took 10-13 s there, against 0.3 s with normal pages, and a 4M-triangle scan spent
more time in those page faults than in its arithmetic. Normal pages cost a few per cent
on machines where huge pages are cheap, so orbitview asks for normal ones.

The C heap (glibc's malloc) has its own say in how much memory a big load takes:
`use_one_malloc_arena` keeps the threads' scratch memory in one arena, and
`give_back_free_memory` returns the pages of freed arrays (the chunks of the passes, an
OBJ's text), which the heap keeps counted in the process's memory until they are reused,
before software GL's own allocations start. Both do nothing off glibc.
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Callable

import numpy as np

#: numpy's own switch: when the user set it, their choice stands.
NUMPY_SWITCH = "NUMPY_MADVISE_HUGEPAGE"


def use_normal_pages() -> None:
    """Stop numpy asking for huge pages on big arrays (unless NUMPY_MADVISE_HUGEPAGE is set)."""
    if NUMPY_SWITCH in os.environ:
        return
    core = getattr(np, "_core", None) or np.core  # NumPy 2 and NumPy 1 spellings
    switch = getattr(core.multiarray, "_set_madvise_hugepage", None)
    if switch is not None:
        switch(False)


def _glibc_function(name: str) -> Callable[..., int] | None:
    """glibc's malloc control `name`, None under another C library (macOS, Windows, musl)."""
    try:
        return getattr(ctypes.CDLL(None), name)
    except (OSError, AttributeError, TypeError):
        return None


def use_one_malloc_arena() -> None:
    """Have glibc serve every thread from one malloc arena (M_ARENA_MAX = 1).

    The loader splits big meshes into chunks for two threads; with an arena per thread,
    each thread's scratch memory is fresh memory, and on virtual machines touching fresh
    pages costs more than the work done in them (slower and bigger; see the benchmarks).
    For a program that owns its process (the CLI), not for a library's callers.
    """
    mallopt = _glibc_function("mallopt")
    if mallopt is not None:
        mallopt(-8, 1)  # M_ARENA_MAX from <malloc.h>


def give_back_free_memory() -> bool:
    """Return the C heap's free pages to the system (glibc's `malloc_trim`); whether this
    C library can (elsewhere freed memory is left as it is)."""
    trim = _glibc_function("malloc_trim")
    if trim is None:
        return False
    trim(0)
    return True
