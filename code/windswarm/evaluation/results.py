"""Reading evaluation outputs for tables and figures (:mod:`windswarm.evaluation.results`)
======================================================================================

:func:`load_results` opens the netCDF files written by ``windswarm evaluate``, averages
each variable over the team's robots (the robots of one episode are not independent)
and groups the files by their ``name`` attribute, stacking the training seeds. It
refuses to put together files evaluated under different protocols (other episodes,
fields, wind data or statistics settings). :func:`summarize` turns one variable into
interval estimates with the settings the files were evaluated with.

*Compact results.* :func:`write_compact` keeps, of every method, the robot-mean position
error of each (seed, episode) at the table times and its episode mean, in CSV, with the
protocol in ``protocol.json`` (``windswarm export-results``; the shipped methods' are
committed in ``runs/default/results/``). :func:`load_compact` reads them back in the form
of :func:`load_results`, and :func:`combine` joins them with a new evaluation after
checking both ran the same protocol, so a new method's row is estimated beside the
shipped ones without rerunning them (:func:`format_rows`).

.. autosummary::

   load_results   files -> {name: Dataset (seed, episode, time)}
   from_dataset   an evaluation held in memory -> the same form
   scores         one variable of every name as (n_seeds, n_episodes, n_time) arrays
   summarize      interval estimates at chosen times, or of the episode mean
   time_index     the record row of a table time
   write_compact  per-episode results at the table times -> CSV + protocol.json
   load_compact   and back
   combine        join result sets evaluated under one protocol
   format_rows    a Markdown table of the rows of chosen methods
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from windswarm.evaluation import bootstrap
from windswarm.evaluation.protocol import LABELS, PROTOCOL
from windswarm.evaluation.reference import RTOL

# attributes that must agree between every file of one table or figure
SHARED = ("protocol", "split", "episodes", "episode_seed", "field_ids", "dt", "episode_steps")
SHARED += ("wind_index_sha256",)
# ... and within one name (the seeds of one method)
PER_NAME = ("method", "n", "k")
STATS = ("confidence", "bootstrap_reps", "estimator", "iqm_min_seeds", "ci_unit", "seed")
LEGACY_STATS = {"estimator": "auto", "ci_unit": "episode"}  # files written before the keys
CURVE_POINTS = 300  # rows of a curve estimate: 0.2 s apart in a 60 s episode


class ResultsError(ValueError):
    """Evaluation files that cannot be combined; the message names the file and the key."""


def _check_equal(ref: dict, other: dict, keys: Iterable[str], ref_path, path) -> None:
    for key in keys:
        if ref.get(key) != other.get(key):
            raise ResultsError(
                f"{path}: evaluated under another protocol than {ref_path}: "
                f"{key} = {other.get(key)!r}, not {ref.get(key)!r}"
            )


def _check_finite(da: xr.DataArray, path) -> None:
    values = da.values
    bad = ~np.isfinite(values)
    if bad.any():
        first = dict(zip(da.dims, (int(i[0]) for i in np.nonzero(bad)), strict=True))
        where = ", ".join(f"{d} {first[d]}" for d in da.dims if d not in ("method", "robot"))
        raise ResultsError(
            f"{path}: {int(bad.sum())} non-finite value(s) of {da.name} (first at {where}); "
            "refusing to tabulate them (re-evaluate the method)"
        )


def load_results(
    paths: Sequence[str | Path], variables: Sequence[str] = ("position_error",)
) -> dict[str, xr.Dataset]:
    """Robot-mean records of evaluation files, one Dataset per ``name``.

    Parameters
    ----------
    paths : sequence of path
        Files written by ``windswarm evaluate`` (any order).
    variables : sequence of str
        Recorded variables to read (see :data:`~windswarm.evaluation.protocol.RECORDED`).

    Returns
    -------
    dict of str to xarray.Dataset
        In the order the names first appear. Each holds ``variables`` on
        ``(seed, episode, time)``, averaged over robots, in their units; ``reynolds`` on
        ``(episode, time)``; ``field_id``; the attributes of its first file, with
        ``stats`` (the statistics settings) and ``paths``.
    """
    if not paths:
        raise ResultsError("no evaluation files given")
    records = []
    for path in paths:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            records.append((path, _robot_mean(ds, variables, path)))
    return _group(records)


def from_dataset(
    ds: xr.Dataset, variables: Sequence[str] = ("position_error",), source: str = "<memory>"
) -> dict[str, xr.Dataset]:
    """:func:`load_results` of one evaluation held in memory (``protocol.evaluate``)."""
    return _group([(source, _robot_mean(ds, variables, source))])


def _robot_mean(ds: xr.Dataset, variables: Sequence[str], path) -> xr.Dataset:
    """Robot means of one evaluation record, its attributes with ``stats`` added."""
    attrs = dict(ds.attrs)
    if attrs.get("protocol") != PROTOCOL:
        raise ResultsError(f"{path}: not a {PROTOCOL} evaluation file")
    evaluated = json.loads(attrs["eval_config"])
    attrs["stats"] = {k: evaluated.get(k, LEGACY_STATS.get(k)) for k in STATS}
    missing = [v for v in variables if v not in ds]
    if missing:
        raise ResultsError(f"{path}: no variable(s) {missing}")
    for name in variables:
        _check_finite(ds[name], path)
    means = ds[list(variables)].mean("robot").isel(method=0, drop=True).load()
    means["reynolds"] = ds["reynolds"].load()
    means["field_id"] = ds["field_id"].load()
    means.attrs = attrs
    return means


def _group(records: list[tuple[Any, xr.Dataset]]) -> dict[str, xr.Dataset]:
    """Check that records share one protocol; stack the seeds of each name."""
    groups: dict[str, list[xr.Dataset]] = {}
    ref_attrs, ref_path, ref_re = None, None, None
    for path, means in records:
        attrs = means.attrs
        if ref_attrs is None:
            ref_attrs, ref_path, ref_re = attrs, path, means["reynolds"].values
        _check_equal(ref_attrs, attrs, (*SHARED, "stats"), ref_path, path)
        if not np.allclose(means["reynolds"].values, ref_re, rtol=1e-6):
            raise ResultsError(f"{path}: its episodes saw other winds than {ref_path}")
        means.attrs = {**attrs, "paths": [str(path)]}
        groups.setdefault(attrs["name"], []).append(means)

    out = {}
    for name, parts in groups.items():
        first = parts[0].attrs
        for part in parts[1:]:
            _check_equal(first, part.attrs, PER_NAME, first["paths"][0], part.attrs["paths"][0])
        seeds = [int(p["seed"].values[0]) for p in parts]
        if len(set(seeds)) != len(seeds):
            raise ResultsError(f"{name}: training seed given twice in {first['paths']}")
        order = np.argsort(seeds)
        shared = parts[0][["reynolds", "field_id"]]
        stacked = xr.concat(
            [parts[i].drop_vars(["reynolds", "field_id"]) for i in order], dim="seed"
        )
        ds = xr.merge([stacked, shared], combine_attrs="drop")
        ds.attrs = {**first, "paths": [p.attrs["paths"][0] for p in parts]}
        out[name] = ds
    return out


def scores(results: dict[str, xr.Dataset], variable: str) -> dict[str, np.ndarray]:
    """``variable`` of every name as an array (n_seeds, n_episodes, n_time)."""
    return {
        name: ds[variable].transpose("seed", "episode", "time").values
        for name, ds in results.items()
    }


def time_index(time: np.ndarray, t: float) -> int:
    """Row of the record nearest to ``t`` s; ``t`` may exceed the last row by one step.

    The record holds ``t = 0 .. (T - 1) dt``, so a 60 s episode's last row is 59.93 s
    (the authors' tables read step 899 for 60 s).
    """
    time = np.asarray(time, dtype=np.float64)
    dt = time[1] - time[0] if len(time) > 1 else 0.0
    i = int(np.argmin(np.abs(time - t)))
    if abs(time[i] - t) > 1.01 * dt + 1e-9:
        raise ResultsError(
            f"time {t:g} s is outside the evaluated episodes (0 .. {time[-1]:g} s); "
            "set evaluation.table_times to fit the episode length"
        )
    return i


def summarize(
    results: dict[str, xr.Dataset],
    variable: str,
    names: Sequence[str] | None = None,
    times: Sequence[float] | None = None,
    episode_mean: bool = False,
    estimator: str | None = None,
    max_points: int = CURVE_POINTS,
) -> tuple[dict[str, bootstrap.Estimate], np.ndarray]:
    """Interval estimates of ``variable`` for ``names``, with the files' statistics settings.

    Parameters
    ----------
    results : dict
        From :func:`load_results`.
    variable : str
    names : sequence of str, optional
        Default: all.
    times : sequence of float, optional
        Estimate at these times, s (rows by :func:`time_index`); default: a curve over
        the whole episode, at most ``max_points`` rows evenly spaced (every row of a
        300-step episode, every third of a 900-step one), the last row included.
    episode_mean : bool
        Estimate the time mean of each episode instead (one value per method).
    estimator : {"mean", "iqm", "auto"}, optional
        Default: the files' ``evaluation.estimator``; ``auto`` applies
        :func:`~windswarm.evaluation.bootstrap.choose_estimator` over the learned names,
        so one estimator serves all rows.
    max_points : int
        Most rows of a curve (the bootstrap's cost grows with it).

    Returns
    -------
    estimates : dict of str to Estimate
        Arrays of shape (n_times,), or () with ``episode_mean``.
    time : array
        Times of the estimates, s.
    """
    names = list(results) if names is None else [n for n in names if n in results]
    if not names:
        raise ResultsError(f"none of the requested methods is among {list(results)}")
    first = results[names[0]]
    stats = first.attrs["stats"]
    time = first["time"].values
    arrays = {
        name: results[name][variable].transpose("seed", "episode", "time").values for name in names
    }
    if episode_mean:
        # compact results carry the mean over every step; a full record is averaged here
        arrays = {
            name: (
                results[name][f"{variable}_episode_mean"].transpose("seed", "episode").values
                if f"{variable}_episode_mean" in results[name]
                else a.mean(axis=2)
            )
            for name, a in arrays.items()
        }
        time = np.asarray(time.mean())
    elif times is not None:
        # each name's own rows: compact results hold only the table times, a record every step
        arrays = {
            name: a[:, :, [time_index(results[name]["time"].values, t) for t in times]]
            for name, a in arrays.items()
        }
        time = time[[time_index(time, t) for t in times]]
    else:
        short = [n for n in names if results[n].sizes["time"] != len(time)]
        if short:
            raise ResultsError(
                f"{short} and {names[0]} hold other time rows (compact results keep only the "
                "table times): give times"
            )
        rows = list(range(0, len(time), -(-len(time) // max_points)))
        rows += [len(time) - 1] if rows[-1] != len(time) - 1 else []
        arrays = {name: a[:, :, rows] for name, a in arrays.items()}
        time = time[rows]
    if estimator is None:
        estimator = stats["estimator"]
    if estimator == "auto":
        learned = [n for n in names if results[n].attrs["learned"]]
        counts = bootstrap.n_seeds_of(arrays, learned)
        estimator = bootstrap.choose_estimator(counts, stats["iqm_min_seeds"])
    clusters = first["field_id"].values if stats["ci_unit"] == "field" else None
    estimates = bootstrap.interval_estimates(
        arrays,
        estimator,
        reps=stats["bootstrap_reps"],
        seed=stats["seed"],
        confidence=stats["confidence"],
        clusters=clusters,
    )
    return estimates, time


def reynolds(results: dict[str, xr.Dataset], times: Sequence[float] | None = None) -> np.ndarray:
    """Mean Re over the episodes at ``times`` s (every row if None); dimensionless."""
    first = next(iter(results.values()))
    re = first["reynolds"].mean("episode").values
    if times is None:
        return re
    return re[[time_index(first["time"].values, t) for t in times]]


# ---- compact per-episode results

COMPACT_FORMAT = "windswarm-compact-1"
COMPACT_FILES = ("protocol.json", "episodes.csv", "position_error.csv", "README.md")
COMPACT_README = """# Compact per-episode results

Written by `windswarm export-results` from the evaluation files of the methods below;
read with `windswarm.evaluation.results.load_compact(folder)`.

- `position_error.csv`: one line per method (`name`), training seed and episode: the
  robot-mean position error (m) at each table time (`position_error_<t>s`, the record
  row nearest to t) and its mean over every step of the episode
  (`position_error_episode_mean`). Classical controllers have the single seed 0.
- `episodes.csv`: one line per episode: its wind field and the mean Reynolds number of
  the flow (dimensionless) at the table times and over the episode.
- `protocol.json`: the protocol the files were evaluated under (the attributes of each
  method's first file), the table times and the times read; a new evaluation joins these
  rows only if it ran the same protocol (`results.combine`).

Methods: {methods}.
"""


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    return value


def _f32(x: float) -> str:
    """Shortest text that reads back as the same float32."""
    return np.format_float_positional(np.float32(x), unique=True, trim="-")


def _atomic_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _csv_text(header: list[str], rows: list[list[Any]]) -> str:
    lines = [",".join(header)] + [",".join(str(v) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def write_compact(
    results: dict[str, xr.Dataset],
    out_dir: str | Path,
    times: Sequence[float] | None = None,
    variable: str = "position_error",
) -> list[Path]:
    """Write the per-episode results of every name at ``times`` (see :data:`COMPACT_README`).

    Parameters
    ----------
    results : dict
        From :func:`load_results` (one protocol).
    out_dir : path
        Folder to write ``protocol.json``, ``episodes.csv``, ``position_error.csv`` and a
        ``README.md`` into; each file is written atomically.
    times : sequence of float, optional
        Times to keep, s (default: the files' ``evaluation.table_times``).
    variable : str
        The recorded variable to keep.

    Returns
    -------
    list of Path
        The files written.
    """
    if not results:
        raise ResultsError("no results to export")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    first = next(iter(results.values()))
    time = first["time"].values
    if times is None:
        times = json.loads(first.attrs["eval_config"])["table_times"]
    rows = [time_index(time, t) for t in times]
    tcols = [f"{t:g}s" for t in times]

    re = first["reynolds"].transpose("episode", "time").values
    episodes = first["episode"].values
    ep_rows = [
        [int(e), int(first["field_id"].values[j])]
        + [repr(float(re[j, r])) for r in rows]
        + [repr(float(re[j].mean()))]
        for j, e in enumerate(episodes)
    ]
    ep_header = ["episode", "field_id", *(f"reynolds_{c}" for c in tcols)]
    ep_header.append("reynolds_episode_mean")

    err_rows, methods = [], {}
    for name, ds in results.items():
        values = ds[variable].transpose("seed", "episode", "time").values  # (S, E, T)
        means = values.mean(axis=2)  # as summarize(episode_mean=True) computes it
        seeds = [int(s) for s in ds["seed"].values]
        for i, seed in enumerate(seeds):
            for j, e in enumerate(ds["episode"].values):
                cells = [_f32(values[i, j, r]) for r in rows] + [_f32(means[i, j])]
                err_rows.append([name, seed, int(e), int(ds["field_id"].values[j]), *cells])
        attrs = {k: _jsonable(v) for k, v in ds.attrs.items() if k not in ("stats", "paths")}
        methods[name] = {"attrs": attrs, "seeds": seeds, "files": list(ds.attrs["paths"])}
    err_header = ["name", "seed", "episode", "field_id", *(f"{variable}_{c}" for c in tcols)]
    err_header.append(f"{variable}_episode_mean")

    meta = {
        "format": COMPACT_FORMAT,
        "variable": variable,
        "units": "m",
        "table_times": [float(t) for t in times],
        "times_read": [float(time[r]) for r in rows],
        "methods": methods,
        "names": list(results),  # the order of the rows (the methods mapping is sorted)
    }
    texts = {
        "protocol.json": json.dumps(meta, indent=1, sort_keys=True) + "\n",
        "episodes.csv": _csv_text(ep_header, ep_rows),
        f"{variable}.csv": _csv_text(err_header, err_rows),
        "README.md": COMPACT_README.format(methods=", ".join(f"`{n}`" for n in results)),
    }
    written = []
    for filename, text in texts.items():
        _atomic_text(out_dir / filename, text)
        written.append(out_dir / filename)
    return written


def load_compact(folder: str | Path) -> dict[str, xr.Dataset]:
    """Read the results of :func:`write_compact` in the form of :func:`load_results`.

    Each Dataset holds the variable on ``(seed, episode, time)`` at the times read,
    ``<variable>_episode_mean`` on ``(seed, episode)`` (used by :func:`summarize` for the
    episode mean), ``reynolds`` on ``(episode, time)`` and ``field_id``.
    """
    folder = Path(folder)
    meta_path = folder / "protocol.json"
    if not meta_path.is_file():
        raise ResultsError(f"{folder}: no protocol.json (write it with windswarm export-results)")
    meta = json.loads(meta_path.read_text())
    if meta.get("format") != COMPACT_FORMAT:
        raise ResultsError(f"{meta_path}: format {meta.get('format')!r}, not {COMPACT_FORMAT}")
    variable, times = meta["variable"], np.array(meta["times_read"])
    tcols = [f"{t:g}s" for t in meta["table_times"]]
    with open(folder / "episodes.csv", newline="") as f:
        ep = list(csv.DictReader(f))
    episodes = np.array([int(r["episode"]) for r in ep])
    field_id = np.array([int(r["field_id"]) for r in ep])
    re = np.array([[float(r[f"reynolds_{c}"]) for c in tcols] for r in ep])
    with open(folder / f"{variable}.csv", newline="") as f:
        rows = list(csv.DictReader(f))

    out = {}
    for name in meta["names"]:
        info = meta["methods"][name]
        mine = [r for r in rows if r["name"] == name]
        seeds = info["seeds"]
        shape = (len(seeds), len(episodes))
        if len(mine) != shape[0] * shape[1]:
            raise ResultsError(
                f"{folder}: {name} has {len(mine)} lines in {variable}.csv, "
                f"not {shape[0] * shape[1]} ({len(seeds)} seeds x {len(episodes)} episodes)"
            )
        values = np.zeros((*shape, len(tcols)), dtype=np.float32)
        means = np.zeros(shape, dtype=np.float32)
        ep_index = {int(e): j for j, e in enumerate(episodes)}
        for r in mine:
            i, j = seeds.index(int(r["seed"])), ep_index[int(r["episode"])]
            values[i, j] = [np.float32(r[f"{variable}_{c}"]) for c in tcols]
            means[i, j] = np.float32(r[f"{variable}_episode_mean"])
        coords = {"seed": seeds, "episode": episodes, "time": ("time", times, {"units": "s"})}
        ds = xr.Dataset(
            {
                variable: (("seed", "episode", "time"), values, {"units": meta["units"]}),
                f"{variable}_episode_mean": (("seed", "episode"), means, {"units": "m"}),
                "reynolds": (("episode", "time"), re, {"units": "1"}),
                "field_id": (("episode",), field_id),
            },
            coords=coords,
        )
        attrs = dict(info["attrs"])
        evaluated = json.loads(attrs["eval_config"])
        attrs["stats"] = {k: evaluated.get(k, LEGACY_STATS.get(k)) for k in STATS}
        ds.attrs = {**attrs, "paths": [str(folder)]}
        out[name] = ds
    return out


def combine(*groups: dict[str, xr.Dataset]) -> dict[str, xr.Dataset]:
    """Join result sets (:func:`load_results`, :func:`load_compact`, :func:`from_dataset`).

    Raises
    ------
    ResultsError
        If a name appears twice, or a set was evaluated under another protocol (other
        episodes, fields, wind data, statistics settings) than the first.
    """
    out: dict[str, xr.Dataset] = {}
    ref: xr.Dataset | None = None
    for group in groups:
        for name, ds in group.items():
            if name in out:
                raise ResultsError(
                    f"{name} is in two result sets ({out[name].attrs['paths'][0]} and "
                    f"{ds.attrs['paths'][0]}): give one another name"
                )
            if ref is None:
                ref = ds
            else:
                where, here = ref.attrs["paths"][0], ds.attrs["paths"][0]
                _check_equal(ref.attrs, ds.attrs, (*SHARED, "stats"), where, here)
                if not np.array_equal(ref["field_id"].values, ds["field_id"].values):
                    raise ResultsError(f"{here}: its episodes ran in other fields than {where}")
                short, full = sorted((ref, ds), key=lambda d: d.sizes["time"])
                rows = [time_index(full["time"].values, t) for t in short["time"].values]
                a = short["reynolds"].transpose("episode", "time").values
                b = full["reynolds"].transpose("episode", "time").values[:, rows]
                # the committed results may come from winds regenerated on other hardware:
                # equivalent, not bit-identical (the tolerance of the shipped reference)
                if not np.allclose(a, b, rtol=RTOL):
                    raise ResultsError(f"{here}: its episodes saw other winds than {where}")
            out[name] = ds
    return out


def format_rows(
    results: dict[str, xr.Dataset],
    names: Sequence[str] | None = None,
    times: Sequence[float] | None = None,
    variable: str = "position_error",
) -> str:
    """A Markdown table: one row per name, the estimate at ``times`` and over the episode.

    The episode column shows ± half the width of its CI; the estimator and intervals
    are those of the files' statistics settings (:func:`summarize`), one for all rows.
    """
    names = list(results) if names is None else list(names)
    first = results[names[0]]
    if times is None:
        times = json.loads(first.attrs["eval_config"])["table_times"]
    at, _ = summarize(results, variable, names, times=times)
    whole, _ = summarize(results, variable, names, episode_mean=True)
    conf = 100 * first.attrs["stats"]["confidence"]
    lines = [
        "| method | seeds | " + " | ".join(f"{t:g} s" for t in times) + " | episode |",
        "|---|---|" + "---|" * (len(times) + 1),
    ]
    for name in names:
        attrs = results[name].attrs
        label = attrs.get("label") or LABELS.get(name, name)
        seeds = str(results[name].sizes["seed"]) if attrs["learned"] else "—"
        e, w = at[name], whole[name]
        cells = [f"{p:.3f}" for p in e.point]
        cells.append(f"{float(w.point):.3f} ± {(float(w.high) - float(w.low)) / 2:.3f}")
        lines.append(f"| {label} | {seeds} | " + " | ".join(cells) + " |")
    est = at[names[0]].estimator
    return "\n".join(lines) + f"\n\n{variable} (m), {est}; ± half the {conf:g} % CI.\n"
