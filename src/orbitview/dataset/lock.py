"""One `orbitview render` at a time in an output folder: a lock taken on a file in it.

Two runs writing one folder would record views twice, rename each other's files away and
leave a manifest that no rerun puts right; the second run is refused instead, naming the
process that holds the folder. The lock is `flock`'s: the system drops it when its holder
ends, however it ends (SIGKILL included), so a killed run never leaves the folder locked.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from orbitview.errors import OrbitviewError

#: The lock file, hidden in the output folder while a run writes it.
LOCK_NAME = ".orbitview-render.lock"
#: A new file or the one there, never a link planted under its name.
_OPEN = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC


@contextlib.contextmanager
def folder_locked(folder: Path) -> Iterator[None]:
    """Hold the output folder's lock for the block, or raise `OrbitviewError` saying who
    holds it. The lock file holds the holder's process id, and goes with the lock."""
    path = folder / LOCK_NAME
    descriptor = _take(path)
    try:
        with contextlib.suppress(OSError):  # only the message needs it (a full disk)
            os.ftruncate(descriptor, 0)
            os.pwrite(descriptor, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        with contextlib.suppress(OSError):
            path.unlink()  # still locked: a run that opened it meanwhile tries again
        os.close(descriptor)


def _take(path: Path) -> int:
    """The lock file's descriptor, locked; the file is the one under the name (a run
    that ended between our open and our lock removed the one we had opened)."""
    while True:
        try:
            descriptor = os.open(path, _OPEN, 0o644)
        except OSError as error:
            raise OrbitviewError(
                f"cannot lock the output folder: {_reason(error)}",
                path,
                "give a folder this user can write to",
            ) from None
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(descriptor)
            os.close(descriptor)
            raise OrbitviewError(
                f"another orbitview render{holder} is writing into this folder",
                path.parent,
                "wait for it to end, or give another --out",
            ) from None
        try:
            same = os.path.samestat(os.fstat(descriptor), os.stat(path, follow_symlinks=False))
        except FileNotFoundError:
            same = False
        if same:
            return descriptor
        os.close(descriptor)


def _holder(descriptor: int) -> str:
    """' (process 1234)', the holder's id as its lock file says, or '' if it says none."""
    try:
        text = os.pread(descriptor, 32, 0).decode("ascii").strip()
    except (OSError, UnicodeDecodeError):
        return ""
    return f" (process {text})" if text.isdigit() else ""


def _reason(error: OSError) -> str:
    if error.errno == errno.ELOOP:
        return "a symbolic link is in the way of its lock file"
    return error.strerror or str(error)
