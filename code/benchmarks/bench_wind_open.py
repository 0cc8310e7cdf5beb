"""Benchmark: a whole split opened lazily (no dask) against ``xr.concat`` of the files.

    python code/benchmarks/bench_wind_open.py [--data-dir wind_data] [--split test | --ids 20 44]
        [--zarr winds_test.zarr] [--out results/benchmarks/wind_open.json]

Three ways, none with dask:

- ``windswarm.wind.open_dataset`` stacks the files' variables behind a lazy indexer: opening
  reads only the headers, and ``ds["u"].isel(time=k)`` reads one frame of each file;
- ``xr.open_zarr`` of the consolidated store that ``windswarm export-zarr`` writes (made
  here first in a subprocess, its seconds printed, unless ``--zarr`` names an existing
  one): plain xarray, lazily indexed, one metadata read to open;
- ``xr.concat`` of the opened files: plain xarray without dask has no lazy concatenation,
  so it loads every array.

Prints, for each way, the seconds to open the fields and to read one frame of ``u`` of
every field (best of ``--repeat`` runs; the first run of each way is cold for its own files
only if the page cache was), and the peak resident memory added by its first run (MB); with
``--out``, the same figures as JSON. Run it on the release's files (wind_data).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

from windswarm.wind import open_dataset
from windswarm.wind.dataset import field_path


def _rss_mb() -> float:
    # peak resident set size of this process, MB (Linux: kB)
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _lazy(data_dir: Path, ids: list[int], frame: int) -> dict[str, float]:
    start, rss = time.perf_counter(), _rss_mb()
    ds = open_dataset(data_dir, ids=ids)
    opened = time.perf_counter()
    values = ds["u"].isel(time=frame).values  # (field, y, x): one frame of each file
    read = time.perf_counter()
    ds.close()
    return {"open_s": opened - start, "read_frame_s": read - opened,
            "peak_rss_added_mb": _rss_mb() - rss, "frame_shape": list(values.shape)}  # fmt: skip


def _zarr(store: Path, ids: list[int], frame: int) -> dict[str, float]:
    start, rss = time.perf_counter(), _rss_mb()
    ds = xr.open_zarr(store)  # no dask installed: lazily indexed arrays, not dask ones
    opened = time.perf_counter()
    values = ds["u"].sel(field=ids).isel(time=frame).values
    read = time.perf_counter()
    ds.close()
    return {"open_s": opened - start, "read_frame_s": read - opened,
            "peak_rss_added_mb": _rss_mb() - rss, "frame_shape": list(values.shape)}  # fmt: skip


def _best(way, repeat: int, *args) -> dict[str, float]:
    runs = [way(*args) for _ in range(repeat)]
    best = dict(runs[0])  # peak memory: the first run's (later ones reuse freed memory)
    for key in ("open_s", "read_frame_s"):
        best[key] = min(r[key] for r in runs)
    return best


def _concat(data_dir: Path, ids: list[int], frame: int) -> dict[str, float]:
    start, rss = time.perf_counter(), _rss_mb()
    files = [xr.open_dataset(field_path(i, data_dir)) for i in ids]
    ds = xr.concat(files, dim="field")  # without dask: every array is read here
    opened = time.perf_counter()
    values = ds["u"].isel(time=frame).values
    read = time.perf_counter()
    for f in files:
        f.close()
    return {"open_s": opened - start, "read_frame_s": read - opened,
            "peak_rss_added_mb": _rss_mb() - rss, "frame_shape": list(values.shape)}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-dir", type=Path, default=Path("wind_data"))
    parser.add_argument("--split", choices=("train", "test"), help="one split (default: all)")
    parser.add_argument("--ids", type=int, nargs="+", help="fields (overrides --split)")
    parser.add_argument("--zarr", type=Path, help="existing store of these fields (export-zarr)")
    parser.add_argument("--frame", type=int, default=300, help="frame read of each field")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each way (best kept)")
    parser.add_argument("--out", type=Path, help="JSON of the figures")
    args = parser.parse_args()
    from windswarm.wind.catalog import select_ids

    ids = select_ids(args.data_dir, split=args.split, ids=args.ids)
    sizes = sum(field_path(i, args.data_dir).stat().st_size for i in ids)
    result = {"fields": ids, "bytes_on_disk": sizes, "load_average": os.getloadavg()}
    with tempfile.TemporaryDirectory(dir=args.data_dir.parent, prefix=".wind_open.tmp") as tmp:
        store = args.zarr
        if store is None:  # in another process, so that its memory is not in the peaks below
            store, start = Path(tmp) / "winds.zarr", time.perf_counter()
            cmd = [sys.executable, "-m", "windswarm", "export-zarr", str(args.data_dir)]
            ids_arg = ["--ids", *map(str, ids)]
            subprocess.run(cmd + ids_arg + ["--out", str(store)], check=True, capture_output=True)
            result["zarr_export_s"] = time.perf_counter() - start
        result["zarr_bytes"] = sum(p.stat().st_size for p in store.rglob("*") if p.is_file())
        # the lazy ways first: their peak memory is not hidden by the concat's
        result["lazy_open_dataset"] = _best(_lazy, args.repeat, args.data_dir, ids, args.frame)
        gc.collect()
        result["xr_open_zarr"] = _best(_zarr, args.repeat, store, ids, args.frame)
        gc.collect()
        result["xr_concat"] = _best(_concat, args.repeat, args.data_dir, ids, args.frame)
    print(f"{len(ids)} fields {ids}: {sizes / 1e6:.0f} MB of netCDF on disk, Zarr store "
          f"{result['zarr_bytes'] / 1e6:.0f} MB; load average (1, 5, 15 min) "
          f"{' '.join(f'{x:.2f}' for x in result['load_average'])}")  # fmt: skip
    if "zarr_export_s" in result:
        print(f"windswarm export-zarr of these fields: {result['zarr_export_s']:.1f} s")
    for way in ("lazy_open_dataset", "xr_open_zarr", "xr_concat"):
        r = result[way]
        read, mem = r["read_frame_s"], r["peak_rss_added_mb"]
        print(f"{way:<18} open {r['open_s']:8.3f} s   read one frame of u {read:7.3f} s   "
              f"peak memory +{mem:7.1f} MB")  # fmt: skip
    print(f"(best of {args.repeat} runs each; frame {args.frame}; no dask installed)")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
