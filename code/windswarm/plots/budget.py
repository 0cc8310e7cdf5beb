"""``figures/budget.pdf``: the budget study (docs/studies.md). Left, each learned model's
validation error against its SAC updates (log axis), tracking only and the observer as
lines, the paper's 5e6 updates marked; right, the ratio to tracking only with the paper's
ratios; with several training seeds, each seed's value as a hollow dot beside the
pooled interval. Reads ``figures/budget_table.csv`` (``windswarm budget-table``)."""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from windswarm.cli import command_help
from windswarm.plots import _methods, _style
from windswarm.studies.budget import PAPER_UPDATES
from windswarm.studies.conditions import LEARNED, METHODS, paper_ratio


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-budget"))
    parser.add_argument("--table", required=True, help="figures/budget_table.csv")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    rows = pd.read_csv(args.table)
    instants = str(rows["instants"].dropna().iloc[0]).split()
    window = f"{instants[0]}-{instants[-1]} s"
    fig, (left, right) = _style.figure(_style.TEXT_WIDTH, 0.36, ncols=2, sharex=True)
    for method in LEARNED:
        sub = rows[rows["method"] == method].sort_values("updates")
        if sub.empty:
            continue
        color, label = _methods.color(method), METHODS[method]
        for ax, col in ((left, "error"), (right, "ratio")):
            err = np.abs(sub[[f"{col}_low", f"{col}_high"]].to_numpy().T - sub[col].to_numpy())
            ax.errorbar(sub["updates"], sub[col], yerr=err, fmt="o-", ms=3, capsize=1.5,
                        color=color, label=label)  # fmt: skip
            if int(sub["seeds"].max()) > 1:  # each seed beside the pooled interval
                per_seed = [np.array(str(v).split(), float) for v in sub[f"seed_{col}s"]]
                # a little to the right (log axis), hollow: apart from the caps
                x = np.repeat(1.15 * sub["updates"].to_numpy(), [len(v) for v in per_seed])
                ax.plot(x, np.concatenate(per_seed), "o", ms=2.5, mew=0.6, mfc="none",
                        ls="none", color=color)  # fmt: skip
        right.axhline(paper_ratio(method), color=color, ls="--", lw=0.8)
    for method in ("tracking", "observer"):
        sub = rows[rows["method"] == method]
        if not sub.empty:
            left.axhline(float(sub["error"].iloc[0]), color=_methods.color(method), lw=0.8,
                         label=METHODS[method])  # fmt: skip
    right.axhline(1.0, color=_methods.color("tracking"), lw=0.8)
    for ax in (left, right):
        ax.axvline(PAPER_UPDATES, color="black", ls=":", lw=0.8)
        ax.set(xscale="log", xlabel="SAC updates")
    left.text(
        PAPER_UPDATES, left.get_ylim()[1], "paper's budget ", fontsize=6, va="top", ha="right"
    )
    left.set(ylabel=f"validation error (m, {window})", yscale="log")
    right.set(ylabel="ratio to tracking only")
    right.set_ylim(bottom=0)
    left.legend(loc="center left", fontsize=6)
    fields, seeds = int(rows["fields"].max()), int(rows["seeds"].max())
    seeds_note = f"{seeds} seeds pooled, dots: each" if seeds > 1 else "1 seed"
    right.set_title(f"95 % CI, unit: validation field ({fields}); {seeds_note}; "
                    "dashed: paper", loc="right", fontsize=6)  # fmt: skip
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
