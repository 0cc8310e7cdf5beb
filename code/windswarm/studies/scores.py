"""Per-field scores of evaluation records, for the studies (:mod:`windswarm.studies.scores`)
==========================================================================================

Both studies score a method the way the README's headline does: the robot-mean position
error (m) averaged over the profile's table instants after 0 s (``evaluation.table_times``:
10, 20, ..., 60 s in the default profile, the paper's Table I columns), then averaged over
the episodes of each wind field. The field is the
unit of every interval (episodes in one field correlate at about 0.9), the training seed a
second level when there are several.

.. autosummary::

   field_scores    one record -> (seeds, fields) scores, all or interior robots
   interval        mean and 95 % interval of a score array
   ratio_interval  ratio of two methods' means, bootstrap paired over the fields
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from windswarm.evaluation import bootstrap, metrics
from windswarm.evaluation.metrics import interior_robots
from windswarm.evaluation.results import ResultsError, time_index


def instants(attrs: dict) -> tuple[float, ...]:
    """Instants averaged into an episode's score, s: the record's table times after 0 s
    (the default profile's 10, ..., 60 s are the headline's '10-60 s avg')."""
    times = json.loads(attrs["eval_config"])["table_times"]
    return tuple(float(t) for t in times if t > 0)


def field_scores(path: str | Path, robots: str = "all") -> tuple[np.ndarray, np.ndarray, dict]:
    """Scores of one evaluation record, per training seed and wind field.

    Parameters
    ----------
    path : path
        A file of ``windswarm evaluate`` with ``position_error`` per robot.
    robots : {"all", "interior"}
        Robots the error is averaged over (the authors' ablation scored the 9 interior
        robots of the 5 x 5 team).

    Returns
    -------
    scores : array, shape (n_seeds, n_fields)
        Position error, m.
    fields : array of int, shape (n_fields,)
        Field ids, increasing.
    attrs : dict
        The record's global attributes.

    Raises
    ------
    ResultsError
        Naming the file, when it lacks the per-robot error or holds non-finite values.
    """
    with xr.open_dataset(path, engine="netcdf4") as ds:
        if "position_error" not in ds or "robot" not in ds["position_error"].dims:
            raise ResultsError(f"{path}: no per-robot position_error")
        err = ds["position_error"].isel(method=0)
        if robots == "interior":
            err = err.isel(robot=interior_robots(ds.sizes["robot"]))
        elif robots != "all":
            raise ValueError(f"robots = {robots!r}: choose all or interior")
        attrs = dict(ds.attrs)
        time = ds["time"].values
        rows = [time_index(time, t) for t in instants(attrs)]
        x = err.mean("robot").transpose("seed", "episode", "time").values[:, :, rows]
        fields = ds["field_id"].values
    if not np.isfinite(x).all():
        raise ResultsError(f"{path}: non-finite position errors")
    per_episode = x.mean(axis=2)  # (S, E)
    return metrics.cluster_means(per_episode, fields), np.unique(fields), attrs


def interval(
    scores: np.ndarray, reps: int, seed: int, confidence: float = 0.95
) -> tuple[float, float, float]:
    """Mean and ``confidence`` interval of ``scores`` (seeds, fields), m.

    Student t over the fields for one seed; a seed x field bootstrap for several.
    """
    if scores.shape[0] == 1:
        mean, low, high = metrics.t_interval(scores, confidence)
        return float(mean), float(low), float(high)
    rng = np.random.default_rng(seed)
    point, ci = bootstrap.bootstrap_ci(scores, metrics.aggregate_mean, reps, rng, confidence)
    return float(point), float(ci[0]), float(ci[1])


def ratio_interval(
    numerator: np.ndarray, denominator: np.ndarray, reps: int, seed: int, confidence: float = 0.95
) -> tuple[float, float, float]:
    """Ratio of the means of two methods run in the same fields, with a paired bootstrap
    interval (one draw of fields for both; seeds drawn per method), dimensionless."""
    rng = np.random.default_rng(seed)
    point, ci = bootstrap.ratio_ci(
        numerator, denominator, metrics.aggregate_mean, reps, rng, confidence
    )
    return float(point), float(ci[0]), float(ci[1])
