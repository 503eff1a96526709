"""`orbitview render --ray` on a real local Ray (started by the run, two CPUs' worth of
actors): the same images, byte for byte, and the same manifest as the local path, on a small
dataset with bad files in it; a Ray actor killed mid-run is replaced and the job completes.

Skipped only when the `ray` extra is not installed (.ci/run installs it)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from test_render_workers import slow_mesh, wait_for

pytest.importorskip("ray", reason='the ray extra is not installed: pip install -e ".[ray]"')

DATA = Path(__file__).parent / "data"
WAIT = 240  # a local Ray takes seconds to start on a loaded 2-core machine


def dataset(folder: Path) -> Path:
    folder.mkdir()
    for name in ("bunny.ply", "fandisk.obj", "teapot.stl", "malformed.obj"):
        shutil.copy(DATA / name, folder / name)
    (folder / "empty.stl").write_bytes(b"")
    return folder


def run(*args: object) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "orbitview", "render", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=WAIT)


def records(out: Path) -> dict[tuple[str, str], dict]:
    """The manifest's lines by (type, image or mesh), their render times left out."""
    found = {}
    for line in (out / "manifest.jsonl").read_text().splitlines():
        record = json.loads(line)
        record.pop("seconds", None)
        found[record["type"], record.get("image", record["mesh"])] = record
    return found


@pytest.mark.egl
def test_ray_writes_the_same_images_and_manifest_as_the_local_path(tmp_path):
    meshes = dataset(tmp_path / "m")
    options = ("--views", "3", "--size", "96x64")
    local = run(meshes, *options, "--out", tmp_path / "local")
    on_ray = run(meshes, *options, "--out", tmp_path / "ray", "--ray")
    assert local.returncode == on_ray.returncode == 2, on_ray.stderr
    assert "Traceback" not in on_ray.stderr
    summary = on_ray.stderr.strip().splitlines()[-1]
    assert summary == (
        f"orbitview: rendered 9 views of 3 meshes into {tmp_path / 'ray'}; "
        "2 files skipped (6 views failed)"
    )
    pngs = sorted(p.name for p in (tmp_path / "local").glob("*.png"))
    assert len(pngs) == 9
    assert sorted(p.name for p in (tmp_path / "ray").glob("*.png")) == pngs
    for name in pngs:
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert records(tmp_path / "ray") == records(tmp_path / "local")
    failed = {mesh for kind, mesh in records(tmp_path / "ray") if kind == "failure"}
    assert {Path(m).name for m in failed} == {"malformed.obj", "empty.stl"}

    # a job started locally finishes on Ray: only the missing views are rendered there
    for name in ("bunny_001.png", "teapot_002.png"):
        (tmp_path / "local" / name).unlink()
    finish = run(meshes, *options, "--out", tmp_path / "local", "--ray")
    assert (
        finish.stderr.strip()
        .splitlines()[-1]
        .startswith(
            f"orbitview: rendered 2 views of 2 meshes into {tmp_path / 'local'}; "
            "7 views already there"
        )
    )
    for name in pngs:
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert records(tmp_path / "local") == records(tmp_path / "ray")


def actor_processes() -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if (entry / "cmdline").read_bytes().startswith(b"ray::MeshRenderer"):
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@pytest.mark.egl
def test_a_ray_actor_killed_mid_run_is_replaced_and_the_job_completes(tmp_path):
    meshes = tmp_path / "m"
    meshes.mkdir()
    for k in range(6):
        slow_mesh(meshes / f"slow{k}.stl", 4_000)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "orbitview", "render", str(meshes), "--views", "12",
               "--size", "256x256", "--out", str(out), "--ray"]  # fmt: skip
    job = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        manifest = out / "manifest.jsonl"
        # one mesh back: both actors are busy with the next ones
        wait_for(
            lambda: manifest.exists() and manifest.read_text().count("\n") >= 12,
            "first mesh back from Ray",
            job,
            WAIT,
        )
        victims = actor_processes()
        assert victims, "no Ray actor process found"
        os.kill(victims[0], signal.SIGKILL)
        _, stderr = job.communicate(timeout=WAIT)
    finally:
        job.kill()
    assert job.returncode == 0, stderr
    assert stderr.strip().splitlines()[-1] == (
        f"orbitview: rendered 72 views of 6 meshes into {out}"
    )
    assert len(list(out.glob("*.png"))) == 72
    images = [r["image"] for r in map(json.loads, manifest.read_text().splitlines())]
    assert sorted(images) == sorted(p.name for p in out.glob("*.png"))  # each view once


@pytest.mark.egl
def test_ray_gives_up_on_a_mesh_past_the_timeout_and_renders_the_rest(tmp_path):
    meshes = tmp_path / "m"
    meshes.mkdir()
    slow_mesh(meshes / "a_slow.stl")
    shutil.copy(DATA / "teapot.stl", meshes / "b_teapot.stl")
    result = run(
        meshes, "--views", "40", "--size", "256x256", "--jobs", "1", "--timeout", "20",
        "--out", tmp_path / "out", "--ray",
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert "a_slow.stl: still rendering after 20 s; gave up (--timeout)" in result.stderr
    assert len(list((tmp_path / "out").glob("b_teapot_*.png"))) == 40
