"""``figures/re_evolution.pdf``: Re(t) across the fields, as the paper's Re figure."""

from __future__ import annotations

import argparse

import numpy as np

from windswarm.cli import command_help
from windswarm.plots import _style
from windswarm.wind.dataset import field_path, open_field, read_index

# the paper's Table I: mean Re at 0, 10, ..., 60 s
PAPER_RE = [3.9e6, 4.3e6, 4.4e6, 5.6e6, 5.2e6, 5.3e6, 6.6e6]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-re-evolution"))
    parser.add_argument("--data-dir", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)

    curves, splits = [], []
    for row in read_index(args.data_dir):
        with open_field(field_path(int(row["id"]), args.data_dir)) as ds:
            time = ds["time"].values
            curves.append(ds["reynolds_number"].values)
        splits.append(row["split"])
    re = np.stack(curves)  # (field, time)

    fig, ax = _style.figure()
    lo, hi = np.percentile(re, [5, 95], axis=0)
    ax.fill_between(time, lo, hi, color="tab:blue", alpha=0.25, lw=0, label="5-95 % of fields")
    ax.plot(time, re.mean(axis=0), color="tab:blue", label=f"mean of {len(re)} fields")
    paper_t = np.arange(0, 61, 10)
    shown = paper_t <= time[-1]
    ax.plot(paper_t[shown], np.array(PAPER_RE)[shown], "k^", ms=3, label="paper, Table I")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"Reynolds number $\rho\,\overline{|w|}\,L/\mu$")
    ax.set_xlim(time[0], time[-1])
    ax.legend(loc="lower right")
    _style.save(fig, args.out)
    print(f"{args.out}: Re from {re.mean(axis=0)[0]:.3g} to {re.mean(axis=0)[-1]:.3g} (mean)")
    return 0
