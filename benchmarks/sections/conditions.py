"""What the figures depend on, printed beside them: compiled bytecode, a warm page cache,
a quiet machine. The same commit measured without them runs several times slower (another
job on the cores, a cold cache, every module compiled at each start: docs/benchmarks.md),
so a table is read with the conditions it was measured under."""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib.util
import mmap
import os
from pathlib import Path

_PAGE = mmap.PAGESIZE


def resident_fraction(path: Path) -> float | None:
    """How much of the file is in the page cache (mincore), 0 to 1; None where it cannot
    be asked (not Linux, an empty file)."""
    libc_name = ctypes.util.find_library("c")
    size = path.stat().st_size
    if not libc_name or size == 0:
        return None
    libc = ctypes.CDLL(libc_name, use_errno=True)
    with path.open("rb") as file, mmap.mmap(file.fileno(), size, access=mmap.ACCESS_COPY) as m:
        pages = (size + _PAGE - 1) // _PAGE
        vector = (ctypes.c_ubyte * pages)()
        start = ctypes.c_char.from_buffer(m)
        try:
            failed = libc.mincore(
                ctypes.c_void_p(ctypes.addressof(start)), ctypes.c_size_t(size), vector
            )
        finally:
            del start  # the mmap cannot close while a ctypes object points into it
        if failed:
            return None
        return sum(v & 1 for v in vector) / pages


def bytecode_state() -> str:
    """Whether each orbitview module has a .pyc at least as new as its source, and where
    orbitview is imported from (an editable checkout's src/, or an installed package)."""
    spec = importlib.util.find_spec("orbitview")
    if spec is None or not spec.submodule_search_locations:
        return "orbitview not importable"
    folder = Path(next(iter(spec.submodule_search_locations)))
    sources = list(folder.rglob("*.py"))
    fresh = 0
    for source in sources:
        cached = Path(importlib.util.cache_from_source(str(source)))
        fresh += cached.exists() and cached.stat().st_mtime >= source.stat().st_mtime
    where = "installed" if "site-packages" in folder.parts else "a checkout (editable)"
    writes = "off" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "on"
    return (
        f"{fresh}/{len(sources)} modules compiled, orbitview {where} from {folder}, "
        f"writing .pyc at import {writes} (PYTHONDONTWRITEBYTECODE)"
    )


def load_state() -> str:
    one, five, fifteen = os.getloadavg()
    cores = os.cpu_count() or 1
    verdict = "quiet" if one < 0.5 * cores else "busy: other work shares the cores"
    return f"{one:.2f} {five:.2f} {fifteen:.2f} on {cores} cores ({verdict})"


def cache_state(meshes: list[Path]) -> str:
    fractions = [(m, resident_fraction(m)) for m in meshes]
    known = [(m, f) for m, f in fractions if f is not None]
    if not known:
        return "unknown (no mincore here)"
    total = sum(m.stat().st_size for m, _ in known)
    resident = sum(m.stat().st_size * f for m, f in known)
    cold = [m.name for m, f in known if f < 0.99]
    state = f"{resident / total:.0%} of {total / 2**20:.0f} MiB of meshes resident"
    if not cold:
        return state + " (warm)"
    names = ", ".join(cold[:4]) + (", ..." if len(cold) > 4 else "")
    return state + f" (cold: {names}; each one's first run reads it from disk)"


def print_conditions(meshes: list[Path], when: str) -> None:
    """The conditions, as lines a pasted table keeps beside it."""
    print(f"conditions {when}:")
    if when == "before":
        print(f"  bytecode: {bytecode_state()}")
    print(f"  page cache: {cache_state(meshes)}")
    print(f"  load average: {load_state()}")
