"""Option parsing shared by `orbitview` and `orbitview render`: a parser whose usage
errors are one line, and the types and styles both commands' options use (the options
themselves are rows of schema.py)."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from orbitview.errors import EXIT_BAD_INPUT

NAMED_COLORS = {
    "white": (1.0, 1.0, 1.0),
    "black": (0.0, 0.0, 0.0),
    "grey": (0.5, 0.5, 0.5),
    "gray": (0.5, 0.5, 0.5),
    "lightgrey": (0.83, 0.83, 0.83),
    "darkgrey": (0.25, 0.25, 0.25),
    "blue": (0.10, 0.20, 0.45),
}


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"orbitview: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


#: The biggest image side: anti-aliasing draws 2x2 samples a pixel, so memory grows fast.
MAX_SIDE = 8192
#: The most frames a video may have (an hour at 30 frames a second).
MAX_FRAMES = 108_000


def parse_size(text: str) -> tuple[int, int]:
    """'1280x720' -> (1280, 720)."""
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, got {text!r}") from None
    if not (0 < width <= MAX_SIDE and 0 < height <= MAX_SIDE):
        raise argparse.ArgumentTypeError(
            f"size must be 1..{MAX_SIDE} pixels a side, got {text!r} (a 2x2-supersampled "
            f"{MAX_SIDE}x{MAX_SIDE} frame already takes about 3 GB)"
        )
    return width, height


def finite_number(text: str) -> float:
    """A float that is not NaN or infinite (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def number_between(low: float, high: float, unit: str) -> Callable[[str], float]:
    """An argparse type: a finite number from `low` to `high`."""

    def parse(text: str) -> float:
        value = finite_number(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {low:g} to {high:g} {unit}, got {text!r}")
        return value

    return parse


def positive_number(text: str) -> float:
    value = finite_number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number above 0, got {text!r}")
    return value


def non_negative_number(text: str) -> float:
    value = finite_number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected 0 or more, got {text!r}")
    return value


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def parse_color(text: str) -> tuple[float, float, float]:
    """'white', '#202830' or '0.1,0.2,0.3' -> an sRGB triple in 0..1."""
    value = text.strip().lower()
    if value in NAMED_COLORS:
        return NAMED_COLORS[value]
    try:
        if value.startswith("#") and len(value) == 7:
            return tuple(int(value[i : i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore
        parts = tuple(float(p) for p in value.split(","))
        if len(parts) == 3 and all(0.0 <= p <= 1.0 for p in parts):
            return parts  # type: ignore[return-value]
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(
        f"colour must be a name ({', '.join(NAMED_COLORS)}), #rrggbb or r,g,b in 0..1, got {text!r}"
    )


def parse_section(text: str) -> Any:
    """`x=0.5` (the plane x = 0.5, cutting away x > 0.5) or `PX,PY,PZ,NX,NY,NZ` (a point
    and a normal, cutting away the side the normal points to), in the file's coordinates:
    a `gl.frame.Section`."""
    from orbitview.mesh.section import AXES, Section

    try:
        axis, equals, value = text.strip().lower().partition("=")
        if equals:
            if axis.strip() not in AXES:
                raise ValueError(axis)
            return Section.along(axis.strip(), finite_number(value))
        numbers = [float(part) for part in text.split(",")]
        if len(numbers) != 6:
            raise ValueError(text)
        return Section(tuple(numbers[:3]), tuple(numbers[3:]))
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(
            "a section plane is AXIS=VALUE (x=0.5 cuts away x > 0.5) or PX,PY,PZ,NX,NY,NZ "
            f"(a point and a non-zero normal, finite numbers), got {text!r}"
        ) from None


def make_style(args: argparse.Namespace) -> Any:
    from orbitview.gl.frame import RenderStyle

    style = RenderStyle(wireframe=args.wireframe, flat_shading=args.flat, section=args.section)
    if args.point_size is not None:
        style.point_size = args.point_size
    return style.with_background(args.background) if args.background else style


def crease_deg(args: argparse.Namespace) -> float:
    """The crease angle `--crease` asks for (its default: the loader's)."""
    return args.crease


def loading_crease_deg(args: argparse.Namespace) -> float:
    """The crease angle a headless render loads with: under --flat every pixel takes its
    normal from its facet, so none are computed (0: no weld, no smoothing groups)."""
    return 0.0 if args.flat else crease_deg(args)


_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def parse_bytes(text: str) -> int | None:
    """'500M', '8G', '123456' -> bytes; '0' -> None (no limit)."""
    value = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = value[-1:] if value[-1:] in _UNITS else ""
    try:
        number = float(value[: len(value) - len(unit)])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a size such as 500M or 8G, got {text!r}"
        ) from None
    if not math.isfinite(number) or number < 0:
        raise argparse.ArgumentTypeError(f"expected a size of 0 or more, got {text!r}")
    return int(number * _UNITS[unit]) or None


def pictures_dir(environ: Mapping[str, str] | None = None) -> Path:
    """The window's screenshot folder by default: the desktop's pictures folder
    (XDG_PICTURES_DIR in user-dirs.dirs, or that variable), else ~/Pictures, else the
    current folder; the current folder alone would put screenshots into a source tree."""
    environ = os.environ if environ is None else environ
    home = Path(environ.get("HOME") or Path.home())
    candidates = [_xdg_pictures_dir(environ, home), environ.get("XDG_PICTURES_DIR")]
    for candidate in [*candidates, home / "Pictures"]:
        if candidate and os.path.isdir(candidate):  # False, not an error, for a locked path
            return Path(candidate)
    return Path.cwd()


def _xdg_pictures_dir(environ: Mapping[str, str], home: Path) -> Path | None:
    """XDG_PICTURES_DIR as `xdg-user-dirs` writes it: `"$HOME/Pictures"` or an absolute
    path, in `$XDG_CONFIG_HOME/user-dirs.dirs` (by default `~/.config`)."""
    config = Path(environ.get("XDG_CONFIG_HOME") or home / ".config") / "user-dirs.dirs"
    try:
        text = config.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    found = re.findall(r'^\s*XDG_PICTURES_DIR\s*=\s*"([^"]*)"', text, re.M)
    if not found:
        return None
    value = found[-1]  # the shell that sources the file keeps the last one
    if value == "$HOME":  # what xdg-user-dirs writes for "no pictures folder"
        return home
    if value.startswith("$HOME/"):
        return home / value.removeprefix("$HOME/")
    return Path(value) if value.startswith("/") else None
