"""Does a neighbour's past hold a robot's future? (:mod:`windswarm.evaluation.anticipation`)
==========================================================================================

A robot that holds its station (the default ``station`` target; the observer keeps it
within millimetres of its lattice point) feels the drag ``f = c |w| w`` of the wind ``w``
at a fixed point, ``c = 0.5 rho C_d A`` (``SwarmConfig.drag_factor``). So the drag two
robots feel is the drag of the wind at two fixed points, sampled here with the project's
sampler (:meth:`~windswarm.wind.sampler.WindBank.sample_host`) at the control rate.

For each *anchor* (a robot) at a random point of a field, the local mean wind ``U`` (the
time mean of ``w`` at the anchor over the window) fixes two directions, ``e = U / |U|``
(along) and its normal (across). Neighbours sit at ``anchor - s e`` (``s > 0``: upwind,
``s < 0``: downwind) and ``anchor + s n``. For each pair the lagged correlation

    rho(tau) = corr(f_nb[t - tau], f_anchor[t])

of the two drag series (their fluctuations about the time mean, as 2-D vectors:
``sum_c cov_c / sqrt(sum_c var_c(nb) sum_c var_c(anchor))``) is computed for lags
``tau`` in steps of ``dt``, and the same for the one-step increments ``f[t] - f[t-1]``
(what an observer that extrapolates its own past cannot know). If the turbulence is
advected (Taylor's frozen flow), an upwind neighbour at ``s`` leads by ``s / |U|``: the
correlation peaks at ``tau = s / |U|``.

.. autosummary::

   AnticipationConfig   anchors, separations, lags, window
   lagged_correlation   rho(tau) of two (vector) series, the estimator of this module
   drag_series          drag at fixed points over time, from a WindBank
   anticipation         every anchor x neighbour of a bank -> per-lag curves and peaks
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from windswarm.wind import WindBank


@dataclass
class AnticipationConfig:
    """Settings of :func:`anticipation`."""

    anchors: int = 16
    """Anchor robots per field, count (random points, from ``seed``)."""
    separations: tuple[float, ...] = (0.8, 1.6, 2.4, 3.2, 4.0)
    """Distances of the neighbours from the anchor, m (0.8 m: the lattice spacing)."""
    max_lag: int = 30
    """Largest lag either way, control steps."""
    dt: float = 1.0 / 15.0
    """Sampling period, s (the control step)."""
    duration: float = 60.0
    """Length of each series, s (an episode)."""
    t_start: float = 0.0
    """Time of the first sample, s."""
    drag_factor: float = 0.5 * 1.184 * 0.47 * math.pi * 0.1**2
    """c of f = c |w| w, kg m-1 (``SwarmConfig.drag_factor`` of the default robot)."""
    seed: int = 0
    """Seed of the anchor points."""


def lagged_correlation(lead: np.ndarray, follow: np.ndarray, max_lag: int) -> np.ndarray:
    """``rho(tau) = corr(lead[t - tau], follow[t])`` for ``tau = -max_lag, ..., max_lag``.

    Parameters
    ----------
    lead, follow : array, shape (..., T, C)
        Series of C-component vectors (C = 1 for scalars), sampled on the same T instants.
        ``rho(tau) > rho(0)`` at ``tau > 0``: ``lead``'s past holds ``follow``'s present.
    max_lag : int
        Largest lag, samples; below T - 1.

    Returns
    -------
    array, shape (..., 2 max_lag + 1)
        The vector correlation ``sum_c cov_c / sqrt(sum_c var_c(lead) sum_c var_c(follow))``
        over the ``T - |tau|`` overlapping pairs (each with its own means), in
        ``[-1, 1]``; NaN where a series is constant.
    """
    lead, follow = np.asarray(lead, np.float64), np.asarray(follow, np.float64)
    if lead.shape != follow.shape or lead.ndim < 2:
        raise ValueError(
            f"lead and follow need one shape (..., T, C): {lead.shape}, {follow.shape}"
        )
    T = lead.shape[-2]
    if not 0 <= max_lag < T - 1:
        raise ValueError(f"max_lag = {max_lag}: must be in [0, {T - 1}) for {T} samples")
    out = np.empty((*lead.shape[:-2], 2 * max_lag + 1))
    for i, tau in enumerate(range(-max_lag, max_lag + 1)):
        t0, t1 = max(0, tau), T + min(0, tau)  # follow[t] for t in [t0, t1)
        a, b = lead[..., t0 - tau : t1 - tau, :], follow[..., t0:t1, :]
        a = a - a.mean(axis=-2, keepdims=True)
        b = b - b.mean(axis=-2, keepdims=True)
        cov = (a * b).sum(axis=(-2, -1))
        norm = np.sqrt((a * a).sum(axis=(-2, -1)) * (b * b).sum(axis=(-2, -1)))
        with np.errstate(divide="ignore", invalid="ignore"):
            out[..., i] = np.where(norm > 0, cov / norm, np.nan)
    return out


def drag_series(
    winds: WindBank, field: int, points: np.ndarray, times: np.ndarray, drag_factor: float
) -> tuple[np.ndarray, np.ndarray]:
    """Wind and drag at fixed points of one field.

    Parameters
    ----------
    winds : WindBank
    field : int
        Index of the field in ``winds``.
    points : array, shape (P, 2)
        Positions, m (wrapped periodically by the sampler).
    times : array, shape (T,)
        Instants, s, within the bank's window.
    drag_factor : float
        c of f = c |w| w, kg m-1 (a robot at rest).

    Returns
    -------
    wind : array, shape (P, T, 2)
        m/s.
    drag : array, shape (P, T, 2)
        N.
    """
    xy = np.ascontiguousarray(np.asarray(points, np.float64).T[:, None, :])  # (2, 1, P)
    fields = np.array([field], dtype=np.int64)
    wind = np.stack([winds.sample_host(fields, float(t), xy)[:2, 0] for t in times])  # (T, 2, P)
    wind = wind.transpose(2, 0, 1).astype(np.float64)  # (P, T, 2)
    speed = np.sqrt((wind * wind).sum(axis=-1, keepdims=True))
    return wind, drag_factor * speed * wind


def anticipation(winds: WindBank, cfg: AnticipationConfig) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The lagged drag correlations of every anchor and neighbour in every field of ``winds``.

    Parameters
    ----------
    winds : WindBank
        The fields (the validation split for the figure).
    cfg : AnticipationConfig

    Returns
    -------
    pairs : DataFrame
        One row per (field, anchor, direction, separation, lag): ``field_id``, ``anchor``,
        ``direction`` (``self``, ``along``, ``across``), ``separation_m`` (along: > 0
        upwind), ``mean_speed_m_s`` (|U| at the anchor), ``lag_steps``, ``lag_s``,
        ``corr_drag`` and ``corr_increment`` (dimensionless).
    peaks : DataFrame
        One row per (field, anchor, neighbour): ``lag_peak_s`` and ``corr_peak`` of the
        drag correlation, ``corr_lag0``, ``corr_lag1`` (one step: the latest a neighbour's
        estimate is known), the same for the increments, and ``advection_s = s / |U|``.
    """
    rng = np.random.default_rng(cfg.seed)
    steps = int(round(cfg.duration / cfg.dt))
    times = cfg.t_start + cfg.dt * np.arange(steps + 1)
    lags = np.arange(-cfg.max_lag, cfg.max_lag + 1)
    rows, peaks = [], []
    for f in range(winds.num_fields):
        anchors = rng.uniform(0, 1, size=(cfg.anchors, 2)) * [winds.lx, winds.ly]
        wind, _ = drag_series(winds, f, anchors, times, cfg.drag_factor)
        mean = wind.mean(axis=1)  # (A, 2) m/s, the local mean wind
        for a in range(cfg.anchors):
            speed = float(np.hypot(*mean[a]))
            e = mean[a] / speed if speed > 0 else np.array([1.0, 0.0])
            normal = np.array([-e[1], e[0]])
            neighbours = [("self", 0.0, anchors[a])]
            for s in cfg.separations:
                neighbours += [("along", s, anchors[a] - s * e), ("along", -s, anchors[a] + s * e)]
                neighbours += [("across", s, anchors[a] + s * normal)]
                neighbours += [("across", -s, anchors[a] - s * normal)]
            points = np.stack([p for _, _, p in neighbours])
            _, drag = drag_series(winds, f, points, times, cfg.drag_factor)  # (P, T, 2)
            increment = np.diff(drag, axis=1)
            anchor = np.broadcast_to(drag[0], drag.shape)
            rho = lagged_correlation(drag, anchor, cfg.max_lag)  # (P, lags)
            anchor_inc = np.broadcast_to(increment[0], increment.shape)
            rho_inc = lagged_correlation(increment, anchor_inc, cfg.max_lag)
            for p, (direction, s, _) in enumerate(neighbours):
                base = dict(field_id=int(winds.ids[f]), anchor=a, direction=direction)
                base.update(separation_m=s, mean_speed_m_s=speed)
                for i, lag in enumerate(lags):
                    rows.append(
                        dict(
                            **base,
                            lag_steps=int(lag),
                            lag_s=float(lag * cfg.dt),
                            corr_drag=float(rho[p, i]),
                            corr_increment=float(rho_inc[p, i]),
                        )
                    )
                zero = cfg.max_lag
                best = int(np.nanargmax(rho[p])) if np.isfinite(rho[p]).any() else zero
                peaks.append(
                    dict(
                        **base,
                        advection_s=abs(s) / speed if speed > 0 else math.inf,
                        lag_peak_s=float(lags[best] * cfg.dt),
                        corr_peak=float(rho[p, best]),
                        corr_lag0=float(rho[p, zero]),
                        corr_lag1=float(rho[p, zero + 1]),
                        corr_increment_lag0=float(rho_inc[p, zero]),
                        corr_increment_lag1=float(rho_inc[p, zero + 1]),
                    )
                )
    return pd.DataFrame(rows), pd.DataFrame(peaks)


def summarize(pairs: pd.DataFrame) -> pd.DataFrame:
    """Mean correlation per (direction, separation, lag) over fields and anchors.

    Returns
    -------
    DataFrame
        ``direction``, ``separation_m``, ``lag_steps``, ``lag_s``, ``corr_drag``,
        ``corr_increment`` (means) and ``pairs`` (how many anchor-neighbour pairs).
    """
    keys = ["direction", "separation_m", "lag_steps", "lag_s"]
    out = pairs.groupby(keys, as_index=False).agg(
        corr_drag=("corr_drag", "mean"),
        corr_increment=("corr_increment", "mean"),
        pairs=("corr_drag", "size"),
    )
    return out
