"""``figures/noise_sweep.pdf``: the classical baselines' error against the sensor noise.

One line per method of ``baselines_table.csv`` (:mod:`windswarm.evaluation.baselines`):
the headline error (robot-mean position error averaged over 10, ..., 60 s, mean over the
test fields) with its 95 % interval over the fields, at the paper's, the mid and the
as-run noise, log scale; the oracle (true drag) is the dashed floor.
"""

from __future__ import annotations

import argparse
import csv
import sys

import numpy as np

from windswarm.plots import _methods, _style

LEVELS = ("paper", "mid", "as_run")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", required=True, help="baselines_table.csv")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)
    with open(args.table, newline="") as f:
        table = list(csv.DictReader(f))
    levels = [lv for lv in LEVELS if any(r["noise"] == lv for r in table)]
    stds = {r["noise"]: r["noise_std"] for r in table}
    rows = list(dict.fromkeys(r["row"] for r in table))

    fig, ax = _style.figure(aspect=0.8)
    x = np.arange(len(levels))
    for i, name in enumerate(rows):
        cells = {r["noise"]: r for r in table if r["row"] == name}
        lv = [v for v in levels if v in cells]
        xs = np.array([levels.index(v) for v in lv]) + 0.03 * (i - len(rows) / 2)
        y = np.array([float(cells[v]["error_m"]) for v in lv])
        lo = y - np.array([float(cells[v]["error_low"]) for v in lv])
        hi = np.array([float(cells[v]["error_high"]) for v in lv]) - y
        floor = name == "oracle"
        ax.errorbar(
            xs, y, yerr=[np.maximum(lo, 0), hi], marker="o", ms=2.5, capsize=1.5,
            ls="--" if floor else "-", color=_methods.color(name),
            label=cells[lv[0]]["label"] + (" (floor)" if floor else ""), zorder=3 if floor else 2,
        )  # fmt: skip
    ax.set_xticks(x, [f"{v.replace('_', '-')}\n{stds[v]}" for v in levels])
    ax.set(yscale="log", xlabel="sensor noise (m, m/s, Pa)", ylabel="position error, 10-60 s (m)")
    ax.set_xlim(-0.3, len(levels) - 0.7)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6, frameon=False)
    ax.set_title("mean over 10 test fields, 95 % t interval over the fields", fontsize=6)
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
