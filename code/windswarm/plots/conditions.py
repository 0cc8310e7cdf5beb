"""``figures/conditions.pdf``: the conditions study (docs/studies.md). Left, each learned
model's ratio to tracking only under each condition, with 95 % intervals over the test
fields and the paper's ratios marked; right, every method's error (log scale). Reads
``figures/conditions_table.csv`` (``windswarm conditions-table``)."""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from windswarm.cli import command_help
from windswarm.plots import _methods, _style
from windswarm.studies.conditions import LEARNED, METHODS, paper_ratio


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-conditions"))
    parser.add_argument("--table", required=True, help="figures/conditions_table.csv")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    rows = pd.read_csv(args.table)
    instants = str(rows["instants"].dropna().iloc[0]).split()
    window = f"{instants[0]}-{instants[-1]} s"
    # a t interval over few fields can reach below 0: clip it for the log axis
    floor = 0.5 * rows["error"].min()
    rows["error_low"] = rows["error_low"].clip(lower=floor)
    conditions = list(dict.fromkeys(rows["condition"]))
    labels = [rows.loc[rows["condition"] == c, "label"].iloc[0] for c in conditions]
    y = np.arange(len(conditions))[::-1]  # the first condition (ours) on top
    fig, (left, right) = _style.figure(_style.TEXT_WIDTH, 0.42, ncols=2, sharey=True)
    offsets = np.linspace(-0.18, 0.18, len(METHODS))
    for j, method in enumerate(METHODS):
        sub = rows[rows["method"] == method].set_index("condition").loc[conditions]
        color = _methods.color(method)
        err = np.abs(sub[["error_low", "error_high"]].to_numpy().T - sub["error"].to_numpy())
        right.errorbar(sub["error"], y + offsets[j], xerr=err, fmt="o", ms=3, color=color,
                       capsize=1.5, label=METHODS[method])  # fmt: skip
        if method not in LEARNED:
            continue
        ratio = sub[["ratio_low", "ratio_high"]].to_numpy().T - sub["ratio"].to_numpy()
        left.errorbar(sub["ratio"], y + offsets[j], xerr=np.abs(ratio), fmt="o", ms=3,
                      color=color, capsize=1.5, label=METHODS[method])  # fmt: skip
        left.axvline(paper_ratio(method), color=color, ls="--", lw=0.8)
    left.axvline(1.0, color=_methods.color("tracking"), lw=0.8)
    left.text(paper_ratio("full"), y[0] + 0.45, "paper ", color=_methods.color("full"),
              fontsize=6, ha="right")  # fmt: skip
    left.set(xlabel=f"ratio to tracking only ({window})", yticks=y, ylim=(-0.7, len(y) - 0.2))
    left.set_yticklabels(labels)
    left.set_xlim(left=0)
    left.legend(loc="best")
    right.set(xlabel=f"position error (m, {window})", xscale="log")
    right.legend(loc="best", fontsize=6)
    fields, seeds = int(rows["fields"].max()), int(rows["seeds"].max())
    right.set_title(f"95 % CI, unit: test field ({fields}); seeds: {seeds}", loc="right",
                    fontsize=6)  # fmt: skip
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
