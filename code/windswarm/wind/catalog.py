"""The wind dataset as one lazy xarray.Dataset, and its statistics (:mod:`windswarm.wind.catalog`)
===============================================================================================

:func:`open_dataset` opens every field of a data folder (or one split, or some ids) as a
single :class:`xarray.Dataset` with a leading ``field`` dimension. Nothing is read until
values are asked for: each variable is a lazily indexed stack of the per-file netCDF
variables, so ``ds["u"].sel(field=3).isel(time=10)`` reads one frame of one file, and no
dask is needed. The files must share one grid, domain and set of frames (checked, naming
the file); per-field attributes (``seed``, ``split``, ``similarity_scale``) become
coordinates along ``field``.

:func:`statistics` gives the per-field and pooled mean, standard deviation, minimum and
maximum of ``u``, ``v``, ``p``, ``vorticity`` and the speed, in float64, for the
normalisation of learned models (use the ``train`` row: the test fields stay unseen).

.. autosummary::

   open_dataset
   statistics
   write_statistics
"""

from __future__ import annotations

import argparse
import csv
import logging
import sys
import time as wallclock
from pathlib import Path

import numpy as np
import xarray as xr
from xarray.backends import BackendArray
from xarray.core import indexing

from windswarm.integrity import atomic_write_text
from windswarm.wind.dataset import (
    DATA_VARIABLES,
    WindFileError,
    field_path,
    open_field,
    read_index,
)

log = logging.getLogger(__name__)

FIELD_ATTRS = ("seed", "split", "similarity_scale")  # per-file attributes -> field coordinates
STAT_VARIABLES = ("u", "v", "p", "vorticity", "speed")
STAT_UNITS = {"u": "m s-1", "v": "m s-1", "p": "Pa", "vorticity": "s-1", "speed": "m s-1"}
STAT_NAME = "statistics.csv"


class _FieldStack(BackendArray):
    """One variable of F open files, stacked along a new leading axis and read on demand."""

    def __init__(self, datasets: list[xr.Dataset], name: str) -> None:
        first = datasets[0][name]
        self.datasets, self.name, self.dims = datasets, name, first.dims
        self.shape = (len(datasets), *first.shape)
        self.dtype = first.dtype

    def __getitem__(self, key):
        return indexing.explicit_indexing_adapter(
            key, self.shape, indexing.IndexingSupport.BASIC, self._read
        )

    def _read(self, key: tuple) -> np.ndarray:
        which, rest = key[0], key[1:]
        selection = dict(zip(self.dims, rest, strict=True))
        if isinstance(which, slice):
            picked = range(len(self.datasets))[which]
            parts = [self.datasets[i][self.name].isel(selection).values for i in picked]
            if not parts:  # an empty selection keeps the shape of the other axes
                return self.datasets[0][self.name].isel(selection).values[None][:0]
            return np.stack(parts)
        return self.datasets[int(which)][self.name].isel(selection).values


def select_ids(data_dir: str | Path, split: str | None = None, ids=None) -> list[int]:
    """Field ids of ``data_dir/index.csv``: all, one ``split``, or the given ``ids``."""
    rows = read_index(data_dir)
    recorded = {int(r["id"]): r["split"] for r in rows}
    if ids is not None:
        unknown = sorted(set(int(i) for i in ids) - set(recorded))
        if unknown:
            raise WindFileError(f"{Path(data_dir) / 'index.csv'}: no field with id(s) {unknown}")
        return sorted(int(i) for i in ids)
    if split is None:
        return sorted(recorded)
    chosen = sorted(i for i, s in recorded.items() if s == split)
    if not chosen:
        raise WindFileError(f"{Path(data_dir) / 'index.csv'}: no field in split {split!r}")
    return chosen


def _same_grid(ref: xr.Dataset, ds: xr.Dataset, path: Path, ref_path: Path) -> None:
    for name in ("time", "y", "x"):
        a, b = ref[name].values, ds[name].values
        if a.shape != b.shape or not np.allclose(a, b, rtol=0, atol=1e-6 * max(1.0, abs(a[-1]))):
            raise WindFileError(f"{path}: coordinate {name} differs from {ref_path}")
    for key in ("domain_length_x_m", "domain_length_y_m", "frame_period_s"):
        if float(ds.attrs.get(key, np.nan)) != float(ref.attrs.get(key, np.nan)):
            raise WindFileError(
                f"{path}: attribute {key} = {ds.attrs.get(key)} differs from "
                f"{ref.attrs.get(key)} in {ref_path}"
            )


def open_dataset(
    data_dir: str | Path = "wind_data", split: str | None = None, ids=None
) -> xr.Dataset:
    """Open the wind fields of ``data_dir`` lazily as one dataset with a ``field`` dimension.

    Parameters
    ----------
    data_dir : str or Path
        Folder with ``index.csv`` and the ``wind_XXX.nc`` files.
    split : {"train", "test"}, optional
        Only the fields of this split (as recorded in ``index.csv``).
    ids : list of int, optional
        Only these field ids (overrides ``split``).

    Returns
    -------
    xarray.Dataset
        ``u``, ``v`` (m s-1), ``p`` (Pa), ``vorticity`` (s-1) on (field, time, y, x) and
        ``reynolds_number`` on (field, time); coordinates ``field`` (the id), ``time``
        (s, from the episode start), ``y``, ``x`` (m) and, along ``field``, ``seed``,
        ``split`` and ``similarity_scale``. Values are read on access; ``close()``
        closes every file.

    Raises
    ------
    WindFileError
        Naming the file or index at fault: a missing or unreadable file, an unknown id or
        empty split, or a file on another grid, domain or set of frames.
    """
    data_dir = Path(data_dir)
    chosen = select_ids(data_dir, split=split, ids=ids)
    paths = [field_path(i, data_dir) for i in chosen]
    datasets: list[xr.Dataset] = []
    try:
        for path in paths:
            datasets.append(open_field(path))
            _same_grid(datasets[0], datasets[-1], path, paths[0])
    except Exception:
        for ds in datasets:
            ds.close()
        raise
    ref = datasets[0]
    coords = {name: ref[name].variable for name in ref.coords}  # time, (time_s), y, x
    coords["field"] = ("field", np.array(chosen), {"long_name": "field id (wind_XXX.nc)"})
    for key in FIELD_ATTRS:
        coords[key] = ("field", np.array([ds.attrs[key] for ds in datasets]))
    data_vars = {}
    for name in DATA_VARIABLES:
        stack = _FieldStack(datasets, name)
        lazy = indexing.LazilyIndexedArray(stack)
        data_vars[name] = xr.Variable(("field", *stack.dims), lazy, attrs=ref[name].attrs)
    per_field = {"field_id", *FIELD_ATTRS}
    attrs = {k: v for k, v in ref.attrs.items() if k not in per_field and not k.startswith("title")}
    attrs["title"] = f"windswarm turbulent 2-D wind fields ({len(chosen)} of {data_dir})"
    out = xr.Dataset(data_vars, coords=coords, attrs=attrs)

    def close() -> None:
        for ds in datasets:
            ds.close()

    out.set_close(close)
    return out


class _Moments:
    """Streaming count, sum, sum of squares, min and max in float64."""

    def __init__(self) -> None:
        self.n, self.s, self.s2 = 0, 0.0, 0.0
        self.lo, self.hi = np.inf, -np.inf

    def add(self, values: np.ndarray) -> None:
        values = values.astype(np.float64, copy=False)
        self.n += values.size
        self.s += float(values.sum())
        self.s2 += float(np.square(values).sum())
        self.lo, self.hi = min(self.lo, float(values.min())), max(self.hi, float(values.max()))

    def merge(self, other: _Moments) -> None:
        self.n, self.s, self.s2 = self.n + other.n, self.s + other.s, self.s2 + other.s2
        self.lo, self.hi = min(self.lo, other.lo), max(self.hi, other.hi)

    def row(self) -> dict[str, float]:
        mean = self.s / self.n
        var = max(self.s2 / self.n - mean**2, 0.0)
        return {"mean": mean, "std": float(np.sqrt(var)), "min": self.lo, "max": self.hi}


def statistics(data_dir: str | Path = "wind_data", ids=None) -> list[dict[str, object]]:
    """Per-field and pooled statistics of the wind variables, for normalisation.

    Parameters
    ----------
    data_dir : str or Path
        Folder with ``index.csv`` and the wind files.
    ids : list of int, optional
        Fields to include (default: all in the index).

    Returns
    -------
    list of dict
        One row per field (``field`` = its id, ``split``), then one row per split and one
        for all fields (``field`` = ``train`` / ``test`` / ``all``), each with
        ``<var>_mean``, ``<var>_std``, ``<var>_min``, ``<var>_max`` for ``u``, ``v`` and
        ``speed`` (m s-1), ``p`` (Pa) and ``vorticity`` (s-1), over every stored node and
        frame; the pooled std is that of all values together (not a mean of stds).
    """
    data_dir = Path(data_dir)
    chosen = select_ids(data_dir, ids=ids)
    splits = {int(r["id"]): r["split"] for r in read_index(data_dir)}
    rows, pooled = [], {}
    started = wallclock.perf_counter()
    for number, field_id in enumerate(chosen, 1):
        moments = {name: _Moments() for name in STAT_VARIABLES}
        with open_field(field_path(field_id, data_dir)) as ds:
            for start in range(0, ds.sizes["time"], 64):  # a few MB at a time
                frames = slice(start, start + 64)
                u, v = ds["u"][frames].values, ds["v"][frames].values
                moments["u"].add(u)
                moments["v"].add(v)
                moments["speed"].add(np.hypot(u.astype(np.float64), v))
                moments["p"].add(ds["p"][frames].values)
                moments["vorticity"].add(ds["vorticity"][frames].values)
        split = splits[field_id]
        rows.append(_stat_row(field_id, split, moments))
        for group in (split, "all"):
            target = pooled.setdefault(group, {name: _Moments() for name in STAT_VARIABLES})
            for name in STAT_VARIABLES:
                target[name].merge(moments[name])
        elapsed = wallclock.perf_counter() - started
        log.info("statistics: %d/%d fields, %.2f fields/s, ETA %.0f s", number, len(chosen),
                 number / elapsed, elapsed / number * (len(chosen) - number))  # fmt: skip
    for group in ("train", "test", "all"):
        if group in pooled:
            rows.append(_stat_row(group, group, pooled[group]))
    return rows


def _stat_row(field, split, moments) -> dict[str, object]:
    row: dict[str, object] = {"field": field, "split": split}
    for name in STAT_VARIABLES:
        for key, value in moments[name].row().items():
            row[f"{name}_{key}"] = value
    return row


def stat_columns() -> list[str]:
    return ["field", "split"] + [
        f"{name}_{key}" for name in STAT_VARIABLES for key in ("mean", "std", "min", "max")
    ]


def write_statistics(rows: list[dict[str, object]], path: str | Path) -> Path:
    """Write ``rows`` of :func:`statistics` as CSV (6 significant digits), atomically."""
    path = Path(path)
    columns = stat_columns()
    lines = [",".join(columns)]
    for row in rows:
        cells = [str(row[c]) if c in ("field", "split") else f"{row[c]:.6g}" for c in columns]
        lines.append(",".join(cells))
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def read_statistics(path: str | Path) -> dict[str, dict[str, str]]:
    """Rows of a statistics CSV keyed by ``field`` (an id, ``train``, ``test`` or ``all``)."""
    with open(path, newline="") as f:
        return {row["field"]: row for row in csv.DictReader(f)}


def statistics_command(argv: list[str]) -> int:
    """``windswarm wind-stats``: per-field and pooled statistics of a wind folder as CSV."""
    from windswarm.cli import command_help

    parser = argparse.ArgumentParser(**command_help("wind-stats"))
    parser.add_argument("data_dir", nargs="?", type=Path, default=Path("wind_data"))
    parser.add_argument("--out", type=Path, help="CSV to write (default DATA_DIR/statistics.csv)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    try:
        rows = statistics(args.data_dir)
    except WindFileError as exc:
        print(f"wind-stats: {exc}", file=sys.stderr)
        return 1
    out = write_statistics(rows, args.out or args.data_dir / STAT_NAME)
    pooled = {r["field"]: r for r in rows}.get("train") or rows[-1]
    print(f"wind-stats: wrote {out}; train: u {pooled['u_mean']:.3g} +- {pooled['u_std']:.3g}, "
          f"v {pooled['v_mean']:.3g} +- {pooled['v_std']:.3g} m/s, "
          f"max speed {pooled['speed_max']:.3g} m/s")  # fmt: skip
    return 0
