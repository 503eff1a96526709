"""The header check of glTF files, before anything is read: a GLB container's lengths, the
JSON parsed, its shapes (the version; buffers with a byteLength, views inside them;
accessors of a known type inside their views, on a byteStride of 4 to 252; sizes compared
as Python integers) and the data each buffer names (the GLB's binary chunk, a base64 data:
URI, a file beside it) present and long enough. What cannot be right (trimesh would fail on
it, with an AssertionError or a KeyError) is a `LoadError` that says what is wrong; the
check never reads the buffers' files, so a header claiming a huge buffer costs nothing.
What it found (`GltfFile`, with `gltfjson`'s verdict) is what the fast reader reads.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orbitview.errors import LoadError
from orbitview.io.gltfjson import DTYPES, SHAPES, Verdict, verdict
from orbitview.io.paths import first_line
from orbitview.io.probe import Probe

GLB_MAGIC, GLB_JSON, GLB_BIN = b"glTF", 0x4E4F534A, 0x004E4942


@dataclass
class GltfFile:
    """A checked glTF: its facts, its JSON, where a GLB's chunks after the JSON start (0 for
    a .gltf), and the verdict of the check on it (`gltfjson.Verdict`)."""

    facts: Probe
    tree: dict
    json_end: int
    verdict: Verdict


def check(facts: Probe) -> tuple[list[str], GltfFile]:
    """(warnings, the checked file) of a .glb or a .gltf, or a `LoadError` saying what is
    wrong with it."""
    path, head = facts.path, facts.head
    if facts.ext == "gltf":
        if head[:4] == GLB_MAGIC:
            raise LoadError("is a binary GLB, not a JSON glTF", path, "rename it to .glb")
        with open(path, "rb") as handle:
            text = handle.read()
        return _checked(facts, text, 0, None)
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
    if length > facts.size:
        raise LoadError(
            f"truncated GLB: header says {length:,} bytes but the file has {facts.size:,}",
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
    return _checked(facts, text, chunks[0][1] + chunks[0][2], binary[0] if binary else None)


def _parse(text: bytes, path: Path, corrupt: str) -> dict:
    """The JSON object of a glTF, or a `LoadError` saying why it is not one."""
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
    except ValueError:  # Python reads whole numbers of up to 4,300 digits
        raise LoadError(
            "its JSON holds a whole number too long to read (more than 4,300 digits)",
            path,
            corrupt,
        ) from None
    except RecursionError:
        raise LoadError("not a glTF file: its JSON is nested too deeply", path, corrupt) from None
    if not isinstance(tree, dict):
        raise LoadError("not a glTF file: its JSON is not an object", path, corrupt)
    return tree


def _checked(
    facts: Probe, text: bytes, json_end: int, glb_bin: int | None
) -> tuple[list[str], GltfFile]:
    """The JSON's shapes, then each buffer's data and each image's file."""
    path = facts.path
    corrupt = f"the file is corrupt or not really .{facts.ext}"
    tree = _parse(text, path, corrupt)
    _check_tree(tree, path, corrupt)
    _check_compression(tree, path)
    for i, buffer in enumerate(tree.get("buffers") or []):
        length, uri = buffer["byteLength"], buffer.get("uri")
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
        elif uri.startswith("data:"):
            _check_data(uri, length, f"glTF buffer {i}", path, corrupt)
        elif "://" in uri:
            raise LoadError(
                f"glTF buffer {i} is on the network ({uri[:80]}), which orbitview does not fetch",
                path,
                "download it next to the file first",
            )
        else:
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
    warnings = []
    images = tree.get("images") or []
    for image in images if isinstance(images, list) else []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if (
            isinstance(uri, str)
            and not uri.startswith("data:")
            and ("://" in uri or _local_file(path, uri) is None)
        ):
            warnings.append(f"texture image '{uri}' not found; drawn without it")
    return warnings, GltfFile(facts, tree, json_end, verdict(tree, facts.ext))


#: Geometry compression trimesh does not decode: the accessors it reads are empty.
DRACO = "KHR_draco_mesh_compression"


def _check_compression(tree: dict, path: Path) -> None:
    """A Draco-compressed mesh without uncompressed data beside it is a `LoadError` that
    names the extension: read as it is, its geometry would be all zeros (one point)."""
    named = [tree.get("extensionsRequired"), tree.get("extensionsUsed")]
    if not any(isinstance(names, list) and DRACO in names for names in named):
        return
    accessors = tree.get("accessors") if isinstance(tree.get("accessors"), list) else []
    for mesh in tree.get("meshes") or []:
        for primitive in (mesh.get("primitives") or []) if isinstance(mesh, dict) else []:
            if not isinstance(primitive, dict) or DRACO not in (primitive.get("extensions") or {}):
                continue
            position = (primitive.get("attributes") or {}).get("POSITION")
            accessor = accessors[position] if _whole(position) and position < len(accessors) else {}
            if not isinstance(accessor, dict) or "bufferView" not in accessor:
                raise LoadError(
                    f"its meshes are compressed with Draco ({DRACO}), which orbitview does "
                    "not decode",
                    path,
                    "decompress it first: import it into Blender and export it again as glTF "
                    "with Compression off",
                )


def _whole(value: Any) -> bool:
    """A whole number >= 0 as JSON writes one (true and false are not)."""
    return type(value) is int and value >= 0


def _check_tree(tree: dict, path: Path, corrupt: str) -> None:
    """The shapes of a glTF's parsed JSON: a `LoadError` where trimesh would fail on them
    (it reads every accessor where there are bufferViews, and only then)."""
    asset = tree.get("asset")
    version = str(asset.get("version", "2.0")) if isinstance(asset, dict) else "2.0"
    major = version.split(".")[0].strip()
    if not (major.isascii() and major.isdigit()) or (len(major.lstrip("0")) < 2 and int(major) < 2):
        raise LoadError(
            f"glTF version {version[:40]!r}: only glTF 2.0 is supported",
            path,
            "re-export it as glTF 2.0",
        )
    views = _check_buffers(tree, path, corrupt)
    if "bufferViews" in tree:
        _check_accessors(tree, views, path, corrupt)


def _check_buffers(tree: dict, path: Path, corrupt: str) -> list[dict]:
    """Buffers with a byteLength and views inside them; the views."""
    buffers, views = tree.get("buffers") or [], tree.get("bufferViews") or []
    if not isinstance(buffers, list) or not isinstance(views, list):
        raise LoadError("not a glTF file: 'buffers' and 'bufferViews' must be lists", path, corrupt)
    for i, buffer in enumerate(buffers):
        if not isinstance(buffer, dict) or not _whole(buffer.get("byteLength")):
            raise LoadError(f"glTF buffer {i} has no valid byteLength", path, corrupt)
        if not isinstance(buffer.get("uri", ""), (str, type(None))):
            raise LoadError(f"glTF buffer {i} has a 'uri' that is not text", path, corrupt)
    for i, view in enumerate(views):
        if not isinstance(view, dict):
            raise LoadError(f"glTF bufferView {i} is not an object", path, corrupt)
        index, start, length = view.get("buffer"), view.get("byteOffset", 0), view.get("byteLength")
        if not (_whole(index) and _whole(start) and _whole(length)):
            raise LoadError(
                f"glTF bufferView {i} has no valid buffer, byteOffset or byteLength", path, corrupt
            )
        if index >= len(buffers):
            raise LoadError(
                f"glTF bufferView {i} refers to buffer {index}, but there are {len(buffers)}",
                path,
                corrupt,
            )
        have = buffers[index]["byteLength"]
        if start + length > have:
            raise LoadError(
                f"glTF bufferView {i} reaches past the end of buffer {index} "
                f"({start + length:,} > {have:,} bytes)",
                path,
                corrupt,
            )
    return views


def _check_accessors(tree: dict, views: list[dict], path: Path, corrupt: str) -> None:
    """Each accessor of a known type, its bytes inside its view (trimesh reads them all)."""
    if "accessors" not in tree:
        raise LoadError("glTF file with bufferViews but no 'accessors'", path, corrupt)
    accessors = tree["accessors"] or []
    if not isinstance(accessors, list):
        raise LoadError("not a glTF file: 'accessors' must be a list", path, corrupt)
    for i, accessor in enumerate(accessors):
        what = f"glTF accessor {i}"
        if not isinstance(accessor, dict):
            raise LoadError(f"{what} is not an object", path, corrupt)
        count, kind, shape = (accessor.get(k) for k in ("count", "componentType", "type"))
        if not _whole(count):
            raise LoadError(f"{what} has no valid count", path, corrupt)
        if not isinstance(kind, int) or kind not in DTYPES:
            raise LoadError(f"{what} has an unknown componentType {str(kind)[:40]}", path, corrupt)
        if not isinstance(shape, str) or shape not in SHAPES:
            raise LoadError(f"{what} has an unknown type {str(shape)[:40]!r}", path, corrupt)
        if "bufferView" not in accessor:
            continue  # zeros, or sparse values: nothing to read
        index, start = accessor["bufferView"], accessor.get("byteOffset", 0)
        if not _whole(index) or index >= len(views):
            raise LoadError(
                f"{what} refers to bufferView {str(index)[:40]}, but there are {len(views)}",
                path,
                corrupt,
            )
        if not _whole(start):
            raise LoadError(f"{what} has no valid byteOffset", path, corrupt)
        row = math.prod(SHAPES[shape]) * int(DTYPES[kind][-1])
        view, stride = views[index], views[index].get("byteStride")
        if "byteStride" in view and not (_whole(stride) and 4 <= stride <= 252):
            raise LoadError(
                f"glTF bufferView {index} (read by {what}) has a byteStride of "
                f"{str(stride)[:40]}: it must be a whole number of bytes from 4 to 252",
                path,
                corrupt,
            )
        length = count * row if stride is None else (count - 1) * stride + row
        if length < 0 or start + length > view["byteLength"]:
            rows = f"{count:,} {shape} rows of {row} bytes" + (
                "" if stride is None else f", {stride} bytes apart"
            )
            raise LoadError(
                f"{what} reaches past the end of bufferView {index}: {rows} from byte "
                f"{start:,} need {start + max(length, row):,} bytes, the view has "
                f"{view['byteLength']:,}",
                path,
                corrupt,
            )


def _check_data(uri: str, length: int, what: str, path: Path, corrupt: str) -> None:
    """A data: URI holds base64 (as trimesh reads it) of at least `length` bytes."""
    start = uri.find("base64,")
    if start < 0:
        raise LoadError(
            f"{what} is a data: URI without base64 data ({uri[:40]}...)",
            path,
            "glTF embeds buffers as base64; the file is corrupt or was written wrongly",
        )
    try:
        have = len(base64.b64decode(uri[start + 7 :]))
    except (binascii.Error, ValueError) as exc:
        raise LoadError(
            f"{what} is a data: URI that is not valid base64 ({first_line(exc)})", path, corrupt
        ) from None
    if have < length:
        raise LoadError(
            f"{what} is a data: URI of {have:,} bytes, fewer than its byteLength of {length:,}",
            path,
            corrupt,
        )


def _local_file(path: Path, uri: str) -> Path | None:
    """The file a relative glTF URI names, or None if there is none."""
    from urllib.parse import unquote

    for name in (uri, unquote(uri)):
        candidate = path.parent / name
        if candidate.is_file():
            return candidate
    return None
