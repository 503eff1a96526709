"""The video writers: frames to MP4, GIF or numbered PNGs, for turntables and tours.

Frames (from `orbitview.gl.sequence.render_path`, the mesh uploaded once) are written as
they come: memory does not grow with the frame count (ffmpeg takes MP4 frames one by one,
and GIFs are written frame by frame here, where Pillow's save would hold them all).
Writers never leave a broken file: MP4 and GIF go to a temporary name beside the target
and are renamed only when complete, so Ctrl-C leaves no file; numbered PNGs are each
written whole.
"""

from __future__ import annotations

import errno
import itertools
import os
import struct
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from orbitview.errors import OrbitviewError, counted, warn
from orbitview.io.image import new_partial, save_png

DEFAULT_FRAMES = 120
DEFAULT_FPS = 30


def output_kind(output: Path) -> str:
    """'mp4', 'gif' or 'png' (a numbered pattern), from the output name."""
    name = str(output)
    if "%" in name:
        try:
            name % 0
        except (TypeError, ValueError):
            raise OrbitviewError(
                "the frame pattern must hold one %d or %04d", output, "e.g. frames/spin_%04d.png"
            ) from None
        if not name.lower().endswith(".png"):
            raise OrbitviewError(
                "numbered frames are written as PNG", output, "end the pattern with .png"
            )
        return "png"
    suffix = Path(name).suffix.lower()
    if suffix in (".mp4", ".gif"):
        return suffix[1:]
    raise OrbitviewError(
        f"cannot write video as '{suffix or 'no extension'}'",
        output,
        "use .mp4, .gif or a %04d.png pattern",
    )


def check_writer(output: Path) -> str:
    """The output kind, after checking that what writes it is installed."""
    kind = output_kind(output)
    if kind == "mp4":
        try:
            import imageio  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise OrbitviewError(
                "writing .mp4 needs the packages imageio and imageio-ffmpeg",
                output,
                "pip install 'orbitview[video]', or write .gif or a %04d.png pattern",
            ) from None
    return kind


def write_frames(frames: Iterable[np.ndarray], output: Path, fps: float, total: int) -> Path:
    """Write (h, w, 3) uint8 frames to `output`; a progress bar goes to stderr."""
    from orbitview.io.progress import progress_bar

    output = Path(output)
    kind = output_kind(output)
    first = Path(str(output) % 0) if kind == "png" else output
    first.parent.mkdir(parents=True, exist_ok=True)
    progress = progress_bar(frames, total, f"orbitview: {output.name}", "frame")
    if kind == "png":
        try:
            return _write_pngs(progress, output, total)
        finally:
            progress.close()
    # A new hidden file of a name no other process uses, made exclusively (a link planted
    # beside the output is never written through); the encoder writes into it by name.
    handle, tmp = new_partial(output)
    handle.close()
    try:
        if kind == "mp4":
            _write_mp4(progress, tmp, fps)
        else:
            _write_gif(progress, tmp, fps)
        os.replace(tmp, output)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        progress.close()
    return output


def _write_pngs(frames: Iterator[np.ndarray], pattern: Path, total: int) -> Path:
    index = -1
    try:
        for index, frame in enumerate(frames):
            save_png(frame, Path(str(pattern) % index))
    except KeyboardInterrupt:  # unlike a video, the frames written so far are usable
        written = sum(Path(str(pattern) % i).exists() for i in range(index + 1))
        warn(f"interrupted after {written:,} of {counted(total, 'frame')}; those stay", pattern)
        raise
    return pattern


def _write_mp4(frames: Iterator[np.ndarray], path: Path, fps: float) -> None:
    import imageio.v2 as imageio

    # H.264 wants even sizes; macro_block_size=2 pads odd ones instead of rescaling.
    writer = imageio.get_writer(
        str(path),
        format="FFMPEG",
        mode="I",
        fps=fps,
        codec="libx264",
        quality=8,
        pixelformat="yuv420p",
        macro_block_size=2,
        ffmpeg_log_level="quiet",  # its errors become one line of ours
    )
    try:
        for frame in frames:
            writer.append_data(frame)
    finally:
        writer.close()
    if not mp4_is_complete(path):  # ffmpeg reports a full disk only in its own log
        raise OSError(
            errno.ENOSPC if _disk_is_full(path) else errno.EIO,
            "No space left on device"
            if _disk_is_full(path)
            else "ffmpeg stopped before the end of the video",
        )


def mp4_is_complete(path: Path) -> bool:
    """Whether the MP4 file's top-level boxes fill it exactly and include the 'moov' index
    (a video cut short by a full disk has none, and no player opens it)."""
    size, at, seen = path.stat().st_size, 0, set()
    with open(path, "rb") as handle:
        while at + 8 <= size:
            handle.seek(at)
            header = handle.read(16)
            length, kind = int.from_bytes(header[:4], "big"), header[4:8]
            if length == 1 and len(header) == 16:
                length = int.from_bytes(header[8:16], "big")
            elif length == 0:
                length = size - at
            if length < 8 or at + length > size:
                return False
            seen.add(kind)
            at += length
    return at == size and b"moov" in seen


def _disk_is_full(path: Path) -> bool:
    import shutil

    return shutil.disk_usage(path.parent).free < (1 << 20)


#: The palette index a GIF frame leaves transparent: frames have 255 colours, 0-254.
GIF_KEEP = 255


def _write_gif(frames: Iterable[np.ndarray], path: Path, fps: float) -> None:
    """A looping GIF written a frame at a time, so that only the frame in hand and the one
    before it are in memory (Pillow's save(append_images=...) holds every frame)."""
    frames = iter(frames)
    first = next(frames, None)
    if first is None:
        raise OrbitviewError("no frames to write", path)
    # In hundredths of a second; at least 2, since viewers slow shorter delays to 10.
    delay = max(round(1000.0 / fps), 20) // 10
    with open(path, "wb") as handle:
        handle.write(_gif_header(first.shape[1], first.shape[0]))
        shown = None  # what a viewer shows once the frames so far are drawn
        for frame in itertools.chain([first], frames):
            image = _quantized(frame)
            # Its colours, one uint32 a pixel: comparing frames is one test a pixel.
            pixels = np.asarray(image.convert("RGBA")).view(np.uint32)[..., 0]
            handle.write(_gif_frame(image, pixels, shown, delay))
            shown = pixels
        handle.write(b";")  # the trailer


def _gif_header(width: int, height: int) -> bytes:
    """GIF89a's logical screen, with no global colour table (each frame brings its own),
    and the NETSCAPE2.0 extension that loops forever."""
    screen = struct.pack("<6sHHBBB", b"GIF89a", width, height, 0x70, 0, 0)
    return screen + b"!\xff\x0bNETSCAPE2.0" + struct.pack("<BBHB", 3, 1, 0, 0)


#: A pixel whose nearest palette colour is this close (0-255, per channel) keeps it
#: undithered: the flat background stays clean, and the same from frame to frame.
GIF_EXACT = 2


def _quantized(frame: np.ndarray) -> Any:
    """The frame in 255 colours of its own (one palette per frame follows the shading
    better than one for the whole video), its palette padded to 256 for `GIF_KEEP`. The
    palette is a median cut refined by a k-means pass; pixels it does not hold closely
    (a shaded surface's smooth ramps) are dithered, which would otherwise show as bands."""
    from PIL import Image

    image = Image.fromarray(frame)
    nearest = image.quantize(colors=255, method=Image.Quantize.MEDIANCUT, kmeans=1)
    dithered = np.asarray(image.quantize(palette=nearest, dither=Image.Dither.FLOYDSTEINBERG))
    palette = nearest.getpalette()[: 3 * GIF_KEEP]
    colors = np.array(palette + [0] * (3 * GIF_KEEP - len(palette)), dtype=np.int16)
    indices = np.asarray(nearest)
    error = np.abs(colors.reshape(-1, 3)[indices] - frame).max(axis=-1)
    result = Image.fromarray(np.where(error <= GIF_EXACT, indices, dithered).astype(np.uint8), "P")
    result.putpalette(palette + [0] * (768 - len(palette)))
    return result


def _gif_frame(image: Any, pixels: np.ndarray, shown: np.ndarray | None, delay: int) -> bytes:
    """One frame: after the first, only the box that changed, its unchanged pixels
    transparent, as Pillow's own writer does (a turntable's background is written once)."""
    from PIL import Image

    left, top = 0, 0
    if shown is not None:
        changed = shown != pixels
        left, top, right, bottom = _bounding_box(changed)
        image = image.crop((left, top, right, bottom))
        image.paste(GIF_KEEP, mask=Image.fromarray(~changed[top:bottom, left:right]))
    # Graphic control extension: disposal 1 (drawn over what is shown), delay, the
    # transparent index; image descriptor with a local colour table of 256; LZW data (its
    # code size, Pillow's sub-blocks, the empty block that ends them).
    control = struct.pack("<3sBHBB", b"!\xf9\x04", 4 | (shown is not None), delay, GIF_KEEP, 0)
    descriptor = struct.pack("<BHHHHB", 0x2C, left, top, *image.size, 0x80 | 7)
    return b"".join(
        (control, descriptor, bytes(image.getpalette()), b"\x08", image.tobytes("gif", "P"), b"\0")
    )


def _bounding_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) of the true pixels; the top-left pixel where there are
    none, so that a frame equal to the one before still counts and keeps its time."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return 0, 0, 1, 1
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1
