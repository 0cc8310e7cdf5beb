"""Pure estimators on score arrays (:mod:`windswarm.evaluation.metrics`)
=====================================================================

One data shape throughout: ``scores`` is an array ``(n_seeds, n_episodes, ...)``, one
score per training seed and evaluation episode, each already averaged over the team's
robots (robots of one team share the wind and the graph, so they are not independent
samples). Trailing axes (time, say) are carried along: every estimator reduces the
first two axes and returns an array of the trailing shape. Units are those of the
scores (m for position errors).

No randomness and no I/O here; the bootstrap lives in :mod:`.bootstrap`.

.. autosummary::

   aggregate_mean      mean over seeds and episodes
   aggregate_iqm       interquartile mean over the pooled seed x episode scores
   t_interval          mean and t-based CI over the episodes of one seed
   cluster_means       episode scores -> one score per cluster (wind field)
"""

from __future__ import annotations

import math

import numpy as np

IQM_CUT = 0.25  # fraction trimmed from each end by the interquartile mean


def _check(scores: np.ndarray, min_episodes: int = 1) -> np.ndarray:
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim < 2:
        raise ValueError(f"scores must be (n_seeds, n_episodes, ...), got shape {scores.shape}")
    if scores.shape[0] < 1 or scores.shape[1] < min_episodes:
        raise ValueError(
            f"scores of shape {scores.shape}: need >= 1 seed and >= {min_episodes} episodes"
        )
    return scores


def aggregate_mean(scores: np.ndarray) -> np.ndarray:
    """Mean over seeds and episodes.

    Parameters
    ----------
    scores : array, shape (n_seeds, n_episodes, ...)
        Per-episode scores (e.g. robot-mean position error, m).

    Returns
    -------
    array, shape (...)
        Same units as ``scores``.
    """
    return _check(scores).mean(axis=(0, 1))


def _iqm_last(pooled: np.ndarray) -> np.ndarray:
    # interquartile mean along the last axis: cut floor(N / 4) from each end (as trim_mean)
    n = pooled.shape[-1]
    cut = int(IQM_CUT * n)
    return np.sort(pooled, axis=-1)[..., cut : n - cut].mean(axis=-1)


def aggregate_iqm(scores: np.ndarray) -> np.ndarray:
    """Interquartile mean of the pooled seed x episode scores (rliable's IQM).

    The ``N = n_seeds * n_episodes`` scores are pooled and the mean of the middle 50 % is
    taken: ``floor(N / 4)`` scores are cut from each end (as ``scipy.stats.trim_mean``
    with 0.25, which rliable uses).

    Parameters
    ----------
    scores : array, shape (n_seeds, n_episodes, ...)

    Returns
    -------
    array, shape (...)
        Same units as ``scores``.
    """
    scores = _check(scores)
    pooled = scores.reshape(scores.shape[0] * scores.shape[1], *scores.shape[2:])
    return np.asarray(_iqm_last(np.moveaxis(pooled, 0, -1)))


ESTIMATORS = {"mean": aggregate_mean, "iqm": aggregate_iqm}
# the same estimators on pooled scores along the last axis (the bootstrap's fast layout)
POOLED_KERNELS = {aggregate_mean: lambda pooled: pooled.mean(axis=-1), aggregate_iqm: _iqm_last}


def t_interval(
    scores: np.ndarray, confidence: float = 0.95
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and two-sided Student-t confidence interval over episodes, one seed.

    ``mean +- t_{(1 + c) / 2, E - 1} s / sqrt(E)`` with ``s`` the sample standard
    deviation (ddof = 1) of the ``E`` episode scores.

    Parameters
    ----------
    scores : array, shape (1, n_episodes, ...)
        Scores of a single seed (a classical controller, or one checkpoint).
    confidence : float
        Coverage of the interval, e.g. 0.95.

    Returns
    -------
    mean, low, high : arrays, shape (...)
        Same units as ``scores``.
    """
    scores = _check(scores, min_episodes=2)
    if scores.shape[0] != 1:
        raise ValueError(
            f"t_interval is over the episodes of one seed; got {scores.shape[0]} seeds "
            "(use the bootstrap across seeds)"
        )
    # imported here: scipy.stats costs about 1 s at start-up, paid by every evaluation job
    from scipy import stats

    x = scores[0]
    n = x.shape[0]
    mean = x.mean(axis=0)
    half = stats.t.ppf(0.5 + confidence / 2, df=n - 1) * x.std(axis=0, ddof=1) / np.sqrt(n)
    return mean, mean - half, mean + half


def cluster_means(scores: np.ndarray, clusters: np.ndarray) -> np.ndarray:
    """Average the episodes of each cluster (e.g. the episodes run in one wind field).

    Parameters
    ----------
    scores : array, shape (n_seeds, n_episodes, ...)
    clusters : array, shape (n_episodes,)
        Cluster label of each episode (the field id).

    Returns
    -------
    array, shape (n_seeds, n_clusters, ...)
        Clusters in increasing label order. With equally many episodes per cluster the
        grand mean is unchanged.
    """
    scores = _check(scores)
    clusters = np.asarray(clusters)
    if clusters.shape != (scores.shape[1],):
        raise ValueError(f"clusters must have shape ({scores.shape[1]},), got {clusters.shape}")
    labels = np.unique(clusters)
    return np.stack([scores[:, clusters == c].mean(axis=1) for c in labels], axis=1)


def interior_robots(n: int) -> np.ndarray:
    """Indices of the robots off the lattice's border, ``(side - 2)^2`` of them.

    Robot ``row * side + col`` (:func:`windswarm.swarm.formation.lattice`); 9 of 25.
    """
    side = math.isqrt(n)
    if side * side != n or side < 3:
        raise ValueError(f"n = {n}: interior robots need a square lattice of side >= 3")
    rows, cols = np.divmod(np.arange(n), side)
    inner = (rows > 0) & (rows < side - 1) & (cols > 0) & (cols < side - 1)
    return np.flatnonzero(inner)
