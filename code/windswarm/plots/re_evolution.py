"""``figures/re_evolution.pdf``: Re(t) across the fields, as the paper's Re figure; with
several ``--data-dir`` (``figures/re_evolution_releases.pdf``: release 2 and the authors'
strength) one band per release, and the test fields' mean Re at 0, 30 and 60 s against the
paper's printed."""

from __future__ import annotations

import argparse

import numpy as np

from windswarm.cli import command_help
from windswarm.plots import _style
from windswarm.wind.dataset import field_path, open_field, read_index

# the paper's Table I: mean Re at 0, 10, ..., 60 s
PAPER_RE = [3.9e6, 4.3e6, 4.4e6, 5.6e6, 5.2e6, 5.3e6, 6.6e6]


COLORS = ("tab:blue", "tab:red", "tab:green")


def read_re(data_dir: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Re(t) of every field of ``data_dir`` (field, time), the times (s) and the splits."""
    curves, splits = [], []
    for row in read_index(data_dir):
        with open_field(field_path(int(row["id"]), data_dir)) as ds:
            time = ds["time_s"].values if "time_s" in ds else ds["time"].values
            curves.append(ds["reynolds_number"].values)
        splits.append(row["split"])
    return np.stack(curves), np.asarray(time, dtype=float), splits


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-re-evolution"))
    parser.add_argument("--data-dir", required=True, nargs="+", help="one folder per release")
    parser.add_argument("--label", nargs="+", help="one per --data-dir (default: the folder)")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    labels = args.label or args.data_dir
    if len(labels) != len(args.data_dir):
        parser.error(f"--label: {len(labels)} labels for {len(args.data_dir)} --data-dir")

    fig, ax = _style.figure()
    paper_t = np.arange(0, 61, 10)
    for folder, label, color in zip(args.data_dir, labels, COLORS, strict=False):
        re, time, splits = read_re(folder)
        lo, hi = np.percentile(re, [5, 95], axis=0)
        ax.fill_between(time, lo, hi, color=color, alpha=0.25, lw=0)
        name = f"{label}: mean of {len(re)} fields (band 5-95 %)"
        ax.plot(time, re.mean(axis=0), color=color, label=name if len(labels) > 1 else None)
        test = re[np.array(splits) == "test"].mean(axis=0)
        at = [int(np.argmin(np.abs(time - t))) for t in (0, 30, 60) if t <= time[-1]]
        printed = ", ".join(f"{test[i]:.3g}" for i in at)
        print(f"{folder}: test-field mean Re at 0, 30, 60 s: {printed} (paper 3.9e6, 5.6e6, 6.6e6)")
    if len(labels) == 1:
        ax.plot([], [], color=COLORS[0], label=f"mean of {len(re)} fields")
        ax.fill_between([], [], [], color=COLORS[0], alpha=0.25, lw=0, label="5-95 % of fields")
    shown = paper_t <= time[-1]
    ax.plot(paper_t[shown], np.array(PAPER_RE)[shown], "k^", ms=3, label="paper, Table I")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"Reynolds number $\rho\,\overline{|w|}\,L/\mu$")
    ax.set_xlim(time[0], time[-1])
    ax.legend(loc="lower right", fontsize=6 if len(labels) > 1 else None)
    _style.save(fig, args.out)
    print(f"{args.out}: Re from {re.mean(axis=0)[0]:.3g} to {re.mean(axis=0)[-1]:.3g} (mean)")
    return 0
