"""Method colours, labels and CI bands for the evaluation figures (:mod:`windswarm.plots._methods`).

Colours extend :data:`windswarm.plots._style.METHOD_COLORS` to every evaluated method;
labels are those of the ablation table (:data:`windswarm.evaluation.protocol.LABELS`).
"""

from __future__ import annotations

import numpy as np

from windswarm.evaluation.bootstrap import Estimate
from windswarm.evaluation.protocol import LABELS
from windswarm.plots._style import METHOD_COLORS

COLORS = {
    **METHOD_COLORS,
    "observer": METHOD_COLORS["dob"],
    "integral": "tab:olive",
    "residual_dob": "tab:cyan",
    "full_prevcomp": "tab:pink",
    "mlp_base_prevcomp": "goldenrod",
    # the classical estimators of windswarm.swarm.estimators (baselines table rows)
    "residual": "darkcyan",
    "decoded_tracking": "indigo",
    "decoded_tracking_reward": "mediumpurple",
    "decoded_tracking_position": "indigo",
    "extrapolating": "crimson",
    "lowpass_observer": "darkorange",
    "fused_observer": "royalblue",
}
ESTIMATOR_NAMES = {"mean": "mean", "iqm": "IQM"}


def color(name: str) -> str:
    """The colour of method ``name`` (grey for an unknown one)."""
    return COLORS.get(name, "0.5")


def label(name: str) -> str:
    """The table label of method ``name``."""
    return LABELS.get(name, name)


def band(ax, time: np.ndarray, est: Estimate, color: str, label: str, mask=None, **line) -> None:
    """A line at the estimate and a shaded band over its CI (at ``time[mask]`` if given)."""
    mask = slice(None) if mask is None else mask
    ax.fill_between(time[mask], est.low[mask], est.high[mask], color=color, alpha=0.2, lw=0)
    ax.plot(time[mask], est.point[mask], color=color, label=label, **line)


def panel_tag(ax, tag: str) -> None:
    """``(a)``, ``(b)``, ... just outside the top-left corner of ``ax``."""
    ax.text(-0.02, 1.02, tag, transform=ax.transAxes, ha="right", fontweight="bold")


def statistic_note(estimates: dict[str, Estimate], results: dict, ci: bool = True) -> str:
    """E.g. ``"mean, 95 % CI over 10 wind fields x 3 starts; 1-3 seeds"``, for a figure's corner.

    Says the estimator and the CI unit (the wind field, whose episodes are averaged first,
    or the episode). ``results`` is the dict of
    :func:`windswarm.evaluation.results.load_results`; the seeds counted are those of the
    learned methods (classical controllers have none).
    """
    first = next(iter(estimates.values()))
    data = next(iter(results.values()))
    stats = data.attrs["stats"]
    text = ESTIMATOR_NAMES[first.estimator]
    text += f", {100 * stats['confidence']:g} % CI over " if ci else " over "
    if stats["ci_unit"] == "field":
        per_field = data.sizes["episode"] // max(1, first.n_units)
        text += f"{first.n_units} wind fields x {per_field} starts"
    else:
        text += f"{first.n_units} episodes"
    seeds = sorted({e.n_seeds for n, e in estimates.items() if results[n].attrs["learned"]})
    if seeds:
        text += f"; {seeds[0]}" + (f"-{seeds[-1]}" if len(seeds) > 1 else "") + " seed(s)"
    return text
