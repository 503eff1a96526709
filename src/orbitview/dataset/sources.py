"""The mesh files a dataset render is given: files, folders (their mesh files), globs, URLs
and lists of them; and the names their images get, unique among them."""

from __future__ import annotations

import glob
import sys
from collections import Counter
from collections.abc import Callable, Iterable
from pathlib import Path

from orbitview.dataset.config import DatasetConfig
from orbitview.dataset.globs import glob_files
from orbitview.errors import OrbitviewError


def read_list(name: str) -> list[str]:
    """The paths of a --from list: one a line, blank lines and # comments skipped; `-`
    reads stdin."""
    try:
        text = sys.stdin.read() if name == "-" else Path(name).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        reason = getattr(error, "strerror", None) or str(error)
        raise OrbitviewError(
            f"cannot read the list: {reason}", Path(name), "give a text file, one path a line"
        ) from None
    lines = (line.strip() for line in text.splitlines())
    return [line for line in lines if line and not line.startswith("#")]


def collect_sources(
    inputs: Iterable[str],
    recursive: bool = False,
    listed: Callable[[int], None] | None = None,
    timeout: float | None = None,
) -> list[Path | str]:
    """Files as given; every mesh file in a folder given (and in its subfolders, if
    `recursive`), sorted; and the files a glob matches (`**` spans folders, each real
    folder once), sorted. A glob that matches nothing is an error, as a path that does not
    exist is: said before anything is rendered or any folder made.
    `listed` is told how many files are found so far, as the inputs are listed; a URL's
    listing is given up after `timeout` seconds (None or 0: only the stall limits)."""
    from orbitview.dataset.remote import expand, is_url
    from orbitview.io.files import mesh_files_in, supported_formats

    sources: list[Path | str] = []
    for name in inputs:
        if listed is not None:
            listed(len(sources))
        if is_url(name):
            sources.extend(expand(name, recursive, set(supported_formats()), timeout))
            continue
        item = Path(name)
        if item.is_dir():
            sources.extend(mesh_files_in(item, recursive))
        elif not item.exists() and glob.has_magic(str(item)):
            matches = glob_files(str(item))
            if not matches:
                raise OrbitviewError(
                    f"no files match {str(item)!r}",
                    hint="check the pattern; quote it, so that orbitview expands it "
                    "(** spans folders)",
                )
            sources.extend(Path(m) for m in matches if not Path(m).is_dir())
        elif not item.exists():
            raise OrbitviewError("no such file or folder", item, "check the path and the spelling")
        else:
            sources.append(item)
    if listed is not None:
        listed(len(sources))
    return sources


def unique_labels(sources: list[Path | str]) -> list[str]:
    """Output names: the file's stem, or stem plus extension and folders where two
    files would otherwise write the same PNGs (part.stl and part.obj, a/x.ply and b/x.ply)."""
    from orbitview.dataset.remote import name_of

    names = [name_of(s) for s in sources]
    stems = Counter(name.stem for name in names)  # counted once: 100,000 files take 0.1 s
    labels = []
    for source in names:
        if stems[source.stem] == 1:
            labels.append(source.stem)
            continue
        parts = [*source.parent.parts[-2:], source.name]
        labels.append("_".join(p for p in parts if p not in ("/", ".", "")).replace(".", "_"))
    seen: dict[str, int] = {}
    for i, label in enumerate(labels):  # still the same (the same file twice): number them
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            labels[i] = f"{label}_{seen[label]}"
    return labels


def find_sources(
    config: DatasetConfig, listed: Callable[[int], None] | None = None
) -> list[Path | str]:
    """Every mesh file `config` names, through its lists too; none found is an error.
    `listed` is told how many are found so far, as they are listed."""
    inputs = [str(name) for name in config.inputs]
    for name in config.lists:
        inputs.extend(read_list(str(name)))
    limits = [seconds for seconds in (config.timeout, config.load_timeout) if seconds]
    sources = collect_sources(inputs, config.recursive, listed, timeout=min(limits, default=None))
    if not sources:
        from orbitview.io.files import supported_formats

        names = ", ".join(inputs) or ", ".join(map(str, config.lists))
        raise OrbitviewError(
            f"no mesh files found in {names} (looked for the extensions "
            f"{', '.join(supported_formats())})"
        )
    return sources
