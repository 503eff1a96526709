"""Remote inputs that used to hang, fill the disk or crash (issue 32): an HTTP server on
127.0.0.1, in the test, that stalls before its headers or in its body, sends a body that
never ends, or redirects in a loop or to file:///etc/passwd. `orbitview render` runs in a
child process with $TMPDIR in the test's folder, so what a download leaves is seen."""

from __future__ import annotations

import http.server
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from xvfb import wait_for

pytest.importorskip(
    "fsspec", reason='the remote extra is not installed: pip install -e ".[remote]"'
)
pytest.importorskip(
    "aiohttp", reason='the remote extra is not installed: pip install -e ".[remote]"'
)

DATA = Path(__file__).parent / "data"
TIMEOUT = 120.0  # seconds for anything the program must do; the test boxes are slow
PROMPT = 10.0  # seconds within which a limit or a signal must end a download
CHUNK = b"\0" * 65536


class _Hostile(http.server.BaseHTTPRequestHandler):
    """GET /CASE/NAME: each case a way a server can misbehave."""

    released: threading.Event  # set at teardown: every stalled answer ends

    def do_GET(self) -> None:
        case = self.path.split("/")[1]
        if case == "stall":  # nothing at all, not even headers
            self.released.wait(TIMEOUT)
            return
        if case == "loop":
            self._redirect(self.path)
        elif case == "passwd":
            self._redirect("file:///etc/passwd")
        elif case == "https":
            self._redirect(f"https://127.0.0.1:{self.server.server_address[1]}/ok/teapot.stl")
        elif case == "ok":
            body = (DATA / "teapot.stl").read_bytes()
            self.send_response(200)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
        else:  # "endless" (as fast as it goes), "trickle" (slowly), "stuck" (then silent)
            self.send_response(200)
            self.end_headers()
            self._body(case)

    def _redirect(self, location: str) -> None:
        self.send_response(302)
        self.send_header("Location", location)
        self.send_header("Content-Length", "0")
        self.end_headers()

    def _body(self, case: str) -> None:
        try:
            while not self.released.is_set():
                self.wfile.write(CHUNK)
                if case == "stuck":
                    self.released.wait(TIMEOUT)
                elif case == "trickle":
                    time.sleep(0.01)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the client gave up: what is tested

    def log_message(self, *args: object) -> None:
        pass


@pytest.fixture()
def server() -> Iterator[str]:
    """The hostile server's base URL, http://127.0.0.1:PORT."""
    released = threading.Event()
    handler = type("Handler", (_Hostile,), {"released": released})
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    httpd.daemon_threads = True
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    released.set()
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture()
def tmpdir_env(tmp_path) -> dict[str, str]:
    """The environment of the child: its $TMPDIR in the test's folder."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    return {**os.environ, "TMPDIR": str(folder)}


def _render(env: dict[str, str], tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orbitview", "render", *args, "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        env=env,
        stdin=subprocess.DEVNULL,
    )


def _left(env: dict[str, str]) -> list[str]:
    """What the downloads left in $TMPDIR."""
    return sorted(p.name for p in Path(env["TMPDIR"]).iterdir())


def _errors(stderr: str) -> list[str]:
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    return [line for line in stderr.splitlines() if "error" in line]


def test_a_server_that_never_answers_is_given_up_on_within_the_load_timeout(
    server, tmpdir_env, tmp_path
):
    url = f"{server}/stall/part.stl"
    started = time.monotonic()
    result = _render(tmpdir_env, tmp_path, url, "--load-timeout", "3")
    took = time.monotonic() - started
    assert result.returncode == 2, result.stderr
    assert took < 3 + PROMPT + 20, f"took {took:.1f} s"  # start-up, then the 3 s
    (line,) = _errors(result.stderr)
    assert f"{url}: " in line and "gave up" in line
    assert _left(tmpdir_env) == []


def test_a_listing_that_never_answers_is_given_up_on(server, tmpdir_env, tmp_path):
    url = f"{server}/stall/meshes/"  # a folder: listed before anything is rendered
    started = time.monotonic()
    result = _render(tmpdir_env, tmp_path, url, "--timeout", "3")
    took = time.monotonic() - started
    assert result.returncode == 2, result.stderr
    assert took < 3 + PROMPT + 20, f"took {took:.1f} s"
    (line,) = _errors(result.stderr)
    assert line == (
        f"orbitview: error: {url}: still waiting after 3 s; gave up (the server may be "
        "stalled; for a huge file raise the limit with --load-timeout SECONDS, or 0 for none)"
    )


def test_a_body_that_stops_is_given_up_on(server, tmpdir_env, tmp_path):
    url = f"{server}/stuck/part.stl"
    result = _render(tmpdir_env, tmp_path, url, "--load-timeout", "3")
    assert result.returncode == 2, result.stderr
    (line,) = _errors(result.stderr)
    assert f"{url}: " in line and "gave up" in line
    assert _left(tmpdir_env) == []


def test_an_endless_body_stops_at_max_download(server, tmpdir_env, tmp_path):
    url = f"{server}/endless/part.stl"
    result = _render(tmpdir_env, tmp_path, url, "--max-download", "5M")
    assert result.returncode == 2, result.stderr
    (line,) = _errors(result.stderr)
    assert line == (
        f"orbitview: error: {url}: holds more than 5,242,880 bytes (--max-download); gave up "
        "(if the file is genuine, raise the limit with --max-download SIZE, e.g. 8G)"
    )
    assert _left(tmpdir_env) == []


def test_an_endless_body_stops_at_the_load_timeout(server, tmpdir_env, tmp_path):
    url = f"{server}/trickle/part.stl"
    result = _render(tmpdir_env, tmp_path, url, "--load-timeout", "2", "--max-download", "0")
    assert result.returncode == 2, result.stderr
    (line,) = _errors(result.stderr)
    assert f"{url}: still waiting after 2 s; gave up" in line
    assert _left(tmpdir_env) == []


@pytest.mark.parametrize(
    "case, said",
    [
        ("loop", "redirected more than 5 times; gave up (a redirect loop?)"),
        ("passwd", "redirected to 'file:///etc/passwd'; not followed (only redirects within"),
        ("https", "/ok/teapot.stl'; not followed (only redirects within http:// are)"),
    ],
)
@pytest.mark.parametrize("where", ["part.stl", "folder/"])  # a file, a listing
def test_a_redirect_loop_or_to_another_scheme_is_one_line(
    server, tmpdir_env, tmp_path, case, said, where
):
    url = f"{server}/{case}/{where}"
    result = _render(tmpdir_env, tmp_path, url)
    assert result.returncode == 2, result.stderr
    (line,) = _errors(result.stderr)
    assert line.startswith(f"orbitview: error: {url}: ") and said in line, line
    assert _left(tmpdir_env) == []


def test_a_file_at_a_url_still_renders(server, tmpdir_env, tmp_path):
    result = _render(tmpdir_env, tmp_path, f"{server}/ok/teapot.stl", "--views", "1")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "teapot_000.png").is_file()
    assert _left(tmpdir_env) == []


def _downloading(env: dict[str, str], child: subprocess.Popen, count: int = 1) -> None:
    """Until `count` downloads are under way in $TMPDIR."""

    def under_way() -> bool:
        assert child.poll() is None, child.stderr.read() if child.stderr else ""
        copies = list(Path(env["TMPDIR"]).glob("orbitview-in-*/*.stl"))
        return len([copy for copy in copies if copy.stat().st_size > 0]) >= count

    wait_for(under_way, TIMEOUT, "the downloads to start", interval=0.05)


@pytest.mark.parametrize(
    "how, status, jobs",
    [
        (signal.SIGTERM, 143, 1),
        (signal.SIGINT, 130, 1),
        (signal.SIGTERM, 143, 2),  # two worker processes, killed mid-download
        (signal.SIGINT, 130, 2),
    ],
)
def test_a_signal_during_a_download_leaves_nothing_behind(
    server, tmpdir_env, tmp_path, how, status, jobs
):
    urls = [f"{server}/trickle/part{k}.stl" for k in range(jobs)]
    command = [sys.executable, "-m", "orbitview", "render", *urls, "--jobs", str(jobs)]
    child = subprocess.Popen(
        [*command, "--max-download", "0", "--out", str(tmp_path / "out")],
        env=tmpdir_env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _downloading(tmpdir_env, child, jobs)
        sent = time.monotonic()
        child.send_signal(how)
        _, err = child.communicate(timeout=TIMEOUT)
        took = time.monotonic() - sent
    finally:
        child.kill()
    assert child.returncode == status, err
    assert took < PROMPT, f"exited {took:.1f} s after the signal"
    assert "Traceback" not in err
    assert _left(tmpdir_env) == []


def test_a_worker_killed_by_timeout_leaves_no_partial_download(server, tmpdir_env, tmp_path):
    url = f"{server}/trickle/part.stl"
    result = _render(
        tmpdir_env, tmp_path, url, "--timeout", "2", "--load-timeout", "0", "--max-download", "0"
    )
    assert result.returncode == 2, result.stderr
    assert "still rendering after 2 s; gave up (--timeout)" in result.stderr
    assert _left(tmpdir_env) == []


def test_max_download_holds_for_every_filesystem(tmp_path):
    from orbitview.dataset.remote import downloaded
    from orbitview.errors import OrbitviewError

    big = tmp_path / "big.stl"
    big.write_bytes(bytes(3 << 20))
    too_big = pytest.raises(OrbitviewError, match=r"holds more than 1,048,576 bytes")
    with too_big, downloaded(f"file://{big}", max_bytes=1 << 20):
        pass
    with downloaded(f"file://{big}", max_bytes=4 << 20) as copy:
        assert copy.read_bytes() == big.read_bytes() and copy.name == "big.stl"
        folder = copy.parent
    assert not folder.exists()  # removed with the block
    assert not list(Path(tempfile.gettempdir()).glob(f"orbitview-in-{os.getpid()}-*"))
