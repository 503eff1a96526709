"""The `orbitview` command: open a window, or render headless to a PNG.

Start-up is kept cheap: only argparse is imported up front; trimesh, moderngl and glfw
load when the command needs them. Every user-facing failure is one line on stderr and
exit status 2; internal errors exit 1; `--debug` shows the traceback.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from orbitview import __version__
from orbitview.cli.options import (
    MAX_FRAMES,
    Parser,
    add_loading_options,
    add_surface_options,
    add_up_option,
    crease_deg,
    make_style,
    non_negative_number,
    number_between,
    parse_color,
    parse_size,
    pictures_dir,
    positive_number,
)
from orbitview.errors import (
    EXIT_INTERNAL,
    OrbitviewError,
    print_error,
)
from orbitview.mesh import kernels

EXAMPLES = """\
examples:
  orbitview                               open the bundled model in a window
  orbitview bunny.ply                     open a mesh (any format trimesh reads)
  orbitview meshes/                       every mesh in a folder: Left/Right step through
  orbitview part.stl --view iso           start from a standard view
  orbitview part.stl --screenshot out.png --size 1280x720
                                          render headless (EGL) to a PNG, no display needed
  orbitview scan.ply --screenshot s.png --background white --wireframe
  orbitview part.stl --turntable --frames 120 --output spin.mp4
                                          a seamless 360-degree video (also .gif, %04d.png)
  orbitview scan.ply --tour views.json --frames 180 --output tour.mp4
                                          a smooth SQUAD tour through saved views
  orbitview render meshes/ --views 8 --out thumbs/ --jobs 2
                                          8 views around every mesh in a folder, 2 workers
"""


def build_parser() -> argparse.ArgumentParser:
    from orbitview.app.keys import bindings_text
    from orbitview.camera.views import VIEW_NAMES

    parser = Parser(
        prog="orbitview",
        usage="orbitview [FILE_OR_FOLDER ...] [options]\n"
        "       orbitview render DIR_OR_FILE ... --out DIR [options]  (batch views; "
        "orbitview render --help)",
        description="A fast 3D mesh viewer: quaternion trackball window, headless EGL renders.",
        epilog=f"{EXAMPLES}\nin the window:\n{bindings_text()}\n",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "files",
        nargs="*",
        metavar="FILE_OR_FOLDER",
        help="mesh files, or folders of them (searched recursively), to open "
        "(default: the bundled model)",
    )
    parser.add_argument(
        "--screenshot",
        metavar="IMAGE",
        type=Path,
        help="render headless to this image and exit (no window, no display): PNG, or "
        "JPEG, WebP, BMP or TIFF by the extension (.jpg, .webp, ...); its folder must exist",
    )
    parser.add_argument(
        "--size",
        type=parse_size,
        metavar="WxH",
        help="window or image size in pixels (default 1280x800 window, 1280x720 image)",
    )
    parser.add_argument(
        "--background",
        type=parse_color,
        metavar="COLOR",
        help="solid background: a name, #rrggbb or r,g,b (default: gradient)",
    )
    parser.add_argument(
        "--view",
        choices=VIEW_NAMES,
        default=None,
        help="the starting standard view (default iso: from above, three-quarter)",
    )
    add_up_option(parser)
    add_surface_options(parser, crease_default=None)
    # The range and default are renderer.POINT_SIZE_RANGE and DEFAULT_POINT_SIZE (not
    # imported here: the renderer imports moderngl, which --help does not need).
    parser.add_argument(
        "--point-size",
        type=number_between(1, 40, "pixels"),
        default=None,
        metavar="PIXELS",
        help="size of the points of point clouds (default 3; + and - change it in the window)",
    )
    video = parser.add_argument_group(
        "video (headless)",
        "--output, --frames, --fps and --loop are for --turntable and --tour only\n"
        "(anywhere else they are an error, not ignored)",
    )
    video.add_argument(
        "--turntable",
        action="store_true",
        help="render a 360-degree turn about the model's up axis to --output",
    )
    video.add_argument(
        "--tour",
        type=Path,
        metavar="VIEWS.json",
        help="render a smooth tour through saved views to --output",
    )
    video.add_argument(
        "--output",
        type=Path,
        metavar="FILE",
        help="video file: .mp4, .gif, or a PNG pattern such as f_%%04d.png",
    )
    video.add_argument(
        "--frames",
        type=int,
        default=None,
        metavar="N",
        help=f"number of frames (default 120, at most {MAX_FRAMES:,})",
    )
    video.add_argument(
        "--fps", type=positive_number, default=None, help="frames per second (default 30)"
    )
    video.add_argument(
        "--loop", action="store_true", help="close the tour: its end runs back into its first view"
    )
    video.add_argument(
        "--elevation",
        type=number_between(-90, 90, "degrees"),
        default=None,
        metavar="DEG",
        help="the turntable's height above the model's equator (default: the start view's, "
        "35 for iso)",
    )
    window = parser.add_argument_group("window")
    window.add_argument(
        "--no-inertia", action="store_true", help="no spinning on after a flick of the mouse"
    )
    window.add_argument(
        "--transition-ms",
        type=non_negative_number,
        default=350.0,
        metavar="MS",
        help="length of animated view changes (default 350, 0 = jump)",
    )
    window.add_argument(
        "--screenshot-dir",
        type=Path,
        metavar="DIR",
        help="where the screenshot key (P, F12) writes (default: your pictures folder, "
        "XDG_PICTURES_DIR in ~/.config/user-dirs.dirs or ~/Pictures, else the current folder)",
    )
    window.add_argument(
        "--views",
        type=Path,
        metavar="JSON",
        help="bookmarks file: loaded at start, saved on change",
    )
    add_loading_options(parser)
    parser.add_argument(
        "--debug", action="store_true", help="show tracebacks of errors (for bug reports)"
    )
    parser.add_argument(
        "--version",
        action="version",
        version=f"orbitview {__version__} ({kernels.description()})",
    )
    return parser


def reject_video_options(args: argparse.Namespace) -> None:
    """Without --turntable or --tour, the options only a video reads are an error: a
    screenshot or a window that silently ignored --frames 300 would look like a bug."""
    if args.output is not None:
        raise OrbitviewError(
            "--output writes a video: it needs --turntable or --tour",
            args.output,
            "add --turntable, or use --screenshot for a picture",
        )
    given = [
        name
        for name, value in (
            ("--frames", args.frames),
            ("--fps", args.fps),
            ("--loop", args.loop),
            ("--elevation", args.elevation),
        )
        if value not in (None, False)
    ]
    if given:
        one = len(given) == 1
        names = given[0] if one else f"{', '.join(given[:-1])} and {given[-1]}"
        raise OrbitviewError(
            f"{names} {'is' if one else 'are'} for --turntable and --tour videos",
            hint=f"add --turntable or --tour, or leave {'it' if one else 'them'} out",
        )


def viewer_options(args: argparse.Namespace) -> dict[str, Any]:
    """Viewer options from the command line."""
    return {
        "style": make_style(args),
        "view": args.view,
        "up": args.up,
        "crease_deg": crease_deg(args),
        "inertia": not args.no_inertia,
        "transition": args.transition_ms / 1000.0,
        "screenshot_dir": args.screenshot_dir or pictures_dir(),
        "views_file": args.views,
        "load_timeout": args.load_timeout,
        "max_unpacked": args.max_unpacked,
    }


def run_window(paths: list[Path], args: argparse.Namespace) -> int:
    """Interactive: hand over to the GLFW window."""
    try:
        from orbitview.app import window
    except ImportError:
        raise OrbitviewError(
            "the interactive window is not available in this build",
            hint="use --screenshot OUT.png to render headless",
        ) from None
    return window.run(paths, args.size, **viewer_options(args))


class Terminated(SystemExit):
    """SIGTERM, raised in the main thread so that every `finally` runs: no partial file
    is left behind, as after Ctrl-C. Exit status 143, as the shell reports."""


def end_cleanly_on_sigterm() -> None:
    import signal

    def terminated(_signal: int, _frame: Any) -> None:
        print("orbitview: terminated", file=sys.stderr)
        raise Terminated(143)

    if signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
        signal.signal(signal.SIGTERM, terminated)


def main(argv: list[str] | None = None) -> int:
    """Entry point of `orbitview`; returns the exit status."""
    from orbitview.mesh.pages import use_one_malloc_arena

    argv = sys.argv[1:] if argv is None else list(argv)
    use_one_malloc_arena()  # the CLI owns its process: the library leaves this alone
    if argv[:1] == ["render"]:  # the batch command (a file named render: ./render)
        return _guarded(lambda: _batch(argv[1:]), debug="--debug" in argv)
    args = build_parser().parse_args(argv)
    return _guarded(lambda: _run(args), debug=args.debug)


def _batch(argv: list[str]) -> int:
    from orbitview.cli import batch

    end_cleanly_on_sigterm()
    return batch.main([a for a in argv if a != "--debug"])


def _run(args: argparse.Namespace) -> int:
    from orbitview.camera.views import DEFAULT_VIEW
    from orbitview.gl.resources import default_model_path

    paths = [Path(f) for f in args.files] or [default_model_path()]
    if args.view is None:
        args.view = DEFAULT_VIEW
    headless = args.screenshot is not None or args.turntable or args.tour is not None
    if headless and len(paths) > 1:
        raise OrbitviewError(
            "headless output takes one file", hint="render them one by one, or use orbitview render"
        )
    if headless:  # the window keeps SIGTERM's default: it waits in glfw, deaf to handlers
        end_cleanly_on_sigterm()
    if args.turntable or args.tour is not None:
        from orbitview.cli.headless import run_video

        return run_video(paths[0], args)
    reject_video_options(args)
    if args.screenshot is not None:
        from orbitview.cli.headless import run_screenshot

        return run_screenshot(paths[0], args)
    return run_window(paths, args)


def _guarded(action: Callable[[], int], debug: bool) -> int:
    """Run `action`, turning every failure into one line on stderr and an exit status."""
    try:
        return action()
    except OrbitviewError as error:
        if debug:
            traceback.print_exc()
        print_error(error)
        return error.exit_code
    except KeyboardInterrupt:
        print("orbitview: interrupted", file=sys.stderr)
        return 130
    except Exception as error:
        if debug:
            traceback.print_exc()
        print_error(
            f"internal error: {type(error).__name__}: {error} "
            "(run with --debug for the traceback, and please report it)"
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
