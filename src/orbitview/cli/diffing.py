"""`orbitview A B --diff`: B coloured by its signed distance to A's surface, with the
summary on stderr; headless (`--screenshot`) here, the window in `app/`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from orbitview.errors import EXIT_OK, OrbitviewError


def check_diff(paths: list[Path], args: argparse.Namespace) -> None:
    """--diff compares exactly two files, in a window or one picture."""
    if not args.diff:
        raise OrbitviewError("--diff-range is for --diff", hint="add --diff, or leave it out")
    if len(paths) != 2:
        raise OrbitviewError(
            f"--diff compares two files, got {len(paths)}",
            hint="give the reference file, then the one to colour: orbitview a.stl b.stl --diff",
        )
    if args.turntable or args.tour is not None or args.watch:
        raise OrbitviewError(
            "--diff is for the window and --screenshot, not for videos or --watch",
            hint="leave out --turntable, --tour and --watch",
        )


def units_of(model: Any, args: argparse.Namespace) -> str:
    """`--units`, else what the file states, else "units" (as measure mode says them)."""
    from orbitview.app.inspect import MeasureMode

    return MeasureMode(args.units).unit_name(model)


def colour_by_comparison(reference: Any, model: Any, diff_range: float | None) -> tuple[str, float]:
    """Colour `model` (B) by its distance to `reference` (A), in place; returns the
    summary's line (in "units": the caller names them) and the colour bar's range."""
    from orbitview.mesh import distance

    result = distance.compare(distance.triangles(reference), distance.triangles(model))
    limit = diff_range or result.summary.max_abs or 1.0
    distance.color_by_distance(model, result.b_on_a.distance, limit)
    return result.summary, limit


def run_diff_screenshot(paths: list[Path], args: argparse.Namespace) -> int:
    """Headless: load both, compare, draw B coloured with the colour bar, write the image."""
    from orbitview.camera.views import resolve_up, start_camera
    from orbitview.cli.headless import check_image_name, draw_limit, load_model, write_picture
    from orbitview.cli.options import make_style
    from orbitview.gl.frame import ColorBar
    from orbitview.gl.offscreen import DEFAULT_SIZE, OffscreenRenderer

    size = args.size or DEFAULT_SIZE
    check_image_name(args.screenshot)
    reference, model = load_model(paths[0], args), load_model(paths[1], args)
    summary, limit = colour_by_comparison(reference, model, args.diff_range)
    units = units_of(model, args)
    print(f"orbitview: {summary.text(units)}", file=sys.stderr, flush=True)
    camera = start_camera(model.bounds, args.view, resolve_up(args.up, model.up), size[0] / size[1])
    with OffscreenRenderer(size) as offscreen:
        offscreen.style = make_style(args)
        offscreen.renderer.checkpoint = draw_limit(paths[1], args.draw_timeout)
        offscreen.set_model(model, let_go=True)
        image = offscreen.render(camera, colorbar=ColorBar(limit, units))
    write_picture(image, args.screenshot)
    return EXIT_OK
