"""``figures/conditions.pdf``: the conditions study (docs/studies.md), one column per wind
strength side by side (release 2, the authors' strength). Top, each learned model's ratio to
tracking only under each condition, with 95 % intervals over the test fields and the paper's
ratios marked; bottom, every method's error (log scale), the section-1 baselines included
where they ran. Reads ``figures/conditions_table.csv`` (``windswarm conditions-table``)."""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from windswarm.cli import command_help
from windswarm.plots import _methods, _style
from windswarm.studies.conditions import BASELINES, LEARNED, METHODS, paper_ratio


def _points(ax, sub: pd.DataFrame, y: np.ndarray, column: str, offset: float, **style) -> None:
    """One method's estimates of ``column`` (error or ratio) with their 95 % intervals."""
    bounds = sub[[f"{column}_low", f"{column}_high"]].to_numpy().T - sub[column].to_numpy()
    ax.errorbar(sub[column], y + offset, xerr=np.abs(bounds), fmt="o", ms=3, capsize=1.5,
                **style)  # fmt: skip


def _panel(top, bottom, rows: pd.DataFrame, window: str) -> None:
    """The ratios (``top``) and errors (``bottom``) of one wind strength's conditions."""
    conditions = list(dict.fromkeys(rows["condition"]))
    labels = [rows.loc[rows["condition"] == c, "label"].iloc[0] for c in conditions]
    y = np.arange(len(conditions))[::-1]  # the first condition (ours) on top
    methods = [m for m in [*METHODS, *BASELINES] if m in set(rows["method"])]
    offsets = np.linspace(-0.3, 0.3, len(methods))
    for j, method in enumerate(methods):
        sub = rows[rows["method"] == method].set_index("condition").reindex(conditions)
        name = METHODS.get(method) or BASELINES[method]
        style = {"color": _methods.color(method), "label": name}
        _points(bottom, sub, y, "error", offsets[j], **style)
        if method in LEARNED:
            _points(top, sub, y, "ratio", offsets[j], **style)
            top.axvline(paper_ratio(method), color=style["color"], ls="--", lw=0.8)
    top.axvline(1.0, color=_methods.color("tracking"), lw=0.8)
    for ax in (top, bottom):
        ax.set(yticks=y, ylim=(-0.7, len(y) - 0.2))
        ax.set_yticklabels(labels)
    top.set(xlabel=f"ratio to tracking only ({window})")
    top.set_xlim(left=0)
    bottom.set(xlabel=f"position error (m, {window})", xscale="log")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-conditions"))
    parser.add_argument("--table", required=True, help="figures/conditions_table.csv")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    rows = pd.read_csv(args.table)
    instants = str(rows["instants"].dropna().iloc[0]).split()
    window = f"{instants[0]}-{instants[-1]} s"
    # a t interval over few fields can reach below 0: clip it for the log axis
    rows["error_low"] = rows["error_low"].clip(lower=0.5 * rows["error"].min())
    winds = list(dict.fromkeys(rows["winds"]))
    n = max(len(c) for c in (set(rows.loc[rows["winds"] == w, "condition"]) for w in winds))
    fig, axes = _style.figure(_style.TEXT_WIDTH, 0.14 + 0.06 * n, nrows=2, ncols=len(winds),
                              squeeze=False)  # fmt: skip
    for col, name in enumerate(winds):
        top, bottom = axes[0, col], axes[1, col]
        _panel(top, bottom, rows[rows["winds"] == name], window)
        top.set_title(name, fontsize=7)
        if col:  # each release has its own conditions: its labels go right, clear of col 0's
            for ax in (top, bottom):
                ax.yaxis.tick_right()
    axes[0, 0].legend(loc="best", fontsize=6)
    fields, seeds = int(rows["fields"].max()), int(rows["seeds"].max())
    note = f"95 % CI, unit: test field ({fields}); seeds: up to {seeds}"
    # every method's legend below the panels: inside, it hid the baselines' points
    handles, names = axes[1, -1].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncols=4,
               fontsize=5, title=note, title_fontsize=5)  # fmt: skip
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
