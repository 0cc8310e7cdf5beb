"""A whole split as one consolidated Zarr store (:mod:`windswarm.wind.zarrstore`)
==============================================================================

``windswarm export-zarr wind_data --split test --out winds_test.zarr`` writes the fields of
a split (or some ids) as one store with a leading ``field`` dimension, the layout of
:func:`windswarm.wind.open_dataset`. Plain xarray opens it lazily **without dask**::

    ds = xr.open_zarr("winds_test.zarr")        # or xr.open_dataset(..., engine="zarr")
    ds["u"].sel(field=8).isel(time=300).values  # reads one chunk of one field

Without dask, xarray gives ``open_zarr`` lazily indexed arrays (``chunks="auto"`` falls back
to none), so opening reads only the consolidated metadata. The store is Zarr format 2 (read
by zarr-python 2 and 3, zarr.js, netCDF-C's NCZarr) with consolidated metadata
(``.zmetadata``: one read opens it). Chunks are ``(1, FRAMES_PER_CHUNK, y, x)``: a frame read
costs one chunk of one field, a time series one chunk per ``FRAMES_PER_CHUNK`` frames.
Time is CF-encoded as in the netCDF files (datetime64 in plain xarray, ``time_s`` in seconds).

Needs ``zarr`` (``pip install -r environment.txt``, or ``pip install zarr==3.1.6`` next to the
light reader); the netCDF files stay the release, the store is a derived copy.

.. autosummary::

   export_zarr
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import sys
from pathlib import Path

log = logging.getLogger(__name__)

FRAMES_PER_CHUNK = 32
"""Frames per chunk along time (64 x 64 float32: 0.5 MB per chunk before compression)."""


def export_zarr(data_dir: str | Path, out: str | Path, split: str | None = None, ids=None) -> Path:
    """Write the fields of ``data_dir`` (all, one split or some ids) as a consolidated Zarr store.

    Parameters
    ----------
    data_dir : str or Path
        Folder with ``index.csv`` and the ``wind_XXX.nc`` files.
    out : str or Path
        The store (a folder, conventionally ``*.zarr``); replaced atomically if it exists.
    split : {"train", "test"}, optional
        Only the fields of this split (as recorded in ``index.csv``).
    ids : list of int, optional
        Only these field ids (overrides ``split``).

    Returns
    -------
    Path
        ``out``. Its variables and attributes are those of :func:`windswarm.wind.open_dataset`
        of the same fields, values bit for bit (float32).

    Raises
    ------
    WindFileError
        Naming the file or index at fault (see :func:`windswarm.wind.open_dataset`).
    """
    from windswarm.wind.catalog import open_dataset

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    ds = open_dataset(data_dir, split=split, ids=ids)
    try:
        ny, nx = ds.sizes["y"], ds.sizes["x"]
        frames = min(FRAMES_PER_CHUNK, ds.sizes["time"])
        for i, field_id in enumerate(ds["field"].values):
            one = ds.isel(field=[i]).load()  # one field in memory at a time
            for var in one.variables.values():
                var.encoding = {}  # the netCDF chunking and zlib do not apply to zarr
            if i == 0:
                encoding = {
                    name: {"chunks": (1, frames, ny, nx)}
                    for name in ("u", "v", "p", "vorticity")
                }  # fmt: skip
                encoding["reynolds_number"] = {"chunks": (1, ds.sizes["time"])}
                one.to_zarr(tmp, mode="w", zarr_format=2, consolidated=False, encoding=encoding)
            else:
                one.to_zarr(tmp, append_dim="field", zarr_format=2, consolidated=False)
            log.info("field %d written (%d of %d)", field_id, i + 1, ds.sizes["field"])
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        ds.close()
    import zarr

    zarr.consolidate_metadata(str(tmp), zarr_format=2)  # one metadata read opens the store
    if out.exists():
        shutil.rmtree(out)
    tmp.rename(out)
    return out


def export_zarr_command(argv: list[str]) -> int:
    """``windswarm export-zarr DATA_DIR --out STORE [--split S | --ids ...]``."""
    from windswarm.cli import command_help
    from windswarm.wind.dataset import WindFileError

    parser = argparse.ArgumentParser(**command_help("export-zarr"))
    parser.add_argument("data_dir", type=Path, help="folder with index.csv and wind_XXX.nc")
    parser.add_argument("--out", type=Path, required=True, help="the Zarr store to write")
    parser.add_argument("--split", choices=("train", "test"), help="only this split")
    parser.add_argument("--ids", type=int, nargs="+", help="only these field ids")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    try:
        import zarr  # noqa: F401
    except ImportError:
        print("export-zarr: needs zarr (pip install zarr==3.1.6)", file=sys.stderr)
        return 1
    try:
        out = export_zarr(args.data_dir, args.out, split=args.split, ids=args.ids)
    except WindFileError as exc:
        print(f"export-zarr: {exc}", file=sys.stderr)
        return 1
    print(out)
    return 0
