"""URLs as `orbitview render` inputs and output folder (s3://, gs://, file://, ...), read
and written through fsspec where it is installed.

A mesh at a URL is copied into a local folder to be read (sidecars such as an OBJ's .mtl
are not fetched with it). A view for an output URL is written into a local staging folder,
whole, then uploaded and removed: an object store has no rename, but one upload of a
finished file is all-or-nothing, so a file under its final name is complete there too.
"""

from __future__ import annotations

import contextlib
import glob
import posixpath
import shutil
import tempfile
from pathlib import Path, PurePosixPath
from typing import Any

from orbitview.errors import OrbitviewError


def is_url(text: str | Path) -> bool:
    return "://" in str(text)


def filesystem(url: str) -> tuple[Any, str]:
    """(fsspec filesystem, path within it) of `url`; a clear error without fsspec or
    without the filesystem's own package (s3fs for s3://, gcsfs for gs://)."""
    try:
        import fsspec
    except ImportError:
        raise OrbitviewError(
            "URLs need fsspec, which is not installed",
            url,
            'pip install "orbitview[remote]" (and s3fs for s3://, gcsfs for gs://)',
        ) from None
    try:
        return fsspec.core.url_to_fs(url)
    except (ImportError, ValueError) as error:
        raise OrbitviewError(f"cannot open the URL: {error}", url) from None


def name_of(source: str | Path) -> PurePosixPath:
    """A source's path for naming its images: the URL's path, or the local path."""
    if is_url(source):
        return PurePosixPath(str(source).split("://", 1)[1])
    return PurePosixPath(Path(source).as_posix())


def expand(url: str, recursive: bool, formats: set[str]) -> list[str]:
    """The mesh files a URL stands for: itself, the files a glob in it matches, or a
    folder's files with an extension in `formats` (its subfolders too if `recursive`)."""
    fs, path = filesystem(url)
    try:
        if glob.has_magic(path):
            found = sorted(fs.glob(path))
        elif fs.isdir(path):
            found = sorted(
                p
                for p in fs.find(path, maxdepth=None if recursive else 1)
                if posixpath.splitext(p)[1].lower().lstrip(".") in formats
            )
        else:
            return [url]
    except OSError as error:
        raise OrbitviewError(f"cannot list the URL: {error.strerror or error}", url) from None
    return [fs.unstrip_protocol(p) for p in found]


def fetch(url: str, folder: Path) -> Path:
    """A local copy of the file at `url`, in `folder`, under the URL's file name."""
    fs, path = filesystem(url)
    local = folder / posixpath.basename(path)
    try:
        fs.get_file(path, str(local))
    except FileNotFoundError:
        raise OrbitviewError("no such file", url, "check the URL") from None
    except OSError as error:
        raise OrbitviewError(f"cannot read the URL: {error.strerror or error}", url) from None
    return local


class OutputFolder:
    """An output URL: what is there already, and putting finished files there."""

    def __init__(self, url: str) -> None:
        self.url = url.rstrip("/")
        self.fs, self.path = filesystem(self.url)
        self.staging = Path(tempfile.mkdtemp(prefix="orbitview-out-"))

    def names(self) -> set[str]:
        """The files there, by their path relative to the folder."""
        try:
            found = self.fs.find(self.path)
        except FileNotFoundError:
            return set()
        base = self.path.rstrip("/") + "/"
        return {p[len(base) :] for p in found if p.startswith(base)}

    def fetch(self, name: str) -> None:
        """Copy the folder's file `name`, if it is there, into the staging folder."""
        with contextlib.suppress(FileNotFoundError):
            self.fs.get_file(f"{self.path}/{name}", str(self.staging / name))

    def close(self) -> None:
        """Remove the staging folder (every view in it has been uploaded)."""
        shutil.rmtree(self.staging, ignore_errors=True)

    def put(self, name: str) -> None:
        """Upload the staging folder's `name` there, keeping the local copy."""
        put(self.staging / name, self.url, name, keep=True)


def put(local: Path, url: str, name: str, keep: bool = False) -> None:
    """Upload a finished local file as `name` in the folder at `url`, then remove it
    (unless `keep`). On a local filesystem it is copied beside and renamed into place."""
    fs, path = filesystem(url)
    final = f"{path.rstrip('/')}/{name}"
    fs.makedirs(posixpath.dirname(final), exist_ok=True)
    if "file" in fs.protocol:
        partial = f"{posixpath.dirname(final)}/.{posixpath.basename(final)}.partial"
        fs.put_file(str(local), partial)
        fs.mv(partial, final)
    else:
        fs.put_file(str(local), final)
    if not keep:
        local.unlink(missing_ok=True)
