"""The optional packages of dataset rendering (the `parquet` and `ray` extras): each
imported when a run asks for it, or an error that names what to install, said before
anything is read."""

from __future__ import annotations

from typing import Any

from orbitview.errors import OrbitviewError


def import_pyarrow() -> Any:
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise OrbitviewError(
            "a Parquet manifest needs pyarrow, which is not installed",
            hint='pip install "orbitview[parquet]"',
        ) from None
    return pyarrow


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise OrbitviewError(
            "--ray needs Ray, which is not installed",
            hint='pip install "orbitview[ray]"',
        ) from None
    return ray
