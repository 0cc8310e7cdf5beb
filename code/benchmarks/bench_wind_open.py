"""Benchmark: a whole split opened lazily (no dask) against ``xr.concat`` of the files.

    python code/benchmarks/bench_wind_open.py [--data-dir wind_data] [--ids 20 44]
        [--out results/benchmarks/wind_open.json]

``windswarm.wind.open_dataset`` stacks the files' variables behind a lazy indexer: opening
reads only the headers, and ``ds["u"].isel(time=k)`` reads one frame of each file.
Plain xarray without dask has no lazy concatenation: ``xr.concat`` of the opened files
loads every array. Prints, for each way, the seconds to open the fields and to read one
frame of ``u`` of every field, and the resident memory added (MB); with ``--out``, the
same figures as JSON. Run it on the release's files (wind_data) after the wind stage.
"""

from __future__ import annotations

import argparse
import gc
import json
import resource
import time
from pathlib import Path

import xarray as xr

from windswarm.wind import open_dataset
from windswarm.wind.dataset import field_path, read_index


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
    parser.add_argument("--ids", type=int, nargs="+", help="fields (default: all of the index)")
    parser.add_argument("--frame", type=int, default=300, help="frame read of each field")
    parser.add_argument("--out", type=Path, help="JSON of the figures")
    args = parser.parse_args()
    ids = args.ids or [int(r["id"]) for r in read_index(args.data_dir)]
    sizes = sum(field_path(i, args.data_dir).stat().st_size for i in ids)
    # the lazy open first: its peak memory is not hidden by the concat's
    result = {"fields": ids, "bytes_on_disk": sizes, "lazy_open_dataset": None, "xr_concat": None}
    result["lazy_open_dataset"] = _lazy(args.data_dir, ids, args.frame)
    gc.collect()
    result["xr_concat"] = _concat(args.data_dir, ids, args.frame)
    for way in ("lazy_open_dataset", "xr_concat"):
        r = result[way]
        print(f"{way:<18} open {r['open_s']:8.3f} s   read one frame of u "
              f"{r['read_frame_s']:7.3f} s   peak memory +{r['peak_rss_added_mb']:7.1f} MB   "
              f"({len(ids)} fields, {sizes / 1e6:.0f} MB on disk)")  # fmt: skip
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
