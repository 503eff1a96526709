"""URLs as `orbitview render` inputs and output folder (s3://, gs://, file://, ...), read
and written through fsspec where it is installed.

A mesh at a URL is copied into a local folder to be read (sidecars such as an OBJ's .mtl
are not fetched with it), a chunk at a time: within a time limit (--load-timeout), a size
limit (--max-download) and, over HTTP, limits on a server that stops answering; redirects
are followed within the URL's scheme only, a few times. The copy's folder is removed
however its use ends (an error, Ctrl-C, SIGTERM); one a killed worker leaves is removed by
`remove_downloads`. A view for an output URL is written into a local staging folder,
whole, then uploaded and removed: an object store has no rename, but one upload of a
finished file is all-or-nothing, so a file under its final name is complete there too.
"""

from __future__ import annotations

import contextlib
import glob
import os
import posixpath
import shutil
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from orbitview.errors import OrbitviewError

#: The most bytes one download may hold unless --max-download says otherwise.
DEFAULT_MAX_DOWNLOAD = 2 << 30
#: Seconds an HTTP server may take to accept a connection or to send the next bytes (its
#: headers included) before it is given up on as stalled; less if the time limit is less.
STALL_SECONDS = 30.0
#: Redirects followed (within the URL's scheme: http stays http, https https).
MAX_REDIRECTS = 5
#: The folders downloads go into: this, the process's id, a dash, a random part.
DOWNLOAD_PREFIX = "orbitview-in-"
_CHUNK = 1 << 20
_HTTP = ("http", "https")


def is_url(text: str | Path) -> bool:
    return "://" in str(text)


def filesystem(url: str, timeout: float | None = None) -> tuple[Any, str]:
    """(fsspec filesystem, path within it) of `url`; a clear error without fsspec or
    without the filesystem's own package (s3fs for s3://, gcsfs for gs://). Over HTTP,
    each request is limited to `timeout` seconds (None or 0: only the stall limits)."""
    try:
        import fsspec
    except ImportError:
        raise OrbitviewError(
            "URLs need fsspec, which is not installed",
            url,
            'pip install "orbitview[remote]" (and s3fs for s3://, gcsfs for gs://)',
        ) from None
    options: dict[str, Any] = {}
    if _scheme(url) in _HTTP:
        options = {
            "client_kwargs": _client_options(timeout),
            "max_redirects": MAX_REDIRECTS,
            "skip_instance_cache": True,  # its limits are this call's
        }
    try:
        return fsspec.core.url_to_fs(url, **options)
    except (ImportError, ValueError) as error:
        raise OrbitviewError(f"cannot open the URL: {error}", url) from None


def name_of(source: str | Path) -> PurePosixPath:
    """A source's path for naming its images: the URL's path, or the local path."""
    if is_url(source):
        return PurePosixPath(str(source).split("://", 1)[1])
    return PurePosixPath(Path(source).as_posix())


def expand(url: str, recursive: bool, formats: set[str], timeout: float | None = None) -> list[str]:
    """The mesh files a URL stands for: itself, the files a glob in it matches, or a
    folder's files with an extension in `formats` (its subfolders too if `recursive`).
    A URL named as a mesh file is itself, unlisted (an HTTP "listing" reads the whole
    body); a listing is limited as `filesystem` says."""
    fs, path = filesystem(url, timeout)
    if not glob.has_magic(path) and _extension(path) in formats:
        return [url]
    started = time.monotonic()
    try:
        if glob.has_magic(path):
            found = sorted(fs.glob(path))
        elif fs.isdir(path):
            found = sorted(
                p
                for p in fs.find(path, maxdepth=None if recursive else 1)
                if _extension(p) in formats
            )
        else:
            return [url]
    except Exception as error:
        raise _said(error, url, timeout, started, "cannot list the URL") from None
    return [fs.unstrip_protocol(p) for p in found]


@contextlib.contextmanager
def downloaded(
    url: str, timeout: float | None = None, max_bytes: int | None = DEFAULT_MAX_DOWNLOAD
) -> Iterator[Path]:
    """A local copy of the file at `url` (see `fetch`) in a folder of its own, removed
    when the block ends, however it ends."""
    folder = Path(tempfile.mkdtemp(prefix=f"{DOWNLOAD_PREFIX}{os.getpid()}-"))
    try:
        yield fetch(url, folder, timeout, max_bytes)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def remove_downloads(pid: int) -> None:
    """Remove what the process `pid` was downloading when it was killed (a worker past
    --timeout has no chance to)."""
    for folder in Path(tempfile.gettempdir()).glob(f"{DOWNLOAD_PREFIX}{pid}-*"):
        shutil.rmtree(folder, ignore_errors=True)


def fetch(
    url: str,
    folder: Path,
    timeout: float | None = None,
    max_bytes: int | None = DEFAULT_MAX_DOWNLOAD,
) -> Path:
    """A local copy of the file at `url`, in `folder`, under the URL's file name, read a
    chunk at a time: given up past `timeout` seconds in all or `max_bytes` bytes (None or
    0: no limit), or when an HTTP server stalls (see `STALL_SECONDS`)."""
    local = folder / posixpath.basename(url.split("://", 1)[1].split("?", 1)[0])
    limits = _Limits(url, time.monotonic(), timeout, max_bytes)
    try:
        with open(local, "wb") as out:
            if _scheme(url) in _HTTP:
                _run(_http_copy(url, out, limits))
            else:
                fs, path = filesystem(url)
                with fs.open(path, "rb") as remote:
                    while chunk := remote.read(_CHUNK):
                        limits.write(out, chunk)
    except Exception as error:
        raise _said(error, url, timeout, limits.started, "cannot download the URL") from None
    return local


@dataclass(frozen=True)
class _Limits:
    """One download's limits (seconds and bytes; None or 0: none), checked at each chunk."""

    url: str
    started: float
    timeout: float | None
    max_bytes: int | None

    def write(self, out: Any, chunk: bytes) -> None:
        """Write one chunk of the download to `out`, or refuse it past a limit."""
        if self.max_bytes and out.tell() + len(chunk) > self.max_bytes:
            raise OrbitviewError(
                f"holds more than {self.max_bytes:,} bytes (--max-download); gave up",
                self.url,
                "if the file is genuine, raise the limit with --max-download SIZE, e.g. 8G",
            )
        if self.timeout and time.monotonic() - self.started > self.timeout:
            raise _timed_out(self.url, self.timeout, self.started)
        out.write(chunk)


async def _http_copy(url: str, out: Any, limits: _Limits) -> None:
    """GET `url` into `out`: the stall and time limits are aiohttp's (and checked at each
    chunk, with the size limit)."""
    import aiohttp

    async with (
        aiohttp.ClientSession(**_client_options(limits.timeout)) as session,
        session.get(url, max_redirects=MAX_REDIRECTS) as response,
    ):
        if response.status == 404:
            raise FileNotFoundError(url)
        response.raise_for_status()
        async for chunk in response.content.iter_chunked(_CHUNK):
            limits.write(out, chunk)


def _run(coroutine: Any) -> None:
    """Run a download's coroutine on a loop of this thread's own: Ctrl-C or SIGTERM in
    the middle cancels it, its file and connection closed, before it is raised here."""
    import asyncio

    asyncio.run(coroutine)


def _client_options(timeout: float | None) -> dict[str, Any]:
    """aiohttp session settings: the time limits, and no redirect to another scheme."""
    import aiohttp

    stall = min(STALL_SECONDS, timeout) if timeout else STALL_SECONDS
    limits = aiohttp.ClientTimeout(total=timeout or None, sock_connect=stall, sock_read=stall)
    redirects = aiohttp.TraceConfig()
    redirects.on_request_redirect.append(_same_scheme)
    return {"timeout": limits, "trace_configs": [redirects]}


async def _same_scheme(_session: Any, _context: Any, params: Any) -> None:
    """Refuse a redirect to another scheme (https to http, http to file:///etc/passwd)."""
    from yarl import URL

    location = params.response.headers.get("Location", "")
    try:
        target = params.url.join(URL(location))
    except ValueError:
        target = None
    if target is None or target.scheme != params.url.scheme:
        raise OrbitviewError(
            f"redirected to {location!r}; not followed (only redirects within "
            f"{params.url.scheme}:// are)",
            str(params.url),
            "give the URL it should be read from",
        )


def _said(
    error: BaseException, url: str, timeout: float | None, started: float, doing: str
) -> OrbitviewError:
    """A failed request or copy as one line naming the URL."""
    if isinstance(error, FileNotFoundError) and isinstance(error.__cause__, Exception):
        error = error.__cause__  # fsspec's HTTP answer to any failure: the failure says more
    if isinstance(error, OrbitviewError):
        return error
    if isinstance(error, FileNotFoundError):
        return OrbitviewError("no such file", url, "check the URL")
    if isinstance(error, TimeoutError):
        return _timed_out(url, timeout, started)
    name = type(error).__name__
    if name == "TooManyRedirects":
        return OrbitviewError(
            f"redirected more than {MAX_REDIRECTS} times; gave up", url, "a redirect loop?"
        )
    if name.endswith("RedirectClientError"):  # a Location that is no http(s) URL
        return OrbitviewError(f"redirected to {error}; not followed", url)
    status = getattr(error, "status", None)
    if isinstance(status, int) and status >= 400:
        return OrbitviewError(f"the server answered {status} {getattr(error, 'message', '')}", url)
    reason = getattr(error, "strerror", None) or str(error) or name
    return OrbitviewError(f"{doing}: {reason}", url)


def _timed_out(url: str, timeout: float | None, started: float) -> OrbitviewError:
    """The time limit passed (the whole request's), or the server stalled (one wait)."""
    if timeout and time.monotonic() - started >= 0.99 * timeout:
        return OrbitviewError(
            f"still waiting after {timeout:g} s; gave up",
            url,
            "the server may be stalled; for a huge file raise the limit with "
            "--load-timeout SECONDS, or 0 for none",
        )
    stall = min(STALL_SECONDS, timeout) if timeout else STALL_SECONDS
    return OrbitviewError(
        f"the server sent nothing for {stall:g} s; gave up", url, "it may be down; try later"
    )


def _scheme(url: str) -> str:
    return url.split("://", 1)[0].lower() if "://" in url else ""


def _extension(path: str) -> str:
    return posixpath.splitext(path)[1].lower().lstrip(".")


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
