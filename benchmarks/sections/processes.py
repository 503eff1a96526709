"""Timing child processes: one run's seconds and peak memory, commands taking turns, and
the virtual screen the window sections draw on."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")


def timed_run(command: list[str]) -> tuple[float, float, bool]:
    """(seconds, peak RSS MiB, ok) of one process, from start to exit."""
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    elapsed = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        sys.stderr.write(process.stderr.read().decode(errors="replace")[-400:])
    return elapsed, usage.ru_maxrss / 1024.0, process.returncode == 0


def take_turns(
    commands: dict[str, list[str]], runs: int, run_one: Callable[[list[str]], T]
) -> dict[str, list[T]]:
    """`run_one(command)` `runs` times for each command, the commands taking turns run by
    run (in alternating order), so that a machine that slows down or warms up during the
    benchmark weighs on all of them alike."""
    results: dict[str, list[T]] = {name: [] for name in commands}
    names = list(commands)
    for run in range(runs):
        for name in names if run % 2 == 0 else names[::-1]:
            results[name].append(run_one(commands[name]))
    return results


def interleaved_runs(
    commands: dict[str, list[str]],
    runs: int,
) -> dict[str, tuple[float, float] | None]:
    """Median seconds and peak MiB of each command, taking turns (`take_turns`)."""
    results = take_turns(commands, runs, timed_run)
    summary: dict[str, tuple[float, float] | None] = {}
    for name, values in results.items():
        ok = all(good for _, _, good in values)
        summary[name] = (
            (statistics.median(v[0] for v in values), max(v[1] for v in values)) if ok else None
        )
    return summary


def script(tmp: Path, name: str, text: str) -> str:
    path = tmp / name
    path.write_text(text)
    return str(path)


def start_xvfb(display: str) -> tuple[subprocess.Popen, dict]:
    """A virtual screen for the window benchmarks, and the environment that uses it."""
    xvfb = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", "1600x1000x24"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return xvfb, {**os.environ, "DISPLAY": display}
