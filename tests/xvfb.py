"""Start and stop a private Xvfb server for the window tests, and small X helpers.

`Xvfb.start()` lets the server pick a free display number itself (`-displayfd`), then
polls `xdpyinfo` until the display answers. Every wait here is a poll with a generous
timeout: the test machines are slow, shared boxes.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from typing import TypeVar

SCREEN = "1600x1000x24"
START_TIMEOUT = 60.0

T = TypeVar("T")


def wait_for(condition: Callable[[], T], timeout: float, what: str, interval: float = 0.05) -> T:
    """Poll `condition` until it returns something truthy; fail after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    while True:
        result = condition()
        if result:
            return result
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")
        time.sleep(interval)


def missing_tools(*tools: str) -> list[str]:
    return [tool for tool in tools if shutil.which(tool) is None]


class Xvfb:
    """One Xvfb server; `display` is ':N'."""

    def __init__(self, screen: str = SCREEN) -> None:
        self.screen = screen
        self.process: subprocess.Popen | None = None
        self.log = None
        self.display = ""

    def start(self, timeout: float = START_TIMEOUT) -> Xvfb:
        read_fd, write_fd = os.pipe()
        # Its chatter goes to a file: an unread pipe could fill up and stall the server.
        self.log = tempfile.TemporaryFile()  # noqa: SIM115 - closed in stop()
        try:
            self.process = subprocess.Popen(
                [
                    "Xvfb",
                    "-displayfd",
                    str(write_fd),
                    "-screen",
                    "0",
                    self.screen,
                    "-nolisten",
                    "tcp",
                    "-noreset",
                ],
                pass_fds=(write_fd,),
                stdout=subprocess.DEVNULL,
                stderr=self.log,
            )
        finally:
            os.close(write_fd)
        number = b""
        os.set_blocking(read_fd, False)
        deadline = time.monotonic() + timeout
        try:
            while not number.endswith(b"\n"):
                if self.process.poll() is not None:
                    self.log.seek(0)
                    raise RuntimeError(f"Xvfb exited: {self.log.read().decode(errors='replace')}")
                if time.monotonic() > deadline:
                    raise TimeoutError("Xvfb did not report its display number")
                try:
                    chunk = os.read(read_fd, 64)
                except BlockingIOError:
                    time.sleep(0.05)
                    continue
                if not chunk:
                    time.sleep(0.05)
                number += chunk
        except BaseException:
            self.stop()
            raise
        finally:
            os.close(read_fd)
        self.display = f":{int(number.strip())}"
        try:
            wait_for(self._answers, timeout, f"Xvfb on {self.display} to answer")
        except BaseException:
            self.stop()
            raise
        return self

    def _answers(self) -> bool:
        result = subprocess.run(
            ["xdpyinfo", "-display", self.display],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            check=False,
        )
        return result.returncode == 0

    def env(self) -> dict[str, str]:
        env = dict(os.environ)
        env["DISPLAY"] = self.display
        env.pop("WAYLAND_DISPLAY", None)
        return env

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        self.process = None
        if self.log is not None:
            self.log.close()
            self.log = None
