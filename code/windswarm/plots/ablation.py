"""``figures/ablation.pdf``: Experiment 3 (the paper's Fig. 8). (a) Position error over time
of the paper's ablation methods with the disturbance observer and the oracle beside them,
95 % CI bands, log scale (the classical controllers sit orders of magnitude lower);
(b) the episode-mean error of every evaluated method with its 95 % CI, the learned
variants beyond the paper included."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from windswarm.cli import command_help
from windswarm.evaluation.results import load_results, summarize
from windswarm.evaluation.table import BLOCKS, ordered_rows
from windswarm.plots import _methods, _style

CURVES = (*BLOCKS[0][2], "observer", "oracle")  # the paper's rows, then the classical pair


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-ablation"))
    parser.add_argument("--results", nargs="+", required=True, help="evaluation .nc files")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    results = load_results(args.results, ["position_error"])
    rows = ordered_rows(list(results))
    names = [name for _, name in rows]
    curves, time = summarize(results, "position_error", names)  # one estimator for all
    whole, _ = summarize(results, "position_error", names, episode_mean=True)
    shown = time > 0  # every robot starts on its target: no error to draw at t = 0
    # log scales (the classical controllers sit orders lower), unless an error is exactly 0
    scale = "log" if min(e.point[shown].min() for e in curves.values()) > 0 else "symlog"

    fig, (ax, bars) = _style.figure(aspect=1.5, nrows=2, height_ratios=(1.25, 1))
    fig.subplots_adjust(hspace=0.45)
    for name in (n for n in CURVES if n in results):
        color, label = _methods.color(name), _methods.label(name)
        _methods.band(ax, time, curves[name], color, label, mask=shown)
    ax.set(yscale=scale, xlabel="time (s)", ylabel="position error (m)", xlim=(0, time[-1]))
    ax.legend(loc="lower center", ncol=2, fontsize=6, bbox_to_anchor=(0.5, 1.0), frameon=False)

    y = np.arange(len(names))[::-1]
    for i in range(1, len(rows)):  # a dashed line between the table's blocks
        if rows[i][0] != rows[i - 1][0]:
            bars.axhline(y[i] + 0.5, color="0.6", lw=0.6, ls="--")
    for yi, name in zip(y, names, strict=True):
        e = whole[name]
        err = np.array([[e.point - e.low], [e.high - e.point]])
        bars.errorbar(e.point, yi, xerr=err, fmt="o", ms=3, capsize=2, color=_methods.color(name))
    bars.set_yticks(y, [_methods.label(n) for n in names], fontsize=6)
    bars.set(xscale=scale, xlabel="episode-mean position error (m)", ylim=(-0.6, len(names) - 0.4))
    bars.set_title(_methods.statistic_note(whole, results), loc="right", fontsize=6)
    _methods.panel_tag(ax, "(a)")
    _methods.panel_tag(bars, "(b)")
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
