"""`orbitview render --ray [ADDRESS]`: the same jobs on a Ray cluster (the `ray` extra).

One actor per CPU of the cluster (or per --jobs), each holding one EGL context for all the
meshes it renders, one mesh at a time as a local worker process does (with the next one
already queued there), so the same rules hold: a mesh past --timeout is failed and its
actor replaced; an actor that dies (its node lost, its process killed) is replaced and its
meshes tried again, up to RETRIES times. Every node must see the input and output paths (a
shared filesystem) and have orbitview installed. Images are written by the actors, the
manifest by this process only, so the files are the same as a local run's, byte for byte.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
import time
from collections import Counter, deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from orbitview.dataset.config import LOCAL_RAY
from orbitview.dataset.extras import import_ray
from orbitview.dataset.jobs import Job, OnView, Result, render_job, timed_out
from orbitview.errors import OrbitviewError

#: Times a mesh is tried again after its actor died under it.
RETRIES = 2
#: Meshes sent to an actor ahead: the next is queued there while one renders, so an actor
#: never waits for the round trip to this process (small meshes render 1.4x as fast).
IN_FLIGHT = 2
_POLL_SECONDS = 0.1
#: How often the cluster is asked whether it still has a live node (seconds).
WATCH_SECONDS = 2.0
#: The signals this process handles itself, not Ray.
HELD_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class MeshRenderer:
    """A Ray actor: renders the jobs it is sent with its process's one renderer."""

    def render(self, job: Job) -> tuple[Result, list[tuple[dict[str, Any], bool]]]:
        views: list[tuple[dict[str, Any], bool]] = []
        result = render_job(job, lambda record, rendered: views.append((record, rendered)))
        return result, views


@dataclass
class _Slot:
    """One actor and the meshes sent to it, in order: the first is being rendered (since
    `started`), the others wait in the actor's queue, so it never waits for this process."""

    actor: Any
    calls: deque[tuple[Job, Any]] = field(default_factory=deque)  # (job, its result's ref)
    started: float = 0.0


def connect(ray: Any, address: str) -> bool:
    """Join the cluster at `address` (LOCAL_RAY: start one here); True if this call started
    Ray, so that the run ends it."""
    if ray.is_initialized():
        return False
    options: dict[str, Any] = {"logging_level": logging.WARNING}
    if address == LOCAL_RAY:
        options["include_dashboard"] = False
    else:
        options["address"] = address
    ours = {number: signal.getsignal(number) for number in HELD_SIGNALS}
    try:
        ray.init(**options)
    except Exception as error:  # ConnectionError, a timeout, a version mismatch, ...
        where = "start a local Ray" if address == LOCAL_RAY else f"connect to Ray at {address}"
        raise OrbitviewError(
            f"cannot {where}: {' '.join(str(error).split())}",
            hint="check the address (ray status on the head node shows it)",
        ) from None
    finally:
        # Ray puts in its own SIGTERM handling (a stack dump, another exit status):
        # this process's handlers are put back over it
        if threading.current_thread() is threading.main_thread():
            for number, handler in ours.items():
                if handler is not None:
                    signal.signal(number, handler)
    return True


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """SIGTERM and Ctrl-C that arrive during a Ray call are handled just after it: a
    handler that raises (the command line's, to end the run cleanly) would raise inside
    Ray's core, which makes of it a SystemExit(1) of its own."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    ours = {number: signal.getsignal(number) for number in HELD_SIGNALS}
    for number in ours:
        signal.signal(number, lambda number, _frame: caught.append(number))
    try:
        yield
    finally:
        for number, handler in ours.items():
            signal.signal(number, handler if handler is not None else signal.SIG_DFL)
        for number in caught[:1]:
            signal.raise_signal(number)  # to this process's own handler, now


class ClusterWatch:
    """Whether the cluster still has a node to render on, asked every WATCH_SECONDS. A
    node lost (its raylet killed, its machine gone) is marked dead by Ray within about
    half a minute, and its actors with it; their replacements would then wait for a node
    for ever, and the run with them."""

    def __init__(self, ray: Any) -> None:
        self.ray = ray
        self.asked = time.monotonic()
        self.had_nodes = self.live_nodes() > 0  # a cluster still scaling up is not lost

    def check(self) -> None:
        """Raise `OrbitviewError` if every node that could render is gone."""
        if time.monotonic() - self.asked < WATCH_SECONDS:
            return
        self.asked = time.monotonic()
        if self.live_nodes():
            self.had_nodes = True
        elif self.had_nodes:
            raise OrbitviewError(
                "the Ray cluster has no live node left to render on (a raylet or a "
                "machine was lost)",
                hint="the manifest keeps every view rendered; run the command again to "
                "resume once the cluster is back",
            )

    def live_nodes(self) -> int:
        try:
            nodes = self.ray.nodes()
        except Exception as error:  # the cluster's head (its GCS) is gone
            raise OrbitviewError(
                f"lost the Ray cluster: {first_words(error)}",
                hint="the manifest keeps every view rendered; run the command again to resume",
            ) from None
        return sum(bool(n.get("Alive") and n.get("Resources", {}).get("CPU")) for n in nodes)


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
    watch = ClusterWatch(ray)
    try:
        while True:
            watch.check()
            for slot in slots:
                while len(slot.calls) < IN_FLIGHT and pending and not stop.is_set():
                    if not slot.calls:
                        slot.started = time.monotonic()
                    job = pending.popleft()
                    slot.calls.append((job, slot.actor.render.remote(job)))
            heads = [slot.calls[0][1] for slot in slots if slot.calls]
            if not heads:
                break
            with signals_held():
                ready, _ = ray.wait(heads, num_returns=1, timeout=_POLL_SECONDS)
            for slot in slots:
                if slot.calls:
                    for job, result in _answers(ray, slot, slot.calls[0][1] in ready, timeout,
                                                deaths, pending, on_view):  # fmt: skip
                        yield job, result
                    if not slot.calls and slot.actor is None:
                        slot.actor = remote.remote()
    finally:
        for slot in slots:
            if slot.actor is not None:
                ray.kill(slot.actor)
        if started_here:
            ray.shutdown()


def _answers(
    ray: Any,
    slot: _Slot,
    ready: bool,
    timeout: float | None,
    deaths: Counter[int],
    pending: deque[Job],
    on_view: OnView,
) -> Iterator[tuple[Job, Result]]:
    """What one actor's first mesh came to, if it has: its result; or, if the actor died,
    its meshes sent again (each up to RETRIES times, then failed); or, past `timeout`, the
    mesh failed and the others sent again. A dead or stuck actor is dropped (slot.actor
    None) for a new one."""
    job, ref = slot.calls[0]
    if ready:
        try:
            with signals_held():
                result, views = ray.get(ref)
        except ray.exceptions.RayActorError as error:  # its process or node died
            lost = [job for job, _ in slot.calls]
            _drop(ray, slot)
            reason = first_words(error)
            for job in reversed(lost):
                deaths[id(job)] += 1
                if deaths[id(job)] <= RETRIES:
                    pending.appendleft(job)
                else:
                    yield job, Result(job.source, [], f"{job.source}: its Ray actor died: {reason}")
            return
        except ray.exceptions.RayError as error:
            result, views = Result(job.source, [], f"{job.source}: Ray: {first_words(error)}"), []
        slot.calls.popleft()
        slot.started = time.monotonic()  # the actor goes on with the next at once
        for record, rendered in views:
            on_view(record, rendered)
        yield job, result
    elif timeout and time.monotonic() - slot.started > timeout:
        for waiting, _ in reversed(list(slot.calls)[1:]):
            pending.appendleft(waiting)
        _drop(ray, slot)
        yield job, timed_out(job, timeout, "Ray actor")


def _drop(ray: Any, slot: _Slot) -> None:
    ray.kill(slot.actor)
    slot.actor = None
    slot.calls.clear()


def first_words(error: Exception) -> str:
    return " ".join(str(error).split())[:200]
