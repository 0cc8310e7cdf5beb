"""``figures/ablation.pdf``: Experiment 3 (the paper's Fig. 8). (a) Position error over time
of the paper's ablation methods with the disturbance observer and the oracle beside them,
and, when evaluated, the extrapolating observer and the cooperative drag predictor, 95 % CI
bands, log scale (the classical controllers sit orders of magnitude lower); (b) the
episode-mean error of every evaluated method with its 95 % CI, in the blocks of the
ablation table (:data:`windswarm.evaluation.table.BLOCKS`), each row labelled as in the
table: the tuned estimators and the drag predictors name their constants."""

from __future__ import annotations

import argparse
import sys
import textwrap

import numpy as np

from windswarm.agents.drag_predictor import LABELS as PREDICTOR_LABELS
from windswarm.cli import command_help
from windswarm.evaluation.results import load_results, summarize
from windswarm.evaluation.table import BLOCKS, PREDICTORS, ordered_rows, row_label
from windswarm.plots import _methods, _style

# the paper's rows, the classical pair, then the best classical estimator and the learned
# predictor beyond the paper (the gap issue 24 measures)
CURVES = (*BLOCKS[0][2], "observer", "oracle", "extrapolating", PREDICTORS[0])
# the drag predictors have no colour in _methods.COLORS yet
COLORS = {PREDICTORS[0]: "magenta", PREDICTORS[1]: "violet"}
LABEL_WIDTH = 44  # characters per line of a row label in (b)
# the paper's figure, 1.5 column widths high: (a) 2.92 in, (b) 13 rows of 0.18 in
PAPER_ROWS = 13
CURVES_IN = 1.25 / 2.25 * 1.5 * _style.COLUMN_WIDTH
ROW_IN = 1.0 / 2.25 * 1.5 * _style.COLUMN_WIDTH / PAPER_ROWS


def _color(name: str) -> str:
    return COLORS.get(name) or _methods.color(name)


def _short_label(name: str) -> str:
    """The legend label of (a): the method's name without its constants."""
    return PREDICTOR_LABELS.get(name) or _methods.label(name)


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
    labels = {n: textwrap.fill(row_label(n, results), LABEL_WIDTH) for n in names}

    # (b) grows with its rows, and more where a label takes two lines; (a) keeps its height
    wrapped = any("\n" in text for text in labels.values())
    bars_in = max(PAPER_ROWS, len(names)) * ROW_IN * (1.5 if wrapped else 1.0)
    height = CURVES_IN + bars_in
    fig, (ax, bars) = _style.figure(
        aspect=height / _style.COLUMN_WIDTH,
        nrows=2,
        height_ratios=(1.25, 1.25 * bars_in / CURVES_IN),
    )
    fig.subplots_adjust(hspace=0.45 * (1.5 * _style.COLUMN_WIDTH) / height)  # the same gap
    for name in (n for n in CURVES if n in results):
        _methods.band(ax, time, curves[name], _color(name), _short_label(name), mask=shown)
    ax.set(yscale=scale, xlabel="time (s)", ylabel="position error (m)", xlim=(0, time[-1]))
    ax.legend(loc="lower center", ncol=2, fontsize=6, bbox_to_anchor=(0.5, 1.0), frameon=False)

    y = np.arange(len(names))[::-1]
    for i in range(1, len(rows)):  # a dashed line between the table's blocks
        if rows[i][0] != rows[i - 1][0]:
            bars.axhline(y[i] + 0.5, color="0.6", lw=0.6, ls="--")
    for yi, name in zip(y, names, strict=True):
        e = whole[name]
        err = np.array([[e.point - e.low], [e.high - e.point]])
        bars.errorbar(e.point, yi, xerr=err, fmt="o", ms=3, capsize=2, color=_color(name))
    bars.set_yticks(y, [labels[n] for n in names], fontsize=6 if len(names) <= PAPER_ROWS else 5)
    bars.set(xscale=scale, xlabel="episode-mean position error (m)", ylim=(-0.6, len(names) - 0.4))
    bars.set_title(_methods.statistic_note(whole, results), loc="right", fontsize=6)
    _methods.panel_tag(ax, "(a)")
    _methods.panel_tag(bars, "(b)")
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
