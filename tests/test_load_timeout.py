"""Every load has a time limit (`--load-timeout`): a load that never ends is reported, the
stuck thread is left behind, and neither the window nor the process waits for it.

The hangs here are real: a thread blocked for good on an event nobody sets."""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

from commandline import orbitview
from orbitview.app.background import BackgroundWork, JobTimedOut
from orbitview.app.filelist import FileList

DATA = Path(__file__).parent / "data"


def wait_for(condition, work: BackgroundWork, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out waiting"
        work.collect()
        time.sleep(0.01)


def test_a_stuck_job_is_reported_and_the_jobs_after_it_still_run():
    work = BackgroundWork()
    never = threading.Event()
    outcomes: list[object] = []
    work.submit(never.wait, outcomes.append, outcomes.append, time_limit=0.2)
    work.submit(lambda: "next", outcomes.append, outcomes.append)
    wait_for(lambda: len(outcomes) == 2, work)
    assert isinstance(outcomes[0], JobTimedOut) and outcomes[0].seconds == 0.2
    assert outcomes[1] == "next"
    stuck = [t for t in threading.enumerate() if t.name == "orbitview-background"]
    assert all(t.daemon for t in stuck)  # none of them can keep the process alive
    work.shutdown()
    never.set()


def test_the_process_exits_although_a_load_thread_is_stuck():
    script = textwrap.dedent(
        """
        import threading
        from orbitview.errors import LoadError
        from orbitview.io.timelimit import within
        try:
            within(threading.Event().wait, 0.2, "stalled.stl")
        except LoadError as error:
            print(error)
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("stalled.stl: still loading after 0.2 s; gave up")


def test_the_window_file_list_reports_a_load_past_its_limit_and_loads_on(capsys):
    shown: list[object] = []
    work = BackgroundWork()
    files = FileList(35.0, lambda model, source: shown.append(source), work, load_timeout=1e-6)
    assert files.open([DATA / "bunny.ply"])
    wait_for(lambda: files.nothing_loaded, work)
    assert "bunny.ply: still loading after 1e-06 s; gave up" in capsys.readouterr().err
    files.load_timeout = 60.0
    files.open([DATA / "box.obj"])
    wait_for(lambda: shown, work)
    assert shown == [DATA / "box.obj"]
    work.shutdown()


def test_the_command_line_gives_up_on_a_load_past_its_limit(tmp_path):
    result = orbitview(
        str(DATA / "bunny.ply"), "--screenshot", str(tmp_path / "out.png"), "--load-timeout", "1e-6"
    )
    assert result.returncode == 2
    assert result.stderr.startswith("orbitview: error: ")
    assert "bunny.ply: still loading after 1e-06 s; gave up" in result.stderr
    assert "--load-timeout SECONDS, or 0 for none" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out.png").exists()


def test_a_batch_reports_each_load_past_its_limit_and_ends(tmp_path):
    for name in ("bunny.ply", "box.obj"):
        shutil.copy(DATA / name, tmp_path / name)
    result = orbitview(
        "render", str(tmp_path), "--out", str(tmp_path / "out"), "--views", "1",
        "--jobs", "1", "--load-timeout", "1e-6",
    )  # fmt: skip
    assert result.returncode == 2
    assert result.stderr.count("still loading after 1e-06 s; gave up") == 2
    assert "rendered 0 views of 0 meshes" in result.stderr


def test_no_limit_means_no_limit(tmp_path):
    result = orbitview(
        str(DATA / "box.obj"), "--screenshot", str(tmp_path / "out.png"), "--load-timeout", "0"
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out.png").stat().st_size > 0


def test_meanwhile_runs_on_the_calling_thread_while_the_load_runs():
    """The screenshot path makes its renderer while the file loads: the two must overlap
    (each here waits for the other to have started, so run one after the other they
    would both time out) and the renderer must be made on the calling thread."""
    from orbitview.io.timelimit import within

    load_started, renderer_made = threading.Event(), threading.Event()
    threads = {}

    def load() -> str:
        threads["load"] = threading.get_ident()
        load_started.set()
        assert renderer_made.wait(30), "the load ran alone"
        return "model"

    def make_renderer() -> None:
        threads["meanwhile"] = threading.get_ident()
        assert load_started.wait(30), "the load did not start first"
        renderer_made.set()

    assert within(load, 60.0, None, make_renderer) == "model"
    assert threads["meanwhile"] == threading.get_ident() != threads["load"]
