"""`render_dataset`: many views of many meshes into a folder, for datasets and thumbnails.

Each worker process keeps one EGL context and uploads each mesh once, then renders its
views, reporting each as it is written. A rerun renders only the views whose files are not
there yet (they are written whole or not at all), and OUT/manifest.jsonl records each view
as it comes back (see manifest.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from orbitview.dataset.batch import DatasetProgress, DatasetTally, run_jobs
from orbitview.dataset.config import DatasetConfig
from orbitview.dataset.jobs import Job
from orbitview.dataset.manifest import MANIFEST_NAME, Manifest
from orbitview.dataset.remote import OutputFolder, is_url
from orbitview.dataset.sources import find_sources, unique_labels
from orbitview.errors import OrbitviewError


def make_jobs(
    config: DatasetConfig, sources: list[Path | str], out: Path, out_url: str | None
) -> list[Job]:
    """One job per mesh file, carrying every option the worker needs."""
    return [
        Job(
            source,
            label,
            out,
            config.views,
            config.size,
            config.up,
            config.elevation,
            config.background,
            config.load_timeout,
            config.max_unpacked,
            max_download=config.max_download,
            standard_views=tuple(dict.fromkeys(config.standard_views)),  # in order, each once
            flat=config.flat,
            wireframe=config.wireframe,
            crease_deg=config.crease,
            depth=config.depth,
            mask=config.mask,
            out_url=out_url,
        )
        for source, label in zip(sources, unique_labels(sources), strict=False)
    ]


def plan_resume(
    jobs: list[Job],
    manifest: Manifest,
    force: bool,
    there: Callable[[Path], bool] = Path.is_file,
) -> tuple[list[Job], int]:
    """Mark in each job the views already there: a final-named PNG is complete (it is
    renamed into place whole), and one the manifest records too is left alone (one it
    does not is recorded, not drawn). With `force`, nothing is there. Returns the jobs
    with anything left to do, and how many views are already there."""
    if force:
        return jobs, 0
    recorded = manifest.recorded_views()
    todo, found = [], 0
    for job in jobs:
        skip, record_only = set(), set()
        for suffix in job.suffixes():
            path = job.image(suffix)
            if not all(there(output) for output in job.outputs(suffix)):
                continue
            key = (str(job.source), path.relative_to(job.out_dir).as_posix())
            (skip if key in recorded else record_only).add(suffix)
        found += len(skip) + len(record_only)
        if len(skip) < len(job.suffixes()):  # all there and recorded: not even loaded
            todo.append(replace(job, skip=frozenset(skip), record_only=frozenset(record_only)))
    return todo, found


def _output_folder(out: str | Path) -> tuple[Path, OutputFolder | None]:
    """Make the output folder; for a URL, a local staging folder holding its manifest,
    and the OutputFolder it stands for. Returns (the local folder, that or None)."""
    if is_url(out):
        output = OutputFolder(str(out))
        output.fetch(MANIFEST_NAME)
        return output.staging, output
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot make the output folder: {exc.strerror or exc}",
            folder,
            "give a folder that can be created or written",
        ) from None
    return folder, None


def _write_table(manifest: Manifest, path: Path) -> None:
    from orbitview.dataset.manifest import write_parquet

    try:
        write_parquet(manifest.records(), path)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot write the Parquet manifest: {exc.strerror or exc}", path
        ) from None


def render_dataset(config: DatasetConfig, progress: DatasetProgress | None = None) -> DatasetTally:
    """Render the views `config` asks for of every mesh it names, but those already in its
    output folder, telling `progress` (if given) of each view and failed file as it comes
    back. A file that fails is counted and recorded in the manifest, and the others are
    rendered (with `config.strict`, the run stops there); an input or output that cannot
    be used at all raises `OrbitviewError` before anything is rendered."""
    config.check()
    sources = find_sources(config)
    folder, output = _output_folder(config.out)
    try:
        manifest = Manifest(folder)
    except OSError as exc:
        raise OrbitviewError(
            f"cannot read the manifest: {exc.strerror or exc}", folder / MANIFEST_NAME
        ) from None
    exists = Path.is_file
    if output is not None:
        names = output.names()
        exists = lambda path: path.relative_to(folder).as_posix() in names  # noqa: E731
    out_url = None if output is None else output.url
    jobs, there = plan_resume(
        make_jobs(config, sources, folder, out_url), manifest, config.force, exists
    )
    redo = [
        (str(job.source), job.image(suffix).relative_to(job.out_dir).as_posix())
        for job in jobs
        for suffix in job.suffixes()
        if suffix not in job.skip and suffix not in job.record_only
    ]
    try:
        manifest.open(redo, retried=[str(job.source) for job in jobs])
    except OSError as exc:
        raise OrbitviewError(
            f"cannot write the manifest: {exc.strerror or exc}", manifest.path
        ) from None
    publish = None if output is None else lambda: output.put(MANIFEST_NAME)
    try:
        tally = run_jobs(
            jobs,
            config.jobs,
            config.strict,
            folder,
            manifest,
            config.timeout,
            config.ray,
            publish,
            progress,
        )
    finally:
        manifest.close()
        if output is not None:
            output.put(MANIFEST_NAME)
            output.close()
    if config.parquet is not None:
        _write_table(manifest, Path(config.parquet))
    tally.already_there = there
    tally.out = out_url or str(folder)
    return tally
