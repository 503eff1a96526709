"""Every example in the README and the docs runs as written: each ```python block, and each
line of a ```sh block that renders headless, run in a folder that holds what the text
names (`tests/data`, a `meshes/` folder, the views file of "Saved views").

Not run here: the README's From Python example, which opens a window
(test_window_e2e.py runs it under Xvfb); commands that open a window, install, start Ray
or need a network; the benchmarks' and the tests' own commands.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
DATA = ROOT / "tests" / "data"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
TIMEOUT = 300
#: The window test's pattern for the README's From Python example (test_window_e2e.py).
WINDOW_EXAMPLE = re.compile(r"```python\n(import orbitview\n.*?)```", re.S)
NOTEBOOK = "under a Jupyter kernel"


def fenced(language: str) -> list[tuple[str, str]]:
    """(page, code) for every fenced block of `language`, README first."""
    found = []
    for page in PAGES:
        for code in re.findall(rf"```{language}\n(.*?)```", page.read_text(), re.S):
            found.append((str(page.relative_to(ROOT)), code))
    return found


def window_example() -> str:
    return WINDOW_EXAMPLE.search((ROOT / "README.md").read_text()).group(1)


def headless_commands() -> list[tuple[str, str]]:
    """(page, line) for each shell line that renders headless: `orbitview ...` with
    --screenshot or --output, or `orbitview render ...`, but not on Ray or a URL."""
    found = []
    for page, block in fenced("sh"):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            if words[:1] != ["orbitview"] or "--ray" in words or "://" in line:
                continue
            if words[1:2] == ["render"] or {"--screenshot", "--output"} & set(words):
                found.append((page, " ".join(words)))
    return found


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    """A folder with what the examples name: tests/data, meshes/ and views.json."""
    folder = tmp_path_factory.mktemp("examples")
    (folder / "tests").mkdir()
    (folder / "tests" / "data").symlink_to(DATA)
    (folder / "meshes").mkdir()
    for name in ("bunny.ply", "teapot.stl", "fandisk.obj"):
        shutil.copy(DATA / name, folder / "meshes" / name)
    (views,) = re.findall(
        r"```json\n(.*?)```", (ROOT / "docs" / "saved-views.md").read_text(), re.S
    )
    (folder / "views.json").write_text(views)
    return folder


def test_every_python_block_is_run_somewhere():
    blocks = [code for _, code in fenced("python")]
    assert window_example() in blocks  # run by test_window_e2e.py, under Xvfb
    assert sum(NOTEBOOK in code for code in blocks) >= 1
    assert len(headless_commands()) >= 8, headless_commands()


@pytest.mark.egl
@pytest.mark.parametrize(
    ("page", "code"),
    [
        pytest.param(page, code, id=f"{page}:{k}")
        for k, (page, code) in enumerate(fenced("python"))
        if code != window_example() and NOTEBOOK not in code
    ],
)
def test_a_python_example_runs_as_written(page, code, workspace):
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=workspace, capture_output=True, text=True,
        timeout=TIMEOUT,
    )  # fmt: skip
    assert result.returncode == 0, f"{page}:\n{code}\n{result.stderr}"
    assert "Traceback" not in result.stderr, result.stderr


@pytest.mark.egl
@pytest.mark.parametrize(
    ("page", "line"),
    [pytest.param(page, line, id=f"{page}:{line[:60]}") for page, line in headless_commands()],
)
def test_a_shell_example_runs_as_written(page, line, workspace):
    words = shlex.split(line)
    result = subprocess.run(
        [sys.executable, "-m", "orbitview", *words[1:]], cwd=workspace, capture_output=True,
        text=True, timeout=TIMEOUT,
    )  # fmt: skip
    assert result.returncode == 0, f"{page}: {line}\n{result.stderr}"
    assert "error" not in result.stderr, result.stderr
    for flag in ("--screenshot", "--output"):
        if flag in words:
            written = workspace / words[words.index(flag) + 1]
            assert written.stat().st_size > 1000, written
    if words[1] == "render":
        out = workspace / words[words.index("--out") + 1]
        assert len(list(out.glob("*.png"))) >= 2, sorted(out.iterdir())


@pytest.mark.egl
def test_the_notebook_example_runs_in_a_kernel(workspace):
    """Under a real Jupyter kernel (nbclient), where `orbitview.show` is the inline widget."""
    for module in ("jupyter_rfb", "nbclient", "nbformat", "ipykernel"):
        pytest.importorskip(module, reason=f"pip install '.[notebook,notebook-test]' ({module})")
    import nbclient
    import nbformat

    for page, code in fenced("python"):
        if NOTEBOOK not in code:
            continue
        check = "\nprint(type(viewer).__name__, image.shape)"
        book = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code + check)])
        client = nbclient.NotebookClient(
            book, timeout=TIMEOUT, kernel_name="python3",
            resources={"metadata": {"path": str(workspace)}},
        )  # fmt: skip
        client.execute()  # raises CellExecutionError, with the traceback, on any failure
        text = "".join(
            o.get("text", "") for o in book.cells[0].outputs if o.output_type == "stream"
        )
        assert re.search(r"NotebookViewer \(\d+, \d+, 3\)", text), (page, book.cells[0].outputs)
