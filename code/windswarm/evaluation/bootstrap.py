"""Interval estimates across training seeds and episodes (:mod:`windswarm.evaluation.bootstrap`)
==============================================================================================

Scores are ``(n_seeds, n_units, ...)`` arrays as in :mod:`.metrics`. The unit is what
varies independently: by default the *wind field* (``evaluation.ci_unit: field``). The
protocol runs several episodes, from distinct starts, in each test field; they share the
field's turbulence and their errors correlate at about 0.9, so they are averaged per field
first (:func:`~.metrics.cluster_means`) and the field means are resampled. A third level
(episodes within fields) is not resampled: it would add only the small within-field
spread, which the field means already carry, and resampling the top level alone is the
conservative choice for nested data.

Every evaluation field is run by every checkpoint (the frozen protocol shares the
episodes), so the design is *crossed*: a training seed is one checkpoint that plays all
fields. A bootstrap replicate therefore redraws, independently and with replacement, the
``n_seeds`` seeds as whole checkpoints and the ``n_units`` fields (the same fields for
every seed), and recomputes the statistic on that ``(n_seeds, n_units)`` block.
This is rliable's stratified bootstrap with the strata of our design: rliable redraws
runs independently within each task, which assumes a separate training run per task
and would understate the seed-to-seed spread here, where the seeds are shared by all
episodes. With one seed it is the ordinary bootstrap over episodes.

Every draw comes from the ``numpy.random.Generator`` passed in (never the global RNG;
rliable's ``StratifiedBootstrap`` falls back to ``np.random.choice``). All indices are
drawn before any work, so the result does not depend on how the work is chunked.

.. autosummary::

   bootstrap_replicates   the statistic on each resampled block
   bootstrap_ci           point estimate and percentile interval
   ratio_ci               ratio of two methods' statistics, paired over episodes
   crossed_ratio_interval ratio with a seed x field random-effects interval (few seeds)
   choose_estimator       mean, or IQM where every learned method has >= 3 seeds
   interval_estimates     rliable-style estimates for a dict of methods
   Estimate
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from windswarm.evaluation.metrics import ESTIMATORS, POOLED_KERNELS, cluster_means, t_interval

Statistic = Callable[[np.ndarray], np.ndarray]
CHUNK_ELEMENTS = 1 << 22  # gathered scores per chunk (4 M float64 = 32 MB)


def _draws(n_seeds: int, n_units: int, reps: int, rng: np.random.Generator):
    seeds = rng.integers(0, n_seeds, size=(reps, n_seeds))
    units = rng.integers(0, n_units, size=(reps, n_units))
    return seeds, units


def _apply(
    scores: np.ndarray, seeds: np.ndarray, units: np.ndarray, statistic: Statistic
) -> np.ndarray:
    reps, (n_seeds, n_units), rest = seeds.shape[0], scores.shape[:2], scores.shape[2:]
    kernel = POOLED_KERNELS.get(statistic)
    if kernel is None:  # any statistic of (S, E, ...) arrays
        out = np.empty((reps, *rest))
        chunk = max(1, CHUNK_ELEMENTS // max(1, scores.size))
        for start in range(0, reps, chunk):
            s, u = seeds[start : start + chunk], units[start : start + chunk]
            block = scores[s[:, :, None], u[:, None, :]]  # (r, S, E, ...)
            out[start : start + chunk] = statistic(np.moveaxis(block, 0, 2))  # on (S, E, r, ...)
        return out
    # mean and IQM: gather into (..., r, S * E), contiguous along the pooled scores
    flat = np.ascontiguousarray(np.moveaxis(scores.reshape(n_seeds, n_units, -1), 2, 0))
    out = np.empty((reps, flat.shape[0]))
    chunk = max(1, CHUNK_ELEMENTS // max(1, scores.size))
    for start in range(0, reps, chunk):
        s, u = seeds[start : start + chunk], units[start : start + chunk]
        block = flat[:, s[:, :, None], u[:, None, :]]  # (R, r, S, E)
        out[start : start + chunk] = kernel(block.reshape(*block.shape[:2], -1)).T
    return out.reshape(reps, *rest)


def bootstrap_replicates(
    scores: np.ndarray, statistic: Statistic, reps: int, rng: np.random.Generator
) -> np.ndarray:
    """The statistic on ``reps`` resampled ``(seed, episode)`` blocks.

    Parameters
    ----------
    scores : array, shape (n_seeds, n_episodes, ...)
    statistic : callable
        Reduces the first two axes of an array ``(S, E, ...)``, e.g.
        :func:`~windswarm.evaluation.metrics.aggregate_iqm`.
    reps : int
        Number of bootstrap replicates.
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    array, shape (reps, ...)
    """
    scores = np.asarray(scores, dtype=np.float64)
    if reps < 1:
        raise ValueError(f"reps = {reps}: must be >= 1")
    seeds, units = _draws(scores.shape[0], scores.shape[1], reps, rng)
    return _apply(scores, seeds, units, statistic)


def _percentiles(replicates: np.ndarray, confidence: float) -> np.ndarray:
    alpha = 1.0 - confidence
    return np.percentile(replicates, [100 * alpha / 2, 100 * (1 - alpha / 2)], axis=0)


def bootstrap_ci(
    scores: np.ndarray,
    statistic: Statistic,
    reps: int,
    rng: np.random.Generator,
    confidence: float = 0.95,
) -> tuple[np.ndarray, np.ndarray]:
    """Point estimate and percentile bootstrap interval.

    Returns
    -------
    point : array, shape (...)
        ``statistic(scores)``.
    ci : array, shape (2, ...)
        Lower and upper ends of the ``confidence`` interval (rliable's layout).
    """
    point = statistic(np.asarray(scores, dtype=np.float64))
    return point, _percentiles(bootstrap_replicates(scores, statistic, reps, rng), confidence)


def ratio_ci(
    numerator: np.ndarray,
    denominator: np.ndarray,
    statistic: Statistic,
    reps: int,
    rng: np.random.Generator,
    confidence: float = 0.95,
) -> tuple[np.ndarray, np.ndarray]:
    """Ratio ``statistic(numerator) / statistic(denominator)`` with a paired bootstrap CI.

    The two methods played the same episodes, so each replicate draws one set of
    episodes for both; their seeds (independent trainings) are drawn separately.

    Parameters
    ----------
    numerator : array, shape (S_a, n_episodes, ...)
    denominator : array, shape (S_b, n_episodes, ...)

    Returns
    -------
    point : array, shape (...)
        Dimensionless; NaN where the denominator is 0.
    ci : array, shape (2, ...)
    """
    a = np.asarray(numerator, dtype=np.float64)
    b = np.asarray(denominator, dtype=np.float64)
    if a.shape[1:] != b.shape[1:]:
        raise ValueError(f"paired scores need equal episodes: {a.shape} vs {b.shape}")
    seeds_a, units = _draws(a.shape[0], a.shape[1], reps, rng)
    seeds_b = rng.integers(0, b.shape[0], size=(reps, b.shape[0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        point = statistic(a) / statistic(b)
        ratios = _apply(a, seeds_a, units, statistic) / _apply(b, seeds_b, units, statistic)
        ci = _percentiles(ratios, confidence)
    return point, ci


def choose_estimator(n_seeds: Mapping[str, int], iqm_min_seeds: int = 3) -> str:
    """``"iqm"`` if every learned method has at least ``iqm_min_seeds`` seeds, else ``"mean"``.

    One estimator for a whole table or figure, so that rows compare like with like.

    Parameters
    ----------
    n_seeds : mapping
        Training seeds of each *learned* method (classical controllers have none).
    """
    counts = list(n_seeds.values())
    return "iqm" if counts and min(counts) >= iqm_min_seeds else "mean"


@dataclass
class Estimate:
    """An interval estimate of one method.

    Attributes
    ----------
    point, low, high : array, shape (...)
        Estimate and the ends of its CI, in the units of the scores.
    estimator : {"mean", "iqm"}
    ci_method : {"t", "bootstrap"}
        Student-t over episodes (one seed, mean) or the bootstrap of this module.
    n_seeds, n_units : int
        Seeds, and the resampled units (episodes, or wind fields with ``clusters``).
    """

    point: np.ndarray
    low: np.ndarray
    high: np.ndarray
    estimator: str
    ci_method: str
    n_seeds: int
    n_units: int


def interval_estimates(
    score_dict: Mapping[str, np.ndarray],
    estimator: str,
    reps: int,
    seed: int,
    confidence: float = 0.95,
    clusters: np.ndarray | None = None,
) -> dict[str, Estimate]:
    """Interval estimates for each method of ``score_dict``.

    A mean from one seed gets the Student-t interval over the units (fields with
    ``clusters``, else episodes; exact for normal unit scores); anything else (several
    seeds, or the IQM) the bootstrap above.

    Parameters
    ----------
    score_dict : mapping of str to array (n_seeds, n_episodes, ...)
    estimator : {"mean", "iqm"}
    reps : int
        Bootstrap replicates.
    seed : int
        Each method gets a fresh ``numpy.random.default_rng(seed)``, so its interval does
        not depend on which other methods are estimated, or in which order.
    confidence : float
    clusters : array, shape (n_episodes,), optional
        Cluster (wind field) of each episode: episodes are first averaged per cluster
        and clusters are the resampled unit (a cluster-robust interval).

    Returns
    -------
    dict of str to Estimate
    """
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator {estimator!r}: choose one of {', '.join(ESTIMATORS)}")
    statistic = ESTIMATORS[estimator]
    out = {}
    if clusters is not None and len(np.unique(clusters)) < 2:
        raise ValueError(
            "a CI over wind fields needs >= 2 fields, the episodes ran in "
            f"{len(np.unique(clusters))}: evaluate on more fields or set evaluation.ci_unit"
        )
    for name, scores in score_dict.items():
        scores = np.asarray(scores, dtype=np.float64)
        if clusters is not None:
            scores = cluster_means(scores, clusters)
        if estimator == "mean" and scores.shape[0] == 1:
            point, low, high = t_interval(scores, confidence)
            method = "t"
        else:
            rng = np.random.default_rng(seed)
            point, (low, high) = bootstrap_ci(scores, statistic, reps, rng, confidence)
            method = "bootstrap"
        out[name] = Estimate(point, low, high, estimator, method, *scores.shape[:2])
    return out


def n_seeds_of(score_dict: Mapping[str, np.ndarray], learned: Iterable[str]) -> dict[str, int]:
    """Seeds of the learned methods in ``score_dict`` (input of :func:`choose_estimator`)."""
    learned = set(learned)
    return {name: np.shape(s)[0] for name, s in score_dict.items() if name in learned}


def crossed_ratio_interval(
    numerator: np.ndarray, denominator: np.ndarray, confidence: float = 0.95
) -> tuple[float, float, float, float]:
    """Ratio of means with a crossed seed x field random-effects interval.

    The bootstrap above redraws the seeds as whole checkpoints, and with 3 seeds its
    percentiles understate the seed-to-seed spread (a 3-point resample has a variance
    (S - 1) / S too small and few distinct values). This interval models the score of seed
    s in field f as mu + a_s + b_f + e_sf with independent seed and field effects and
    takes the variance of the grand mean from the two-way ANOVA mean squares,
    ``(MS_seed + MS_field - MS_resid) / (S F)``, with Satterthwaite's degrees of freedom.
    The ratio is linearised about its point value, ``d_sf = x_sf - R y_f``, where the
    denominator ``y`` is one deterministic method (a classical controller) in every field.

    Parameters
    ----------
    numerator : array, shape (S, F)
        Field means of one learned method, one row per training seed, m.
    denominator : array, shape (F,) or (1, F)
        Field means of the reference method, m.
    confidence : float

    Returns
    -------
    ratio, low, high : float
        Dimensionless.
    dof : float
        Satterthwaite degrees of freedom of the interval.
    """
    from scipy import stats

    x = np.asarray(numerator, dtype=np.float64)
    y = np.asarray(denominator, dtype=np.float64).reshape(-1)
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 2 or x.shape[1] != y.size:
        raise ValueError(
            f"need (S >= 2, F >= 2) numerator and (F,) denominator: {x.shape}, {y.shape}"
        )
    n_seeds, n_fields = x.shape
    ratio = x.mean() / y.mean()
    d = x - ratio * y[None, :]
    grand, seed_means, field_means = d.mean(), d.mean(axis=1), d.mean(axis=0)
    ms_seed = n_fields * ((seed_means - grand) ** 2).sum() / (n_seeds - 1)
    ms_field = n_seeds * ((field_means - grand) ** 2).sum() / (n_fields - 1)
    resid = d - seed_means[:, None] - field_means[None, :] + grand
    df_resid = (n_seeds - 1) * (n_fields - 1)
    ms_resid = (resid**2).sum() / df_resid
    combined = max(ms_seed + ms_field - ms_resid, ms_resid)  # a variance is never negative
    dof = combined**2 / (
        ms_seed**2 / (n_seeds - 1) + ms_field**2 / (n_fields - 1) + ms_resid**2 / df_resid
    )
    half = stats.t.ppf((1 + confidence) / 2, dof) * np.sqrt(combined / (n_seeds * n_fields))
    return float(ratio), float(ratio - half / y.mean()), float(ratio + half / y.mean()), float(dof)
