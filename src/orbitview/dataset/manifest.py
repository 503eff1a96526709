"""`orbitview render`'s record of what it wrote: OUT/manifest.jsonl, one JSON object a line.

A view's line: {"type": "view", "mesh", "sha256", "view", "image", "camera", "view_matrix",
"projection_matrix", "size", "seconds"}; a file that failed: {"type": "failure", "mesh",
"error"}. Only the parent process writes it, a whole line at a time, flushed as each view
comes back, so a killed run keeps every line it wrote and lines never interleave.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import IO, Any

MANIFEST_NAME = "manifest.jsonl"


def file_sha256(path: Path) -> str:
    """The hex SHA-256 of the file's bytes, read a megabyte at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for chunk in iter(lambda: file.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def matrix_rows(matrix: Any) -> list[list[float]]:
    """A glm matrix (stored column by column) as a list of its rows."""
    columns = matrix.to_list()
    return [[float(column[row]) for column in columns] for row in range(len(columns[0]))]


def view_key(record: dict[str, Any]) -> tuple[str, str]:
    """What names a view in the manifest: (mesh as given, image path relative to OUT)."""
    return str(record.get("mesh")), str(record.get("image"))


class Manifest:
    """The manifest of one output folder: the views it records, and appending to it."""

    def __init__(self, out: Path) -> None:
        self.path = out / MANIFEST_NAME
        self._lines: list[dict[str, Any]] = []
        self._clean = True  # every line parsed, and the file ends with a newline
        self._file: IO[str] | None = None
        try:
            text = self.path.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:
            return
        self._clean = text == "" or text.endswith("\n")
        for line in text.splitlines():
            try:
                record = json.loads(line)
            except ValueError:  # a line cut short by a full disk: dropped on rewrite
                record = None
            if isinstance(record, dict):
                self._lines.append(record)
            elif line.strip():
                self._clean = False

    def recorded_views(self) -> set[tuple[str, str]]:
        """The (mesh, image) of every view the manifest records."""
        return {view_key(r) for r in self._lines if r.get("type") == "view"}

    def open(self, redo_views: Iterable[tuple[str, str]], retried: Iterable[str]) -> None:
        """Start appending. The lines of views about to be rendered again (`redo_views`)
        and the failures of files about to be tried again (`retried`) are dropped first,
        so each view and each failed file keeps one line: the file is then rewritten
        whole (written beside it, then renamed into place)."""
        redo, again = set(redo_views), set(retried)
        kept = [
            r
            for r in self._lines
            if not (r.get("type") == "view" and view_key(r) in redo)
            and not (r.get("type") == "failure" and str(r.get("mesh")) in again)
        ]
        if len(kept) != len(self._lines) or not self._clean:
            partial = self.path.with_name(f".{self.path.name}.partial")
            with open(partial, "w", encoding="utf-8") as file:
                file.writelines(_line(r) for r in kept)
            os.replace(partial, self.path)
        self._lines = kept
        self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 (closed by close)

    def write(self, record: dict[str, Any]) -> None:
        """Append one record as one line, flushed at once."""
        if self._file is not None:
            self._file.write(_line(record))
            self._file.flush()
            self._lines.append(record)

    def records(self) -> list[dict[str, Any]]:
        """Every record: those kept from earlier runs, then this run's."""
        return list(self._lines)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def _line(record: dict[str, Any]) -> str:
    return json.dumps(record, separators=(", ", ": ")) + "\n"


def write_parquet(records: list[dict[str, Any]], path: Path) -> None:
    """The records as one Parquet table, a row each (a column per key of any record, null
    where a record has none: failures have no camera, views no error), written whole."""
    from orbitview.dataset.extras import import_pyarrow

    pyarrow = import_pyarrow()
    columns = list(dict.fromkeys(key for record in records for key in record))
    rows = [{key: record.get(key) for key in columns} for record in records]
    table = pyarrow.Table.from_pylist(rows) if rows else pyarrow.table({})
    partial = path.with_name(f".{path.name}.partial")
    pyarrow.parquet.write_table(table, partial)
    os.replace(partial, path)
