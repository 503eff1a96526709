"""The options of `orbitview render`: its parser, its help, and the checks of what it is
given, before anything is read (`batch.py` runs what they ask for)."""

from __future__ import annotations

import argparse
from pathlib import Path

from orbitview.camera.views import VIEW_NAMES
from orbitview.dataset.jobs import DEFAULT_ELEVATION_DEG, DEFAULT_VIEWS
from orbitview.errors import OrbitviewError
from orbitview.mesh.normals import DEFAULT_CREASE_DEG

#: Worker processes by default: one per core, but each holds a context and a mesh.
MAX_DEFAULT_JOBS = 8

DESCRIPTION = """\
Render views around each mesh into a folder of PNGs: a ring of --views N around the up
axis (STEM_000.png, STEM_001.png, ...), or the standard views that --view names
(STEM_iso.png). A worker process per core; each loads a mesh once for all its views.
A rerun renders only the views missing from --out (--force: all of them again), and
OUT/manifest.jsonl records each view's mesh, camera and matrices as it is written. A
worker that crashes or passes --timeout on a file is replaced; --ray runs it on Ray."""

EPILOG = """\
examples:
  orbitview render meshes/ --out thumbs/    8 views of every mesh in meshes/
  orbitview render -r meshes/ --out thumbs/ ... and in its subfolders
  orbitview render 'scans/**/*.ply' --out thumbs/
                                            the files a glob matches (** spans folders)
  orbitview render part.stl scan.ply --views 36 --size 256x256 --out views/
  orbitview render meshes/ --view iso --out thumbs/
                                            one iso thumbnail per mesh
  orbitview render meshes/ --view front --view top --flat --wireframe --out sheets/
  orbitview render meshes/ --out thumbs/ --strict
                                            stop at the first file that fails
  orbitview render --from index.txt --views 24 --out dataset/
                                            the meshes a list names (- reads stdin);
                                            run it again to finish an interrupted run
  orbitview render -r data/ --depth --mask --manifest views.parquet --out views/
                                            with a 16-bit depth PNG and a mask per view
  orbitview render -r /shared/meshes --out /shared/views --ray head:6379
                                            on a Ray cluster (every node sees /shared)
  orbitview render 's3://bucket/meshes/*.glb' --out s3://bucket/views
                                            URLs, through fsspec
  orbitview render -r meshes/ --timeout 600 --out thumbs/
                                            give up on a file after 10 minutes

exit status:
  0    every file was rendered
  2    a file was skipped (it could not be read, or its PNGs could not be written; the
       others are still rendered unless --strict stopped there), no mesh files were
       found, or an option is wrong; stderr says which
  1    an internal error (please report it; --debug shows the traceback)
  130  interrupted (Ctrl-C)
"""


def build_parser() -> argparse.ArgumentParser:
    from orbitview.cli.options import (
        Parser,
        add_loading_options,
        add_surface_options,
        add_up_option,
        finite_number,
        non_negative_number,
        parse_color,
        parse_size,
    )

    parser = Parser(
        prog="orbitview render",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "inputs",
        nargs="*",
        metavar="DIR_OR_FILE",
        help="mesh files, folders and globs ('meshes/**/*.stl', quoted): a folder stands "
        "for its files with an extension orbitview reads (.stl, .obj, .ply, .glb, .3mf, ...)",
    )
    parser.add_argument(
        "-r",
        "--recursive",
        action="store_true",
        help="search the folders given in their subfolders too",
    )
    parser.add_argument(
        "--from",
        dest="lists",
        action="append",
        default=[],
        metavar="LIST",
        help="also the files and folders this text file names, one a line (blank lines and "
        "lines starting with # skipped; relative paths from the current folder); - reads "
        "stdin; repeatable",
    )
    parser.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output folder (made if missing), or a URL fsspec writes (s3://, gs://, ...)",
    )
    parser.add_argument(
        "--manifest",
        type=Path,
        metavar="FILE.parquet",
        help='also write the manifest as a Parquet table (pip install "orbitview[parquet]"), '
        "each row a view or a failed file; OUT/manifest.jsonl stays the record a rerun "
        "resumes from",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="render every view again (by default a PNG already in --out is kept: PNGs "
        "are written whole or not at all, so one there is complete)",
    )
    parser.add_argument(
        "--views",
        type=int,
        default=None,
        metavar="N",
        help=f"views per mesh, evenly around its up axis (default {DEFAULT_VIEWS})",
    )
    parser.add_argument(
        "--view",
        action="append",
        choices=VIEW_NAMES,
        metavar="NAME",
        help="render this standard view instead of the ring, framed as orbitview --view NAME "
        "frames it; repeat it for several (one of: " + ", ".join(VIEW_NAMES) + ")",
    )
    parser.add_argument(
        "--size",
        type=parse_size,
        default=(512, 512),
        metavar="WxH",
        help="image size (default 512x512)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help=f"worker processes (default: one per core, at most "
        f"{MAX_DEFAULT_JOBS} and one per mesh)",
    )
    add_up_option(parser, "models'")
    parser.add_argument(
        "--elevation",
        type=finite_number,
        default=None,
        metavar="DEG",
        help=f"camera height of the ring above the equator (default {DEFAULT_ELEVATION_DEG:g})",
    )
    parser.add_argument(
        "--background",
        type=parse_color,
        metavar="COLOR",
        help="solid background: a name, #rrggbb or r,g,b (default: gradient)",
    )
    add_surface_options(parser, crease_default=DEFAULT_CREASE_DEG)
    parser.add_argument(
        "-k",
        "--keep-going",
        dest="strict",
        action="store_false",
        default=False,
        help="report a bad file and render the others (the default; the exit status is still 2)",
    )
    parser.add_argument(
        "--strict",
        dest="strict",
        action="store_true",
        help="stop at the first bad file (exit status 2); the last of the two given wins",
    )
    parser.add_argument(
        "--depth",
        nargs="?",
        const="png",
        choices=("png", "npy"),
        help="also a depth image per view, STEM_000_depth.png: 16-bit, depth = value * the "
        "manifest's depth_scale (model units along the view axis, 0 where no model is); "
        "--depth npy: float32 depths in model units, STEM_000_depth.npy",
    )
    parser.add_argument(
        "--mask",
        nargs="?",
        const="png",
        choices=("png", "npy"),
        help="also a mask per view, STEM_000_mask.png: 255 where the model is, else 0; "
        "--mask npy: a boolean array",
    )
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        default=None,
        metavar="ADDRESS",
        help='render on a Ray cluster (pip install "orbitview[ray]"): ADDRESS is the '
        "head node's (host:port, ray://host:port, or auto for RAY_ADDRESS); without it, "
        "a local Ray started for the run. --jobs then counts Ray actors (default: one per "
        "CPU of the cluster)",
    )
    parser.add_argument(
        "--timeout",
        type=non_negative_number,
        default=0,
        metavar="SECONDS",
        help="give up on a file whose views take longer than this in all (its worker "
        "process is replaced, the file reported as failed); default 0: no limit",
    )
    add_loading_options(parser)
    return parser


def check_options(args: argparse.Namespace) -> None:
    """Refuse what would be ignored or meaningless; fill in the ring's defaults."""
    if args.view and (args.views is not None or args.elevation is not None):
        raise OrbitviewError(
            "--view renders standard views, in place of the ring of --views and --elevation",
            hint="give one or the other",
        )
    if args.manifest is not None:
        from orbitview.dataset.manifest import import_pyarrow

        if args.manifest.suffix.lower() != ".parquet":
            raise OrbitviewError(
                "--manifest writes a Parquet table",
                args.manifest,
                "name it FILE.parquet (OUT/manifest.jsonl is always written)",
            )
        import_pyarrow()  # missing: say so before anything is read
    if args.ray is not None:
        from orbitview.dataset.onray import ADDRESS_PATTERN, LOCAL, import_ray

        if not ADDRESS_PATTERN.fullmatch(args.ray):  # `--ray meshes/`: a path, not an address
            args.inputs.append(Path(args.ray))
            args.ray = LOCAL
        import_ray()  # missing: say so before anything is read
    args.views = DEFAULT_VIEWS if args.views is None else args.views
    args.elevation = DEFAULT_ELEVATION_DEG if args.elevation is None else args.elevation
    if args.views < 1 or (args.jobs is not None and args.jobs < 1):
        raise OrbitviewError("--views and --jobs must be at least 1")
