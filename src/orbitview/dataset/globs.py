"""The files a glob matches (`scans/**/*.ply`), found as `glob.glob(recursive=True)`
finds them, but with each real folder walked once under a `**`.

Python's glob follows links to folders under `**` without remembering where it has been:
a link back up (`f/self -> .`, `f/s/up -> ..`) makes it list the same files again and
again, under ever longer names, until the names are too long (tens of thousands of
matches, and the same mesh rendered many times). Here links are still followed, but a
folder already walked (the same device and inode) is not walked again.
"""

from __future__ import annotations

import fnmatch
import glob
import os
from collections.abc import Iterator


def glob_files(pattern: str) -> list[str]:
    """The paths `pattern` matches, sorted: `*`, `?` and `[...]` within a name, `**` any
    number of folders (none included); names starting with a dot only where the pattern's
    part does, as glob's."""
    start = os.sep if pattern.startswith(os.sep) else ""
    parts = [part for part in pattern.split(os.sep) if part]
    return sorted(_matches(start, parts))


def _matches(folder: str, parts: list[str]) -> Iterator[str]:
    """The paths below `folder` that `parts` match, one part a level."""
    head, rest = parts[0], parts[1:]
    if head == "**":
        yield from _below(folder, rest)
        return
    if glob.has_magic(head):
        names = fnmatch.filter(_names(folder, hidden=head.startswith(".")), head)
    else:
        names = [head] if os.path.lexists(os.path.join(folder, head)) else []
    for name in names:
        path = os.path.join(folder, name)
        if not rest:
            yield path
        elif os.path.isdir(path):
            yield from _matches(path, rest)


def _below(folder: str, rest: list[str]) -> Iterator[str]:
    """`**`: what `rest` matches in `folder` and in every folder below it (links to
    folders followed), each real folder once; with no `rest`, everything below."""
    walked: set[tuple[int, int]] = set()
    waiting = [folder]
    if folder and not rest:  # as glob's: the folder itself, as 'folder/'
        yield os.path.join(folder, "")
    while waiting:
        current = waiting.pop()
        try:
            facts = os.stat(current or os.curdir)
        except OSError:  # gone, or a dangling link
            continue
        if (facts.st_dev, facts.st_ino) in walked:
            continue
        walked.add((facts.st_dev, facts.st_ino))
        names = _names(current, hidden=False)
        if rest:
            yield from _matches(current, rest)
        else:
            yield from (os.path.join(current, name) for name in names)
        waiting.extend(
            os.path.join(current, name)
            for name in reversed(names)
            if os.path.isdir(os.path.join(current, name))
        )


def _names(folder: str, hidden: bool) -> list[str]:
    """The names in `folder`, sorted (none if it cannot be listed); those starting with a
    dot only if `hidden`."""
    try:
        names = os.listdir(folder or os.curdir)
    except OSError:
        return []
    return sorted(name for name in names if hidden or not name.startswith("."))
