"""Mesh files -> trimesh objects, with every failure explained in one line.

`check_path` rejects paths that cannot be a mesh (missing, a folder, a pipe, unreadable,
unknown type, empty: the probe judges them); `read_file` runs trimesh and turns its many
exception types into a `LoadError` that says what is wrong in words.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import re
import struct
import warnings
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orbitview.errors import LoadError, OrbitviewError, counted, print_error
from orbitview.io.faults import too_large
from orbitview.io.paths import first_line
from orbitview.io.probe import Probe, extension, probe, probed, supported_formats


def mesh_files_in(folder: Path, recursive: bool = True) -> list[Path]:
    """The files in `folder` (and below, if `recursive`) with an extension orbitview reads,
    sorted."""
    formats = set(supported_formats())
    found = folder.rglob("*") if recursive else folder.glob("*")
    return sorted(p for p in found if p.is_file() and extension(p) in formats)


def check_path(path: str | os.PathLike) -> Path:
    """Fail early, with a useful line, for paths that cannot be a mesh file (the probe's
    judgment)."""
    return probe(path).path


def usable_paths(paths: list[Path]) -> list[Path]:
    """The paths that can be mesh files, a folder standing for the mesh files in it; each
    other path is reported now (a typo, an unknown extension: not worth a window's wait).
    None at all is the first one's error."""
    usable, errors = [], []
    for path in paths:
        if path.is_dir():
            inside = mesh_files_in(path)
            usable.extend(inside)
            if not inside:
                errors.append(
                    LoadError(
                        "a folder with no mesh files in it",
                        path,
                        "supported: " + ", ".join(supported_formats()),
                    )
                )
            continue
        try:
            usable.append(check_path(path))
        except OrbitviewError as error:
            errors.append(error)
    if not usable:
        raise errors[0]
    for error in errors:
        print_error(f"{error}; skipped")
    return usable


def read_file(source: Probe | Path, data: bytes | None = None) -> Any:
    """trimesh.load with every failure turned into a `LoadError` naming the file.

    `data`, when given, is read instead of the file (a repaired copy of it). Meshes are
    loaded unprocessed: `from_trimesh` drops and reports what is broken, where trimesh
    would drop it silently.
    """
    import trimesh

    facts = probed(source)
    path, ext = facts.path, facts.ext
    sidecars = Sidecars()
    resolver = _regular_files_resolver(path, sidecars)
    try:
        with library_messages() as said:
            if data is not None:
                source: Any = io.BytesIO(data)
                loaded = trimesh.load(source, file_type=ext, process=False, resolver=resolver)
            else:
                loaded = trimesh.load(str(path), process=False, resolver=resolver)
    except MemoryError:
        raise too_large(path) from None
    except (ImportError, ModuleNotFoundError) as exc:
        if exc.name in ("charset_normalizer", "chardet"):  # trimesh guesses an encoding
            raise _not_utf8(path, data, ext) from None
        raise LoadError(
            f"reading .{ext} needs the Python package '{exc.name}'", path, f"pip install {exc.name}"
        ) from exc
    except RecursionError:
        raise LoadError(
            f"could not be read as .{ext}: it is nested too deeply", path, "the file is corrupt"
        ) from None
    except Exception as exc:  # trimesh raises many kinds for corrupt input
        if ext in _ALWAYS_TEXT and not _is_utf8(path, data):
            # an encoding detector let trimesh guess another encoding, then fail on it
            raise _not_utf8(path, data, ext) from None
        detail, hint = _explain(exc, ext)
        raise LoadError(f"could not be read as .{ext}: {detail}", path, hint) from exc
    notes = sidecars.notes(checked_elsewhere=ext in ("gltf", "glb"))
    told = [m for m in said if not any(name in m for name in sidecars.names)]
    if told:  # what the library would have printed, as one line
        more = f" (and {counted(len(told) - 1, 'more message')})" if len(told) > 1 else ""
        notes.append(f"the .{ext} reader says: {told[0]}{more}")
    if notes and isinstance(getattr(loaded, "metadata", None), dict):
        loaded.metadata.setdefault(SIDECAR_NOTES, []).extend(notes)
    return loaded


#: Formats that are text whatever the file (an STL may be binary).
_ALWAYS_TEXT = ("obj", "off", "gltf", "dxf")


def _is_utf8(path: Path, data: bytes | None) -> bool:
    try:
        (data if data is not None else path.read_bytes()).decode("utf-8")
    except UnicodeDecodeError:
        return False
    except OSError:
        return True  # unreadable: not the reason to give
    return True


def _not_utf8(path: Path, data: bytes | None, ext: str) -> LoadError:
    """The real reason trimesh wanted an encoding detector: bytes that are not UTF-8."""
    text = data if data is not None else path.read_bytes()
    try:
        text.decode("utf-8")
        where = ""
    except UnicodeDecodeError as error:
        where = f" (the first bad byte is at offset {error.start:,})"
    return LoadError(
        f"is not valid UTF-8 text{where}, and .{ext} is a text format",
        path,
        "the file is corrupt, or binary data named as text",
    )


#: Key of `metadata` where `read_file` leaves the notes about sidecar files not read.
SIDECAR_NOTES = "orbitview_sidecar_notes"


@dataclass
class Sidecars:
    """The files a model named (materials, textures) that could not be read, by why."""

    not_regular: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    unreadable: list[str] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        return [*self.not_regular, *self.missing, *self.unreadable]

    def notes(self, checked_elsewhere: bool = False) -> list[str]:
        """A warning per file; `checked_elsewhere`: missing ones are already reported
        (the glTF header check names missing images)."""
        notes = [
            f"'{name}' is not a regular file (a pipe or a device?): not read"
            for name in dict.fromkeys(self.not_regular)
        ]
        if not checked_elsewhere:
            notes += [
                f"material or texture file '{name}' not found; drawn without it"
                for name in dict.fromkeys(self.missing)
            ]
        notes += [
            f"material or texture file '{name}' cannot be read (permission denied); drawn "
            "without it"
            for name in dict.fromkeys(self.unreadable)
        ]
        return notes


def _regular_files_resolver(path: Path, sidecars: Sidecars) -> Any:
    """trimesh's resolver for the files a model names (materials, textures, buffers),
    refusing any that is not a regular file (opening a named pipe blocks for ever), and
    noting those missing or unreadable (trimesh goes on without them, silently)."""
    from trimesh.resolvers import FilePathResolver

    class RegularFilesResolver(FilePathResolver):
        def get(self, name: str) -> bytes:
            found = False
            for candidate in (name.strip(), name.strip().lstrip("/"), os.path.split(name)[-1]):
                try:
                    where = Path(self.absolute(candidate))
                except ValueError:
                    continue
                if where.exists() and not where.is_file():
                    sidecars.not_regular.append(name)
                    raise OSError(f"{name} is not a regular file")
                found = found or where.exists()
            try:
                return super().get(name)
            except PermissionError:
                sidecars.unreadable.append(name)
                raise
            except OSError:
                if not found:
                    sidecars.missing.append(name)
                raise

    return RegularFilesResolver(str(path))


@contextlib.contextmanager
def library_messages() -> Iterator[list[str]]:
    """Collect what trimesh logs (warnings and worse) and the Python warnings raised
    meanwhile, instead of letting them reach the user's terminal line by line."""
    said: list[str] = []

    class Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            said.append(first_line(record.getMessage()))

    logger = logging.getLogger("trimesh")
    handler, propagate = Collect(logging.WARNING), logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield said
        said.extend(first_line(str(w.message)) for w in caught)
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


#: trimesh's refusal of a file outside the model's folder (`FilePathResolver`).
_ESCAPES_FOLDER = re.compile(r"'(.{1,200})' escapes resolver root")
_OUT_OF_BOUNDS = re.compile(r"index (-?\d+) is out of bounds for axis \d+ with size (\d+)")
_RECORDS = "its numbers do not add up to whole records"
#: Raw numpy / Python messages from parsing corrupt text, and what they mean.
_PARSE_ERRORS = [
    (
        re.compile(r"could not convert string to float: (.{0,40})"),
        lambda m: f"expected a number, found {m.group(1)}",
    ),
    (
        re.compile(r"invalid literal for int\(\) with base 10: (.{0,40})"),
        lambda m: f"expected a whole number, found {m.group(1)}",
    ),
    (
        re.compile(r"cannot reshape array of size (\d+) into shape"),
        lambda m: f"{_RECORDS} ({int(m.group(1)):,} values)",
    ),
    (
        re.compile(
            r"could not be read to its end due to unmatched data|setting an array "
            r"element with a sequence|inhomogeneous shape|not enough values to unpack"
        ),
        lambda m: _RECORDS,
    ),
    (
        re.compile(r"PLY is unexpected length"),
        lambda m: "the data after the PLY header does not have the length it describes",
    ),
]


def _explain(exc: Exception, ext: str) -> tuple[str, str]:
    """What went wrong in trimesh, in words, and what to try."""
    corrupt = f"the file may be truncated, corrupt or not really .{ext}"
    match = _OUT_OF_BOUNDS.search(str(exc)) if isinstance(exc, IndexError) else None
    if match:
        index, size = int(match.group(1)), int(match.group(2))
        what = "an entity refers to a point" if ext == "dxf" else "face indices point"
        return (
            f"{what} past the {size:,} vertices (index {index:,}, counting from 0)",
            "the file is corrupt or was cut short",
        )
    if isinstance(exc, UnicodeDecodeError):
        return (f"not valid text: a byte that is not UTF-8 at offset {exc.start:,}", corrupt)
    outside = _ESCAPES_FOLDER.search(str(exc)) if isinstance(exc, ValueError) else None
    if outside:
        return (
            f"it names '{outside.group(1)}', outside the model's folder",
            "orbitview reads only files beside a model or below it, so that a downloaded "
            "model cannot read other files of yours; copy the files it needs into its folder",
        )
    if isinstance(exc, zipfile.BadZipFile):
        return f"not a valid zip archive ({first_line(exc)})", corrupt
    if isinstance(exc, zlib.error):
        return f"a compressed part of it is corrupt ({first_line(exc)})", corrupt
    if isinstance(exc, json.JSONDecodeError):
        return (f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", corrupt)
    if isinstance(exc, KeyError):
        key = exc.args[0] if exc.args else "?"
        return f"an entry it needs is missing ({key!r})", corrupt
    if isinstance(exc, struct.error):
        return f"it ends in the middle of a record ({first_line(exc)})", corrupt
    detail = first_line(exc)
    for pattern, meaning in _PARSE_ERRORS:
        found = pattern.search(detail)
        if found:
            return meaning(found), corrupt
    if "XML" in detail or "xml" in type(exc).__module__:
        detail = re.sub(r"\s*\(<string>, line \d+\)", "", detail.split("Error: ")[-1])
        return f"not valid XML: {detail}", corrupt
    if not detail or len(detail.split()) < 2:
        detail = f"{type(exc).__name__}: {detail}" if detail else type(exc).__name__
    return detail, corrupt
