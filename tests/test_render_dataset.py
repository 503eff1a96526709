"""`orbitview render` for datasets, through real subprocesses and real EGL renders: --from
lists, resuming an interrupted run, --force, and OUT/manifest.jsonl."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from commandline import orbitview
from orbitview.camera.camera import Camera

DATA = Path(__file__).parent / "data"
TIMEOUT = 300
MESHES = ("bunny.ply", "fandisk.obj", "teapot.stl")


def three_meshes(folder: Path) -> Path:
    folder.mkdir()
    for name in MESHES:
        shutil.copy(DATA / name, folder / name)
    return folder


def summary(result: subprocess.CompletedProcess) -> str:
    return result.stderr.strip().splitlines()[-1]


def manifest(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]


def stamps(out: Path) -> dict[str, tuple[int, int]]:
    """Each PNG's (inode, mtime in ns): a file rewritten, even in place, changes one."""
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("*.png")}


def render(meshes: object, out: object, *options: object) -> subprocess.CompletedProcess:
    return orbitview("render", meshes, "--views", "2", "--size", "48x48", "--out", out, *options)


@pytest.mark.egl
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_rerun_renders_only_the_missing_views_and_force_renders_all(tmp_path, jobs):
    meshes, out = three_meshes(tmp_path / "m"), tmp_path / "out"
    first = render(meshes, out, "--jobs", jobs)
    assert first.returncode == 0, first.stderr
    assert summary(first) == f"orbitview: rendered 6 views of 3 meshes into {out}"
    before = stamps(out)
    assert len(before) == 6

    (out / "fandisk_001.png").unlink()
    second = render(meshes, out, "--jobs", jobs)
    assert second.returncode == 0, second.stderr
    assert summary(second) == (
        f"orbitview: rendered 1 view of 1 mesh into {out}; 5 views already there"
    )
    after = stamps(out)
    assert set(after) == set(before)
    assert {n: s for n, s in after.items() if n != "fandisk_001.png"} == {
        n: s for n, s in before.items() if n != "fandisk_001.png"
    }
    records = manifest(out)
    assert len(records) == 6  # the deleted view's old line was replaced, not repeated
    assert sorted(r["image"] for r in records) == sorted(before)

    nothing = render(meshes, out, "--jobs", jobs)
    assert nothing.returncode == 0, nothing.stderr
    assert summary(nothing) == (
        f"orbitview: rendered 0 views of 0 meshes into {out}; 6 views already there"
    )
    assert stamps(out) == after and len(manifest(out)) == 6

    forced = render(meshes, out, "--jobs", jobs, "--force")
    assert forced.returncode == 0, forced.stderr
    assert summary(forced) == f"orbitview: rendered 6 views of 3 meshes into {out}"
    rewritten = stamps(out)
    assert all(rewritten[name] != after[name] for name in after)
    assert len(manifest(out)) == 6


@pytest.mark.egl
def test_a_mesh_whose_views_are_all_there_is_not_even_loaded(tmp_path):
    """Its file is replaced by garbage after the first run: the rerun never reads it."""
    meshes, out = three_meshes(tmp_path / "m"), tmp_path / "out"
    assert render(meshes, out).returncode == 0
    (meshes / "teapot.stl").write_bytes(b"not a mesh at all")
    (out / "bunny_000.png").unlink()
    again = render(meshes, out)
    assert again.returncode == 0, again.stderr
    assert summary(again) == (
        f"orbitview: rendered 1 view of 1 mesh into {out}; 5 views already there"
    )


@pytest.mark.egl
def test_the_manifest_records_every_view_and_each_failed_file(tmp_path):
    meshes, out = three_meshes(tmp_path / "m"), tmp_path / "out"
    (meshes / "empty.stl").write_bytes(b"")
    (meshes / "garbage.obj").write_text("this is not\nan obj file\n")
    result = orbitview(
        "render", meshes, "--views", "2", "--size", "64x48", "--jobs", "2", "--out", out
    )
    assert result.returncode == 2, result.stderr
    assert summary(result) == (
        f"orbitview: rendered 6 views of 3 meshes into {out}; 2 files skipped (4 views failed)"
    )
    records = manifest(out)
    views = [r for r in records if r["type"] == "view"]
    failures = [r for r in records if r["type"] == "failure"]
    assert len(records) == len(views) + len(failures)
    assert sorted(r["mesh"] for r in failures) == [
        str(meshes / "empty.stl"),
        str(meshes / "garbage.obj"),
    ]
    assert all(r["error"] and "\n" not in r["error"] for r in failures)
    assert len(views) == 6
    assert {(r["mesh"], r["view"]) for r in views} == {
        (str(meshes / name), k) for name in MESHES for k in (0, 1)
    }
    for record in views:
        assert (out / record["image"]).is_file()
        digest = hashlib.sha256(Path(record["mesh"]).read_bytes()).hexdigest()
        assert record["sha256"] == digest
        assert record["size"] == [64, 48] and record["seconds"] > 0
        camera = Camera.from_dict(record["camera"])
        expected = np.array(camera.view_matrix().to_list()).T  # glm stores columns
        view = np.array(record["view_matrix"])
        assert view.shape == (4, 4) and np.allclose(view, expected, atol=1e-6)
        assert np.allclose(view[3], [0, 0, 0, 1])  # rows, not columns
        projection = np.array(record["projection_matrix"])
        assert projection.shape == (4, 4) and np.allclose(projection[3], [0, 0, -1, 0])
        # the near and far planes the renderer used bracket the target (the model's centre)
        a, b = projection[2, 2], projection[2, 3]
        near, far = b / (a - 1), b / (a + 1)
        assert 0 < near < camera.distance < far
        assert np.isclose(projection[1, 1] / projection[0, 0], 64 / 48)

    again = orbitview(
        "render", meshes, "--views", "2", "--size", "64x48", "--jobs", "2", "--out", out
    )
    assert again.returncode == 2
    assert "6 views already there" in summary(again)
    # no view twice, and each failure once (tried again: its old line replaced)
    assert sorted(map(json.dumps, manifest(out))) == sorted(map(json.dumps, records))


@pytest.mark.egl
def test_views_there_but_missing_from_the_manifest_are_recorded_not_drawn(tmp_path):
    meshes, out = three_meshes(tmp_path / "m"), tmp_path / "out"
    assert render(meshes, out).returncode == 0
    first = sorted(manifest(out), key=lambda r: r["image"])
    before = stamps(out)
    (out / "manifest.jsonl").unlink()
    again = render(meshes, out)
    assert again.returncode == 0, again.stderr
    assert "6 views already there" in summary(again)
    assert stamps(out) == before
    second = sorted(manifest(out), key=lambda r: r["image"])
    assert [r["seconds"] for r in second] == [None] * 6
    for old, new in zip(first, second, strict=True):
        assert {k: v for k, v in old.items() if k != "seconds"} == {
            k: v for k, v in new.items() if k != "seconds"
        }


@pytest.mark.egl
def test_from_reads_a_list_skipping_blank_lines_and_comments(tmp_path):
    three_meshes(tmp_path / "m")
    listing = "# the index\n\nm/bunny.ply\n   \n# m/fandisk.obj\nm/teapot.stl\n"
    (tmp_path / "index.txt").write_text(listing)
    out = tmp_path / "out"
    result = orbitview(
        "render", "--from", "index.txt", "--views", "1", "--size", "32x32", "--out", out,
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.glob("*.png")) == ["bunny_000.png", "teapot_000.png"]
    assert sorted(r["mesh"] for r in manifest(out)) == ["m/bunny.ply", "m/teapot.stl"]

    piped = orbitview(
        "render", "m/fandisk.obj", "--from", "-", "--views", "1", "--size", "32x32",
        "--out", tmp_path / "piped", cwd=tmp_path, stdin="m/bunny.ply\nm/teapot.stl\n",
    )  # fmt: skip
    assert piped.returncode == 0, piped.stderr
    assert summary(piped).startswith("orbitview: rendered 3 views of 3 meshes")


def test_from_a_missing_list_or_no_inputs_at_all_is_one_line_and_exit_2(tmp_path):
    missing = orbitview("render", "--from", tmp_path / "nope.txt", "--out", tmp_path / "o")
    assert missing.returncode == 2
    assert missing.stderr.strip().startswith("orbitview: error: ")
    assert "nope.txt" in missing.stderr and "Traceback" not in missing.stderr
    none = orbitview("render", "--out", tmp_path / "o")
    assert none.returncode == 2
    assert "give mesh files or folders to render, or --from LIST" in none.stderr
    empty = orbitview("render", "--from", "-", "--out", tmp_path / "o", stdin="# nothing\n")
    assert empty.returncode == 2 and "no mesh files found" in empty.stderr


def test_a_path_that_does_not_exist_is_an_error_before_any_work(tmp_path):
    """As a glob that matches nothing: no bar, no output folder, no "1 file skipped"."""
    shutil.copy(DATA / "teapot.stl", tmp_path / "teapot.stl")
    for inputs, stdin in ((["missing_dir"], None), (["teapot.stl", "--from", "-"], "gone.ply\n")):
        result = orbitview("render", *inputs, "--out", "t", cwd=tmp_path, stdin=stdin)
        assert result.returncode == 2, result.stderr
        name = inputs[0] if stdin is None else "gone.ply"
        assert result.stderr == (
            f"orbitview: error: {name}: no such file or folder (check the path and the spelling)\n"
        )
        assert not (tmp_path / "t").exists()


def names(out: Path) -> list[str]:
    return sorted(p.name for p in out.glob("*.png"))


@pytest.mark.egl
def test_a_folder_is_its_own_files_recursive_adds_subfolders_and_globs_match(tmp_path):
    top = tmp_path / "m"
    (top / "sub" / "deeper").mkdir(parents=True)
    shutil.copy(DATA / "teapot.stl", top / "teapot.stl")
    shutil.copy(DATA / "bunny.ply", top / "sub" / "bunny.ply")
    shutil.copy(DATA / "fandisk.obj", top / "sub" / "deeper" / "fandisk.obj")
    one = ("--views", "1", "--size", "32x32")

    flat = orbitview("render", top, *one, "--out", tmp_path / "flat")
    assert flat.returncode == 0, flat.stderr
    assert names(tmp_path / "flat") == ["teapot_000.png"]

    deep = orbitview("render", "-r", top, *one, "--out", tmp_path / "deep")
    assert deep.returncode == 0, deep.stderr
    assert names(tmp_path / "deep") == ["bunny_000.png", "fandisk_000.png", "teapot_000.png"]

    # quoted, as a shell would pass it through: orbitview expands it, ** spanning folders
    globbed = orbitview("render", "m/**/*.ply", "m/*.stl", *one, "--out", "g", cwd=tmp_path)
    assert globbed.returncode == 0, globbed.stderr
    assert names(tmp_path / "g") == ["bunny_000.png", "teapot_000.png"]
    assert sorted(r["mesh"] for r in manifest(tmp_path / "g")) == [
        "m/sub/bunny.ply",
        "m/teapot.stl",
    ]

    nothing = orbitview("render", "m/**/*.3mf", *one, "--out", "n", cwd=tmp_path)
    assert nothing.returncode == 2
    assert nothing.stderr.strip() == (
        "orbitview: error: no files match 'm/**/*.3mf' "
        "(check the pattern; quote it, so that orbitview expands it (** spans folders))"
    )


@pytest.mark.egl
def test_depth_and_mask_beside_each_view_recorded_and_resumed(tmp_path):
    from PIL import Image

    meshes, out = three_meshes(tmp_path / "m"), tmp_path / "out"
    options = ("--background", "black", "--depth", "--mask")
    result = render(meshes, out, *options)
    assert result.returncode == 0, result.stderr
    assert len(list(out.glob("*_depth.png"))) == len(list(out.glob("*_mask.png"))) == 6
    for record in manifest(out):
        depth_png = Image.open(out / record["depth"])
        assert depth_png.mode.startswith("I")  # 16-bit greyscale
        depth = np.asarray(depth_png, dtype=np.float64) * record["depth_scale"]
        mask = np.asarray(Image.open(out / record["mask"])) == 255
        assert np.array_equal(mask, depth > 0)
        colour = np.asarray(Image.open(out / record["image"]).convert("RGB"))
        model = colour.max(axis=2) > 0  # the solid black background is (0, 0, 0)
        assert (mask == model).mean() > 0.95  # anti-aliased edges aside
        # the model lies between the camera and the far side of its bounding sphere
        distance = record["camera"]["distance"]
        assert 0 < depth[mask].min() < distance < depth[mask].max() < 2 * distance

    (out / "teapot_001_depth.png").unlink()
    again = render(meshes, out, *options)
    assert again.returncode == 0, again.stderr
    assert summary(again).startswith("orbitview: rendered 1 view of 1 mesh")
    assert (out / "teapot_001_depth.png").is_file()

    arrays = render(meshes, tmp_path / "npy", "--depth", "npy", "--mask", "npy")
    assert arrays.returncode == 0, arrays.stderr
    for record in manifest(tmp_path / "npy"):
        depth = np.load(tmp_path / "npy" / record["depth"])
        mask = np.load(tmp_path / "npy" / record["mask"])
        assert depth.dtype == np.float32 and depth.shape == (48, 48)
        assert mask.dtype == bool and np.array_equal(mask, depth > 0) and mask.any()
        assert "depth_scale" not in record


@pytest.mark.egl
def test_manifest_parquet_holds_the_same_records_as_the_jsonl(tmp_path):
    parquet = pytest.importorskip(
        "pyarrow.parquet", reason='the parquet extra is not installed: pip install -e ".[parquet]"'
    )
    meshes, out = three_meshes(tmp_path / "m"), tmp_path / "out"
    shutil.copy(DATA / "malformed.obj", meshes / "malformed.obj")
    table_path = tmp_path / "views.parquet"
    result = render(meshes, out, "--depth", "--manifest", table_path)
    assert result.returncode == 2, result.stderr  # the malformed file
    rows = parquet.read_table(table_path).to_pylist()
    lines = manifest(out)
    assert len(rows) == len(lines) == 7
    for row, line in zip(rows, lines, strict=True):
        assert {k: v for k, v in row.items() if v is not None} == line
    failure = next(row for row in rows if row["type"] == "failure")
    assert failure["mesh"].endswith("malformed.obj") and failure["camera"] is None

    wrong = render(meshes, out, "--manifest", tmp_path / "views.csv")
    assert wrong.returncode == 2
    assert "views.csv: --manifest writes a Parquet table (name it FILE.parquet" in wrong.stderr


@pytest.mark.egl
def test_urls_for_the_inputs_and_the_output_folder_through_fsspec(tmp_path):
    pytest.importorskip(
        "fsspec", reason='the remote extra is not installed: pip install -e ".[remote]"'
    )
    meshes = three_meshes(tmp_path / "m")
    out = tmp_path / "bucket" / "views"
    url_in, url_out = f"file://{meshes}", f"file://{out}"
    bad = f"file://{DATA / 'malformed.obj'}"
    first = orbitview(
        "render", url_in, bad, "--views", "2", "--size", "48x48", "--out", url_out, "--mask"
    )
    assert first.returncode == 2, first.stderr
    assert summary(first) == (
        f"orbitview: rendered 6 views of 3 meshes into {url_out}; 1 file skipped (2 views failed)"
    )
    assert f"{DATA / 'malformed.obj'}: could not be read as .obj" in first.stderr
    assert "orbitview-in-" not in first.stderr  # the error names the URL, not its copy
    assert len(list(out.glob("*.png"))) == 12  # views and masks
    records = manifest(out)
    views = [r for r in records if r["type"] == "view"]
    assert {r["mesh"] for r in views} == {f"{url_in}/{name}" for name in MESHES}
    digest = hashlib.sha256((meshes / "bunny.ply").read_bytes()).hexdigest()
    assert {r["sha256"] for r in views if r["mesh"].endswith("bunny.ply")} == {digest}
    assert not list(out.glob(".*partial*"))

    (out / "bunny_000.png").unlink()
    again = render(url_in, url_out, "--mask")
    assert again.returncode == 0, again.stderr
    assert summary(again) == (
        f"orbitview: rendered 1 view of 1 mesh into {url_out}; 5 views already there"
    )
    assert len(manifest(out)) == len(records)  # the view's line replaced, not repeated


@pytest.mark.egl
def test_the_readme_renders_a_dataset_from_python(tmp_path):
    import re
    import sys

    readme = (Path(__file__).parent.parent / "docs" / "datasets.md").read_text()
    section = readme[readme.index("# Rendering datasets\n") :]
    (example,) = re.findall(r"```python\n(.*?)```", section, re.S)
    three_meshes(tmp_path / "meshes")
    result = subprocess.run(
        [sys.executable, "-c", example],
        cwd=tmp_path, capture_output=True, text=True, timeout=TIMEOUT,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["12 views, 0 files failed"]
    assert result.stderr == ""  # no bar, no summary: printing is the command line's
    assert len(list((tmp_path / "thumbs").glob("*_00[0-3].png"))) == 12


@pytest.mark.egl
def test_render_dataset_tells_its_progress_and_returns_the_tally(tmp_path):
    from orbitview import DatasetConfig, DatasetProgress, OrbitviewError, render_dataset

    class Recorded(DatasetProgress):
        def __init__(self) -> None:
            self.calls: list[tuple] = []

        def start(self, views: int) -> None:
            self.calls.append(("start", views))

        def advance(self, views: int) -> None:
            self.calls.append(("advance", views))

        def failed(self, error: str) -> None:
            self.calls.append(("failed", error))

        def close(self) -> None:
            self.calls.append(("close",))

    meshes = three_meshes(tmp_path / "m")
    shutil.copy(DATA / "malformed.obj", meshes / "malformed.obj")
    config = DatasetConfig(meshes, tmp_path / "out", views=2, size=(32, 32), jobs=1)
    progress = Recorded()
    tally = render_dataset(config, progress)
    assert (tally.rendered, tally.meshes, tally.failed, tally.failed_views) == (6, 3, 1, 2)
    assert not tally.ok and tally.out == str(tmp_path / "out")
    (error,) = tally.errors
    assert "malformed.obj: could not be read as .obj" in error
    assert progress.calls[0] == ("start", 8) and progress.calls[-1] == ("close",)
    assert sum(call[1] for call in progress.calls if call[0] == "advance") == 8
    assert ("failed", error) in progress.calls
    again = render_dataset(config)  # nothing left but the bad file
    assert (again.rendered, again.already_there, again.failed) == (0, 6, 1)
    (tmp_path / "empty").mkdir()
    with pytest.raises(OrbitviewError, match="no mesh files found in"):
        render_dataset(DatasetConfig(tmp_path / "empty", tmp_path / "o"))


def test_the_dataset_layer_needs_neither_the_window_nor_the_command_line():
    from test_architecture import GRAPH

    strays = sorted(
        f"{module} -> {target}"
        for module, targets in GRAPH.items()
        if module.startswith("orbitview.dataset")
        for target in targets
        if target.startswith(("orbitview.app", "orbitview.cli"))
    )
    assert not strays, strays
