"""The walk of a file path through the loader, from `orbitview.io.loader.load(path)` to the
`Model`: how often execution stays in orbitview's functions, in how many of its files, and
how often it hands control back across files.

    python benchmarks/walk.py                    # an STL, two PLYs, an OBJ and a GLB
    python benchmarks/walk.py tests/data/Duck.glb --verbose

Another commit's walk, for a before and after: `git worktree add /tmp/before COMMIT`, copy
the built kernels (src/orbitview/mesh/_kernels*.so) into /tmp/before/src/orbitview/mesh/
(without them the mesh passes take the numpy path, another walk), then
`PYTHONPATH=/tmp/before/src python benchmarks/walk.py`; `git worktree remove /tmp/before`.

How it counts, with `sys.setprofile` (and `threading.setprofile`, for the chunked passes'
threads), within the files of the imported orbitview package only:
- a *stay* is a call event of a function written with `def` there: each time execution
  enters one. Comprehensions, generator expressions and lambdas belong to the stay of the
  function they are written in (Python 3.12 inlines comprehensions: counting them would
  make the figures depend on the Python version);
- *files* are the distinct source files of those stays;
- a *return* is the return event of such a function to a caller in another file (the last
  is `load`'s own, to this script); a return within one file is a step of that file's work.
Each file is loaded once before it is traced, so that lazy imports (module code) are done.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
FILES = ["teapot.stl", "cycloidal.ply", "bunny.ply", "fandisk.obj", "Duck.glb"]


@dataclass
class Walk:
    """What one traced load did: its stays per (file, function), and its returns."""

    stays: Counter = field(default_factory=Counter)
    returns: int = 0

    @property
    def files(self) -> set[str]:
        return {where for where, _ in self.stays}

    def functions_in(self, where: str) -> list[str]:
        """The functions of the file `where` stayed in, in order, "xN" after repeats."""
        stayed = [(name, n) for (file, name), n in self.stays.items() if file == where]
        return [f"{name} x{n}" if n > 1 else name for name, n in stayed]


def traced(path: Path, root: Path) -> Walk:
    """The walk of `load(path)`, counted in the files under `root`."""
    from orbitview.io.loader import load

    walk, inside = Walk(), str(root) + "/"

    def profile(frame: FrameType, event: str, arg: Any) -> None:
        code = frame.f_code
        if event not in ("call", "return") or not code.co_filename.startswith(inside):
            return
        if code.co_name.startswith("<"):  # <listcomp>, <genexpr>, <lambda>, <module>
            return
        where = code.co_filename[len(inside) :]
        if event == "call":
            walk.stays[where, code.co_name] += 1
        elif frame.f_back is None or frame.f_back.f_code.co_filename != code.co_filename:
            walk.returns += 1

    threading.setprofile(profile)
    sys.setprofile(profile)
    try:
        load(path)
    finally:
        sys.setprofile(None)
        threading.setprofile(None)  # type: ignore[arg-type]
    return walk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[DATA / name for name in FILES])
    parser.add_argument("--verbose", action="store_true", help="list the files and functions")
    args = parser.parse_args()
    import orbitview
    from orbitview.io.loader import load

    root = Path(orbitview.__file__).resolve().parent
    print(f"orbitview from {root}")
    print(f"{'file':<20} {'stays':>6} {'files':>6} {'returns':>8}")
    for path in args.paths:
        load(path)  # the lazy imports, untraced
        walk = traced(path, root)
        stays = sum(walk.stays.values())
        print(f"{path.name:<20} {stays:>6} {len(walk.files):>6} {walk.returns:>8}")
        if args.verbose:
            for where in sorted(walk.files):
                print(f"    {where}: " + ", ".join(walk.functions_in(where)))


if __name__ == "__main__":
    main()
