"""Normal-sized memory pages for big arrays: on virtual machines, huge ones are slow.

numpy asks Linux for transparent huge pages (`madvise(MADV_HUGEPAGE)`) on every array of
4 MiB and more. On a virtual machine whose host backs guest memory lazily and takes freed
memory back (Firecracker, cloud VMs with a balloon and free page reporting), each fresh
2 MiB page is compacted and backed while the program waits: filling 1 GiB of fresh
memory took 10-13 s there, against 0.3 s with normal pages, and a 4M-triangle scan spent
more time in those page faults than in its arithmetic. Normal pages cost a few per cent
on machines where huge pages are cheap, so orbitview asks for normal ones.

After a big load, the C heap also keeps the pages of many freed arrays (the chunks of the
passes, an OBJ's text) counted in the process's memory until they are reused;
`give_back_free_memory` returns them before software GL's own allocations start.
"""

from __future__ import annotations

import ctypes
import os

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


def give_back_free_memory() -> bool:
    """Return the C heap's free pages to the system (glibc's `malloc_trim`); whether this
    C library can (elsewhere freed memory is left as it is)."""
    try:
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError, TypeError):  # not glibc: macOS, Windows, musl
        return False
    trim(0)
    return True
