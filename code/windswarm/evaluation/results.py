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
shipped ones without rerunning them (:func:`format_rows`). A study's export adds key
columns (its dimensions: train k and test k, model and budget multiple, ...), more
variables (the control effort, N) and the robots scored; an episode's headline statistic
is the mean of its columns after 0 s.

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
from windswarm.evaluation.protocol import LABELS, PROTOCOL, RECORDED
from windswarm.evaluation.reference import RTOL

# attributes that must agree between every file of one table or figure
SHARED = ("protocol", "split", "episodes", "episode_seed", "field_ids", "dt", "episode_steps")
SHARED += ("wind_index_sha256", "robots")  # robots: absent when every robot is averaged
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
    paths: Sequence[str | Path],
    variables: Sequence[str] = ("position_error",),
    robots: str = "all",
    names: Sequence[str] | None = None,
) -> dict[str, xr.Dataset]:
    """Robot-mean records of evaluation files, one Dataset per ``name``.

    Parameters
    ----------
    paths : sequence of path
        Files written by ``windswarm evaluate`` (any order).
    variables : sequence of str
        Recorded variables to read (see :data:`~windswarm.evaluation.protocol.RECORDED`).
    robots : {"all", "interior"}
        Robots averaged: every one, or those off the lattice's border
        (:func:`windswarm.evaluation.metrics.interior_robots`, recorded as the ``robots``
        attribute; results of other robots are not combined).
    names : sequence of str, optional
        The name to group each file under (one per path), instead of its ``name``
        attribute: a study's records that share a name (the budget's ``x4`` of two models).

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
    if names is not None and len(names) != len(paths):
        raise ResultsError(f"{len(names)} names for {len(paths)} evaluation files")
    records = []
    for path in paths:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            records.append((path, _robot_mean(ds, variables, path, robots)))
    return _group(records, names)


def from_dataset(
    ds: xr.Dataset, variables: Sequence[str] = ("position_error",), source: str = "<memory>"
) -> dict[str, xr.Dataset]:
    """:func:`load_results` of one evaluation held in memory (``protocol.evaluate``)."""
    return _group([(source, _robot_mean(ds, variables, source))])


def _robot_mean(ds: xr.Dataset, variables: Sequence[str], path, robots: str = "all") -> xr.Dataset:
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
    data = ds[list(variables)]
    if robots != "all":
        data = data.isel(robot=_robot_subset(ds.sizes["robot"], robots, path))
        attrs["robots"] = robots
    means = data.mean("robot").isel(method=0, drop=True).load()
    means["reynolds"] = ds["reynolds"].load()
    means["field_id"] = ds["field_id"].load()
    means.attrs = attrs
    return means


def _robot_subset(n: int, robots: str, path) -> np.ndarray:
    """Indices of the ``robots`` of an ``n``-robot team."""
    if robots != "interior":
        raise ResultsError(f"robots = {robots!r}: choose all or interior")
    from windswarm.evaluation.metrics import interior_robots

    try:
        return interior_robots(n)
    except ValueError as exc:
        raise ResultsError(f"{path}: {exc}") from None


def _group(
    records: list[tuple[Any, xr.Dataset]], names: Sequence[str] | None = None
) -> dict[str, xr.Dataset]:
    """Check that records share one protocol; stack the seeds of each name (or ``names``)."""
    groups: dict[str, list[xr.Dataset]] = {}
    ref_attrs, ref_path, ref_re = None, None, None
    for index, (path, means) in enumerate(records):
        attrs = means.attrs
        if ref_attrs is None:
            ref_attrs, ref_path, ref_re = attrs, path, means["reynolds"].values
        _check_equal(ref_attrs, attrs, (*SHARED, "stats"), ref_path, path)
        if not np.allclose(means["reynolds"].values, ref_re, rtol=1e-6):
            raise ResultsError(f"{path}: its episodes saw other winds than {ref_path}")
        means.attrs = {**attrs, "paths": [str(path)]}
        groups.setdefault(attrs["name"] if names is None else names[index], []).append(means)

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
    arrays, time = _select(results, variable, names, times, episode_mean, max_points)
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


def _select(
    results: dict[str, xr.Dataset],
    variable: str,
    names: list[str],
    times: Sequence[float] | None,
    episode_mean: bool,
    max_points: int,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The (seed, episode[, time]) arrays :func:`summarize` estimates, and their times, s."""
    time = results[names[0]]["time"].values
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
    return arrays, time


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
RESERVED = ("name", "seed", "episode", "field_id")  # columns a key column may not take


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


def _units(variable: str) -> str:
    if variable not in RECORDED:
        raise ResultsError(f"{variable}: not a recorded variable ({', '.join(RECORDED)})")
    return RECORDED[variable][0]


def write_compact(
    results: dict[str, xr.Dataset],
    out_dir: str | Path,
    times: Sequence[float] | None = None,
    variable: str = "position_error",
    extra: Sequence[str] = (),
) -> list[Path]:
    """Write the per-episode results of every name at ``times`` (see :data:`COMPACT_README`).

    Parameters
    ----------
    results : dict
        From :func:`load_results` (one protocol) or :func:`load_compact`. A Dataset's
        ``keys`` attribute (column -> text, the same columns for every name) adds key
        columns after ``name``: a study's dimensions (``windswarm export-results
        --record``, ``--key-attr``).
    out_dir : path
        Folder to write ``protocol.json``, ``episodes.csv``, ``<variable>.csv`` (and one
        per ``extra``) and a ``README.md`` into; each file is written atomically.
    times : sequence of float, optional
        Times to keep, s (default: the files' ``evaluation.table_times``).
    variable : str
        The recorded variable to keep.
    extra : sequence of str
        More recorded variables, each in its own CSV of the same layout (the control
        effort: ``control_magnitude`` and its components, N).

    Returns
    -------
    list of Path
        The files written.
    """
    if not results:
        raise ResultsError("no results to export")
    out_dir = Path(out_dir)
    first = next(iter(results.values()))
    time = first["time"].values
    if times is None:
        times = json.loads(first.attrs["eval_config"])["table_times"]
    rows = [time_index(time, t) for t in times]
    tcols = [f"{t:g}s" for t in times]
    keys, variables = _key_columns(results), [variable, *extra]

    meta = _protocol(results, variables, times, [float(time[r]) for r in rows], keys)
    texts = {
        "protocol.json": json.dumps(meta, indent=1, sort_keys=True) + "\n",
        "episodes.csv": _csv_text(*_episode_table(first, rows, tcols)),
    }
    for name in variables:
        texts[f"{name}.csv"] = _csv_text(*_variable_table(results, name, rows, tcols, keys))
    texts["README.md"] = _readme(results, variables, keys, first.attrs.get("robots"))
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for filename, text in texts.items():
        _atomic_text(out_dir / filename, text)
        written.append(out_dir / filename)
    return written


def _key_columns(results: dict[str, xr.Dataset]) -> list[str]:
    """The key columns of every name's ``keys`` attribute (they must agree)."""
    columns: list[str] | None = None
    for name, ds in results.items():
        mine = list(ds.attrs.get("keys", {}))
        if columns is None:
            columns = mine
        elif mine != columns:
            raise ResultsError(f"{name}: key columns {mine}, not {columns} as the first name's")
    taken = [c for c in columns or [] if c in RESERVED]
    if taken:
        raise ResultsError(f"key columns {taken} would replace the columns {list(RESERVED)}")
    return columns or []


def _episode_table(first: xr.Dataset, rows: list[int], tcols: list[str]) -> tuple[list, list]:
    """Header and lines of ``episodes.csv``: field and mean Re of each episode."""
    re = first["reynolds"].transpose("episode", "time").values
    # compact results carry the mean over every step; a full record is averaged here
    whole = first["reynolds_episode_mean"].values if "reynolds_episode_mean" in first else None
    lines = [
        [int(e), int(first["field_id"].values[j])]
        + [repr(float(re[j, r])) for r in rows]
        + [repr(float(re[j].mean() if whole is None else whole[j]))]
        for j, e in enumerate(first["episode"].values)
    ]
    header = ["episode", "field_id", *(f"reynolds_{c}" for c in tcols), "reynolds_episode_mean"]
    return header, lines


def _variable_table(
    results: dict[str, xr.Dataset], variable: str, rows: list[int], tcols: list[str], keys
) -> tuple[list, list]:
    """Header and lines of ``<variable>.csv``: one per name, seed and episode."""
    lines = []
    for name, ds in results.items():
        values = ds[variable].transpose("seed", "episode", "time").values  # (S, E, T)
        if f"{variable}_episode_mean" in ds:  # compact results: the mean over every step
            means = ds[f"{variable}_episode_mean"].transpose("seed", "episode").values
        else:
            means = values.mean(axis=2)  # as summarize(episode_mean=True) computes it
        key_cells = [ds.attrs["keys"][k] for k in keys]
        for i, seed in enumerate(int(s) for s in ds["seed"].values):
            for j, e in enumerate(ds["episode"].values):
                cells = [_f32(values[i, j, r]) for r in rows] + [_f32(means[i, j])]
                field = int(ds["field_id"].values[j])
                lines.append([name, *key_cells, seed, int(e), field, *cells])
    header = ["name", *keys, "seed", "episode", "field_id", *(f"{variable}_{c}" for c in tcols)]
    header.append(f"{variable}_episode_mean")
    return header, lines


def _protocol(
    results: dict[str, xr.Dataset],
    variables: list[str],
    times: Sequence[float],
    times_read: list[float],
    keys: list[str],
) -> dict[str, Any]:
    """The content of ``protocol.json``."""
    methods = {}
    for name, ds in results.items():
        attrs = {k: _jsonable(v) for k, v in ds.attrs.items() if k not in ("stats", "paths")}
        seeds = [int(s) for s in ds["seed"].values]
        methods[name] = {"attrs": attrs, "seeds": seeds, "files": list(ds.attrs["paths"])}
    meta = {
        "format": COMPACT_FORMAT,
        "variable": variables[0],
        "units": _units(variables[0]),
        "table_times": [float(t) for t in times],
        "times_read": times_read,
        "methods": methods,
        "names": list(results),  # the order of the rows (the methods mapping is sorted)
    }
    # a study's export only: the ablation's files were written without these keys
    if len(variables) > 1:
        meta["extra_variables"] = {v: _units(v) for v in variables[1:]}
    if keys:
        meta["keys"] = keys
    return meta


def _readme(
    results: dict[str, xr.Dataset], variables: list[str], keys: list[str], robots: str | None
) -> str:
    """``README.md``: the ablation's text, and for a study's export what its rows hold."""
    text = COMPACT_README.format(methods=", ".join(f"`{n}`" for n in results))
    if not (keys or robots or len(variables) > 1):
        return text
    lines = ["", "This export:", ""]
    if keys:
        cols = ", ".join(f"`{k}`" for k in keys)
        lines.append(f"- Key columns after `name` (the study's dimensions of a method): {cols}.")
    if robots:
        lines.append(f"- Every error is the mean over the {robots} robots only (`robots`).")
    for name in variables[1:]:
        units, long_name = RECORDED[name]
        lines.append(f"- `{name}.csv`: the same lines for the robot-mean {long_name} ({units}).")
    lines.append(
        f"- The headline statistic of an episode is the mean of its `{variables[0]}_<t>s` "
        "columns after 0 s (10, ..., 60 s: the '10-60 s avg'); the studies average it over "
        "the episodes of each field (`field_id`)."
    )
    return text + "\n".join(lines) + "\n"


def load_compact(folder: str | Path) -> dict[str, xr.Dataset]:
    """Read the results of :func:`write_compact` in the form of :func:`load_results`.

    Each Dataset holds every variable of the folder on ``(seed, episode, time)`` at the
    times read, ``<variable>_episode_mean`` on ``(seed, episode)`` (used by
    :func:`summarize` for the episode mean), ``reynolds`` on ``(episode, time)``,
    ``reynolds_episode_mean``, ``field_id``, and the attributes of ``protocol.json``
    (a study's key columns as the ``keys`` attribute).
    """
    folder = Path(folder)
    meta_path = folder / "protocol.json"
    if not meta_path.is_file():
        raise ResultsError(f"{folder}: no protocol.json (write it with windswarm export-results)")
    meta = json.loads(meta_path.read_text())
    if meta.get("format") != COMPACT_FORMAT:
        raise ResultsError(f"{meta_path}: format {meta.get('format')!r}, not {COMPACT_FORMAT}")
    times = np.array(meta["times_read"])
    tcols = [f"{t:g}s" for t in meta["table_times"]]
    with open(folder / "episodes.csv", newline="") as f:
        ep = list(csv.DictReader(f))
    episodes = np.array([int(r["episode"]) for r in ep])
    field_id = np.array([int(r["field_id"]) for r in ep])
    re = np.array([[float(r[f"reynolds_{c}"]) for c in tcols] for r in ep])
    re_mean = np.array([float(r["reynolds_episode_mean"]) for r in ep])
    units = {meta["variable"]: meta["units"], **meta.get("extra_variables", {})}
    tables = {}
    for variable in units:
        with open(folder / f"{variable}.csv", newline="") as f:
            tables[variable] = list(csv.DictReader(f))

    out = {}
    for name in meta["names"]:
        info = meta["methods"][name]
        data: dict[str, Any] = {}
        for variable, unit in units.items():
            values, means = _read_lines(folder, tables[variable], name, info, variable, tcols, ep)
            data[variable] = (("seed", "episode", "time"), values, {"units": unit})
            data[f"{variable}_episode_mean"] = (("seed", "episode"), means, {"units": unit})
        data["reynolds"] = (("episode", "time"), re, {"units": "1"})
        data["reynolds_episode_mean"] = (("episode",), re_mean, {"units": "1"})
        data["field_id"] = (("episode",), field_id)
        coords = {"seed": info["seeds"], "episode": episodes}
        coords["time"] = ("time", times, {"units": "s"})
        ds = xr.Dataset(data, coords=coords)
        attrs = dict(info["attrs"])
        evaluated = json.loads(attrs["eval_config"])
        attrs["stats"] = {k: evaluated.get(k, LEGACY_STATS.get(k)) for k in STATS}
        ds.attrs = {**attrs, "paths": [str(folder)]}
        out[name] = ds
    return out


def _read_lines(
    folder: Path,
    rows: list[dict[str, str]],
    name: str,
    info: dict[str, Any],
    variable: str,
    tcols: list[str],
    ep: list[dict[str, str]],
) -> tuple[np.ndarray, np.ndarray]:
    """(seed, episode, time) values and (seed, episode) means of ``name`` in ``<variable>.csv``."""
    mine = [r for r in rows if r["name"] == name]
    seeds, keys = info["seeds"], info["attrs"].get("keys", {})
    shape = (len(seeds), len(ep))
    if len(mine) != shape[0] * shape[1]:
        raise ResultsError(
            f"{folder}: {name} has {len(mine)} lines in {variable}.csv, "
            f"not {shape[0] * shape[1]} ({len(seeds)} seeds x {len(ep)} episodes)"
        )
    values = np.zeros((*shape, len(tcols)), dtype=np.float32)
    means = np.zeros(shape, dtype=np.float32)
    ep_index = {int(r["episode"]): j for j, r in enumerate(ep)}
    for r in mine:
        moved = [k for k, v in keys.items() if r[k] != v]
        if moved:
            raise ResultsError(f"{folder}: {name} has other {moved} in {variable}.csv")
        i, j = seeds.index(int(r["seed"])), ep_index[int(r["episode"])]
        values[i, j] = [np.float32(r[f"{variable}_{c}"]) for c in tcols]
        means[i, j] = np.float32(r[f"{variable}_episode_mean"])
    return values, means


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
