"""`orbitview render --ray [ADDRESS]`: the same jobs on a Ray cluster (the `ray` extra).

One actor per CPU of the cluster (or per --jobs), each holding one EGL context for all the
meshes it renders, handed one mesh at a time as the local worker processes are, so the
same rules hold: a mesh past --timeout is failed and its actor replaced; an actor that dies
(its node lost, its process killed) is replaced and its mesh tried again, up to
RETRIES times. Every node must see the input and output paths (a shared filesystem) and
have orbitview installed. Images are written by the actors, the manifest by this process
only, so the files are the same as a local run's, byte for byte.
"""

from __future__ import annotations

import logging
import re
import threading
import time
from collections import Counter, deque
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from orbitview.cli.jobs import Job, OnView, Result, render_job
from orbitview.errors import OrbitviewError

#: `--ray` with no address: start a local Ray for the run, ended with it.
LOCAL = "local"
#: What --ray takes as an address rather than as a mesh path after it.
ADDRESS_PATTERN = re.compile(r"auto|local|ray://\S+|[\w.-]+:\d+")
#: Times a mesh is tried again after its actor died under it.
RETRIES = 2
_POLL_SECONDS = 0.1


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise OrbitviewError(
            "--ray needs Ray, which is not installed",
            hint='pip install "orbitview[ray]"',
        ) from None
    return ray


class MeshRenderer:
    """A Ray actor: renders the jobs it is sent with its process's one renderer."""

    def render(self, job: Job) -> tuple[Result, list[tuple[dict[str, Any], bool]]]:
        views: list[tuple[dict[str, Any], bool]] = []
        result = render_job(job, lambda record, rendered: views.append((record, rendered)))
        return result, views


@dataclass
class _Slot:
    actor: Any
    job: Job | None = None
    ref: Any = None
    started: float = 0.0


def connect(ray: Any, address: str) -> bool:
    """Join the cluster at `address` (LOCAL: start one here); True if this call started
    Ray, so that the run ends it."""
    if ray.is_initialized():
        return False
    options: dict[str, Any] = {"logging_level": logging.WARNING}
    if address == LOCAL:
        options["include_dashboard"] = False
    else:
        options["address"] = address
    try:
        ray.init(**options)
    except Exception as error:  # ConnectionError, a timeout, a version mismatch, ...
        where = "start a local Ray" if address == LOCAL else f"connect to Ray at {address}"
        raise OrbitviewError(
            f"cannot {where}: {' '.join(str(error).split())}",
            hint="check the address (ray status on the head node shows it)",
        ) from None
    return True


def run_on_ray(
    jobs: list[Job],
    address: str,
    actors: int | None,
    on_view: OnView,
    stop: threading.Event,
    timeout: float | None = None,
) -> Iterator[tuple[Job, Result]]:
    """Each job's result as it comes back from the cluster's actors; `on_view` gets each
    view of a mesh when the mesh comes back. Once `stop` is set no new job is handed out."""
    ray = import_ray()
    started_here = connect(ray, address)
    remote = ray.remote(num_cpus=1)(MeshRenderer)
    count = actors or int(ray.cluster_resources().get("CPU", 1))
    slots = [_Slot(remote.remote()) for _ in range(max(1, min(count, len(jobs))))]
    pending, deaths = deque(jobs), Counter[int]()
    try:
        while True:
            for slot in slots:
                if slot.job is None and pending and not stop.is_set():
                    slot.job = pending.popleft()
                    slot.ref = slot.actor.render.remote(slot.job)
                    slot.started = time.monotonic()
            busy = [slot for slot in slots if slot.job is not None]
            if not busy:
                break
            ready, _ = ray.wait([slot.ref for slot in busy], num_returns=1, timeout=_POLL_SECONDS)
            for slot in busy:
                outcome = _outcome(ray, slot, slot.ref in ready, timeout, deaths, pending)
                if outcome is None:
                    continue
                job, result, views, replace = outcome
                slot.job = slot.ref = None
                if replace:
                    ray.kill(slot.actor)
                    slot.actor = remote.remote()
                for record, rendered in views:
                    on_view(record, rendered)
                if result is not None:
                    yield job, result
    finally:
        for slot in slots:
            ray.kill(slot.actor)
        if started_here:
            ray.shutdown()


def _outcome(
    ray: Any,
    slot: _Slot,
    readable: bool,
    timeout: float | None,
    deaths: Counter[int],
    pending: deque[Job],
) -> tuple[Job, Result | None, list, bool] | None:
    """What one busy actor has to say: None while its mesh goes on, else (job, result or
    None for a mesh sent again, its views, whether the actor must be replaced)."""
    job = slot.job
    assert job is not None
    if readable:
        try:
            result, views = ray.get(slot.ref)
        except ray.exceptions.RayActorError as error:  # the actor's process or node died
            deaths[id(job)] += 1
            if deaths[id(job)] <= RETRIES:
                pending.appendleft(job)
                return job, None, [], True
            reason = " ".join(str(error).split())[:200]
            return (
                job,
                Result(job.source, [], f"{job.source}: its Ray actor died: {reason}"),
                [],
                True,
            )
        except ray.exceptions.RayError as error:
            reason = " ".join(str(error).split())[:200]
            return job, Result(job.source, [], f"{job.source}: Ray: {reason}"), [], True
        return job, result, views, False
    if timeout and time.monotonic() - slot.started > timeout:
        error = (
            f"{job.source}: still rendering after {timeout:g} s; gave up (--timeout); "
            "its Ray actor was replaced"
        )
        return job, Result(job.source, [], error), [], True
    return None
