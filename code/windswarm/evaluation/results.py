"""Reading evaluation outputs for tables and figures (:mod:`windswarm.evaluation.results`)
======================================================================================

:func:`load_results` opens the netCDF files written by ``windswarm evaluate``, averages
each variable over the team's robots (the robots of one episode are not independent)
and groups the files by their ``name`` attribute, stacking the training seeds. It
refuses to put together files evaluated under different protocols (other episodes,
fields, wind data or statistics settings). :func:`summarize` turns one variable into
interval estimates with the settings the files were evaluated with.

.. autosummary::

   load_results   files -> {name: Dataset (seed, episode, time)}
   scores         one variable of every name as (n_seeds, n_episodes, n_time) arrays
   summarize      interval estimates at chosen times, or of the episode mean
   time_index     the record row of a table time
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from windswarm.evaluation import bootstrap
from windswarm.evaluation.protocol import CLASSICAL, PROTOCOL

# attributes that must agree between every file of one table or figure
SHARED = ("protocol", "split", "episodes", "episode_seed", "field_ids", "dt", "episode_steps")
SHARED += ("wind_index_sha256",)
# ... and within one name (the seeds of one method)
PER_NAME = ("method", "n", "k")
STATS = ("confidence", "bootstrap_reps", "iqm_min_seeds", "ci_unit", "seed")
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
    groups: dict[str, list[xr.Dataset]] = {}
    ref_attrs, ref_path, ref_re = None, None, None
    for path in paths:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            attrs = dict(ds.attrs)
            if attrs.get("protocol") != PROTOCOL:
                raise ResultsError(f"{path}: not a {PROTOCOL} evaluation file")
            stats = {k: json.loads(attrs["eval_config"])[k] for k in STATS}
            attrs["stats"] = stats
            missing = [v for v in variables if v not in ds]
            if missing:
                raise ResultsError(f"{path}: no variable(s) {missing}")
            means = ds[list(variables)].mean("robot").isel(method=0, drop=True).load()
            means["reynolds"] = ds["reynolds"].load()
            means["field_id"] = ds["field_id"].load()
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
    estimator : {"mean", "iqm"}, optional
        Default: :func:`~windswarm.evaluation.bootstrap.choose_estimator` over the
        learned names, so one estimator serves all rows.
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
        arrays = {name: a.mean(axis=2) for name, a in arrays.items()}
        time = np.asarray(time.mean())
    else:
        if times is not None:
            rows = [time_index(time, t) for t in times]
        else:
            rows = list(range(0, len(time), -(-len(time) // max_points)))
            rows += [len(time) - 1] if rows[-1] != len(time) - 1 else []
        arrays = {name: a[:, :, rows] for name, a in arrays.items()}
        time = time[rows]
    if estimator is None:
        learned = [n for n in names if results[n].attrs["method"] not in CLASSICAL]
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
