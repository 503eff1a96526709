"""`orbitview render`: its options parsed into a `DatasetConfig`, `render_dataset` run
with a progress bar of views on stderr (each failed file a line above it), and a summary
line; the exit status says whether every file was rendered."""

from __future__ import annotations

import sys
from typing import Any

from orbitview.cli.render_options import build_parser, dataset_config
from orbitview.dataset.batch import DatasetProgress, DatasetTally, Interrupted
from orbitview.errors import EXIT_BAD_INPUT, EXIT_OK, counted, format_error

#: The exit status after Ctrl-C, as a shell reports a program SIGINT ended.
EXIT_INTERRUPTED = 130

#: Seconds of listing before its count is shown.
LISTING_DELAY = 0.5


class ProgressBar(DatasetProgress):
    """The views as a tqdm bar on stderr, with the rate and the time left."""

    def __init__(self) -> None:
        self.bar: Any = None
        self.listing: Any = None  # the count of files found, while the inputs are listed

    def listed(self, files: int) -> None:
        if self.listing is None:  # shown only if listing takes a while (a huge folder)
            from orbitview.io.progress import progress_bar

            self.listing = progress_bar(
                None, None, "orbitview render: listing", "file", LISTING_DELAY
            )
        self.listing.update(files - self.listing.n)

    def start(self, views: int) -> None:
        from orbitview.io.progress import progress_bar

        if self.listing is not None:
            self.listing.close()
        self.bar = progress_bar(None, views, "orbitview render", "view")

    def advance(self, views: int) -> None:
        if self.bar.initial or self.bar.n:
            self.bar.update(views)
            return
        # The first views: the clock starts now, not when the workers (or Ray) were
        # started, so the first estimate of the time left is not the start-up's.
        self.bar.initial = self.bar.n = self.bar.last_print_n = views
        self.bar.unpause()
        self.bar.refresh()

    def failed(self, error: str) -> None:
        from tqdm import tqdm

        tqdm.write(format_error(error), file=sys.stderr)

    def close(self) -> None:
        self.bar.close()


def summary(tally: DatasetTally) -> str:
    """The run's last line: what was rendered, was there already, failed, was left."""
    text = (
        f"orbitview: rendered {counted(tally.rendered, 'view')} of "
        f"{counted(tally.meshes, 'mesh')} into {tally.out}"
    )
    if tally.already_there:
        text += f"; {counted(tally.already_there, 'view')} already there"
    if tally.failed:
        text += (
            f"; {counted(tally.failed, 'file')} skipped "
            f"({counted(tally.failed_views, 'view')} failed)"
        )
    if tally.stopped:
        left = tally.files - tally.done
        text += "; stopped at the first bad file (--strict)"
        text += f": {counted(left, 'file')} not rendered" if left else ""
    return text


def interrupted(stop: Interrupted, out: object) -> str:
    """The line after Ctrl-C: what was written, and how to go on."""
    return (
        f"orbitview: interrupted: {counted(stop.written, 'view')} of {stop.views:,} written "
        f"into {out}; run the same command again to render the rest (the views written "
        "are kept)"
    )


def main(argv: list[str]) -> int:
    """Entry point of `orbitview render`: 0 if every file was rendered, else 2."""
    from orbitview.dataset.render import render_dataset

    config = dataset_config(build_parser().parse_args(argv))
    try:
        tally = render_dataset(config, ProgressBar())
    except Interrupted as stop:
        print(interrupted(stop, config.out), file=sys.stderr)
        return EXIT_INTERRUPTED
    print(summary(tally), file=sys.stderr)
    return EXIT_OK if tally.ok else EXIT_BAD_INPUT
