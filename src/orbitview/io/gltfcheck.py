"""The header check of glTF files: a GLB container's lengths and a glTF's JSON (version
2, buffers present and long enough, views inside them), checked before anything is read.
What cannot be right is a `LoadError` that says why; the check reads the container and
the JSON but never the buffers, so a header claiming a huge buffer costs nothing.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

from orbitview.errors import LoadError
from orbitview.io.probe import Probe

GLB_MAGIC, GLB_JSON, GLB_BIN = b"glTF", 0x4E4F534A, 0x004E4942


def check_glb(facts: Probe) -> list[str]:
    """Check a GLB container's lengths, then its JSON like a .gltf's."""
    path, size, head = facts.path, facts.size, facts.head
    corrupt = "the file is corrupt or not really .glb"
    if len(head) < 20 or head[:4] != GLB_MAGIC:
        if head.lstrip()[:1] == b"{":
            raise LoadError("is a JSON glTF, not a binary GLB", path, "rename it to .gltf")
        raise LoadError("not a GLB file: it does not start with 'glTF'", path, corrupt)
    version, length = struct.unpack_from("<II", head, 4)
    if version != 2:
        raise LoadError(
            f"GLB version {version}: only glTF 2.0 is supported", path, "re-export it as glTF 2.0"
        )
    if length > size:
        raise LoadError(
            f"truncated GLB: header says {length:,} bytes but the file has {size:,}",
            path,
            "it may not have finished downloading",
        )
    chunks = []
    with open(path, "rb") as handle:
        offset = 12
        while offset + 8 <= length:
            handle.seek(offset)
            chunk_length, chunk_type = struct.unpack("<II", handle.read(8))
            if offset + 8 + chunk_length > length:
                raise LoadError(
                    f"truncated GLB: a chunk of {chunk_length:,} bytes at offset "
                    f"{offset:,} runs past its end ({length:,} bytes)",
                    path,
                    "it may not have finished downloading",
                )
            chunks.append((chunk_type, offset + 8, chunk_length))
            offset += 8 + chunk_length
        if not chunks or chunks[0][0] != GLB_JSON:
            raise LoadError("GLB without the JSON chunk that must come first", path, corrupt)
        handle.seek(chunks[0][1])
        text = handle.read(chunks[0][2])
    binary = [n for kind, _, n in chunks[1:] if kind == GLB_BIN]
    return _check_json(facts, text, binary[0] if binary else None)


def check_gltf(facts: Probe) -> list[str]:
    """Check a JSON glTF: its buffers present and long enough, its views inside them."""
    if facts.head[:4] == GLB_MAGIC:
        raise LoadError("is a binary GLB, not a JSON glTF", facts.path, "rename it to .glb")
    with open(facts.path, "rb") as handle:
        return _check_json(facts, handle.read(), None)


def _local_file(path: Path, uri: str) -> Path | None:
    """The file a relative glTF URI names, or None if there is none."""
    from urllib.parse import unquote

    for name in (uri, unquote(uri)):
        candidate = path.parent / name
        if candidate.is_file():
            return candidate
    return None


def _check_json(facts: Probe, text: bytes, glb_bin: int | None) -> list[str]:
    """glTF JSON: valid, version 2, buffers present and long enough, views inside them."""
    path = facts.path
    corrupt = f"the file is corrupt or not really .{facts.ext}"
    try:
        tree = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise LoadError(
            f"not a glTF file: its JSON has a byte that is not UTF-8 at offset {exc.start:,}",
            path,
            corrupt,
        ) from None
    except json.JSONDecodeError as exc:
        raise LoadError(
            f"not a glTF file: invalid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})",
            path,
            corrupt,
        ) from None
    except RecursionError:
        raise LoadError("not a glTF file: its JSON is nested too deeply", path, corrupt) from None
    if not isinstance(tree, dict):
        raise LoadError("not a glTF file: its JSON is not an object", path, corrupt)
    asset = tree.get("asset")
    version = str(asset.get("version", "2.0")) if isinstance(asset, dict) else "2.0"
    if not version.split(".")[0].strip().isdigit() or int(version.split(".")[0]) < 2:
        raise LoadError(
            f"glTF version {version!r}: only glTF 2.0 is supported",
            path,
            "re-export it as glTF 2.0",
        )
    buffers = tree.get("buffers") or []
    views = tree.get("bufferViews") or []
    if not isinstance(buffers, list) or not isinstance(views, list):
        raise LoadError("not a glTF file: 'buffers' and 'bufferViews' must be lists", path, corrupt)
    lengths = []
    for i, buffer in enumerate(buffers):
        length = buffer.get("byteLength") if isinstance(buffer, dict) else None
        if not isinstance(length, int) or isinstance(length, bool) or length < 0:
            raise LoadError(f"glTF buffer {i} has no valid byteLength", path, corrupt)
        lengths.append(length)
        uri = buffer.get("uri")
        if uri is None:
            if glb_bin is None:
                raise LoadError(
                    f"glTF buffer {i} has no data: no 'uri' and no GLB binary chunk", path, corrupt
                )
            if glb_bin < length:
                raise LoadError(
                    f"truncated GLB: buffer {i} needs {length:,} bytes but the "
                    f"binary chunk has {glb_bin:,}",
                    path,
                    "it may not have finished downloading",
                )
        elif not isinstance(uri, str):
            raise LoadError(f"glTF buffer {i} has a 'uri' that is not text", path, corrupt)
        elif not uri.startswith("data:"):
            if "://" in uri:
                raise LoadError(
                    f"glTF buffer {i} is on the network ({uri[:80]}), which "
                    "orbitview does not fetch",
                    path,
                    "download it next to the file first",
                )
            found = _local_file(path, uri)
            if found is None:
                raise LoadError(
                    f"the buffer file '{uri}' it needs is missing",
                    path,
                    f"put {uri} next to {path.name}, or use a .glb that embeds it",
                )
            if found.stat().st_size < length:
                raise LoadError(
                    f"truncated buffer file '{uri}': {length:,} bytes are "
                    f"needed but it has {found.stat().st_size:,}",
                    path,
                    "it may not have finished downloading",
                )
    for i, view in enumerate(views):
        if not isinstance(view, dict):
            raise LoadError(f"glTF bufferView {i} is not an object", path, corrupt)
        index, start = view.get("buffer"), view.get("byteOffset", 0)
        length = view.get("byteLength")
        if not all(
            isinstance(v, int) and not isinstance(v, bool) and v >= 0
            for v in (index, start, length)
        ):
            raise LoadError(
                f"glTF bufferView {i} has no valid buffer, byteOffset or byteLength", path, corrupt
            )
        if index >= len(lengths):
            raise LoadError(
                f"glTF bufferView {i} refers to buffer {index}, but there are {len(lengths)}",
                path,
                corrupt,
            )
        if start + length > lengths[index]:
            raise LoadError(
                f"glTF bufferView {i} reaches past the end of buffer {index} "
                f"({start + length:,} > {lengths[index]:,} bytes)",
                path,
                corrupt,
            )
    warnings = []
    for image in tree.get("images") or []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if (
            isinstance(uri, str)
            and not uri.startswith("data:")
            and ("://" in uri or _local_file(path, uri) is None)
        ):
            warnings.append(f"texture image '{uri}' not found; drawn without it")
    return warnings
