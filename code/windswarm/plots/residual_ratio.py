"""``figures/residual_ratio.pdf``: the residual controller against its fixed point.

``u[t+1] = -g eps_hat[t]`` leaves ``1 / (1 + g)`` of a slowly varying drag
(:class:`~windswarm.swarm.estimators.ResidualController`); the markers are the measured
ratio of its headline error to tracking only's on the validation fields
(``sweep.csv`` of :mod:`windswarm.evaluation.baselines`), one line per noise level.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys

import numpy as np

from windswarm.plots import _style

STYLES = {"paper": ("tab:blue", "o"), "mid": ("tab:orange", "s"), "as_run": ("tab:red", "^")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", required=True, help="sweep.csv of the validation tuning")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)
    with open(args.sweep, newline="") as f:
        runs = [r for r in csv.DictReader(f) if r["method"] == "residual"]
    if not runs:
        raise SystemExit(f"{args.sweep}: no residual runs")

    fig, ax = _style.figure(aspect=0.75)
    g = np.linspace(0, 1, 101)
    ax.plot(g, 1 / (1 + g), color="0.3", lw=0.8, label="fixed point 1 / (1 + g)")
    for level, (color, marker) in STYLES.items():
        mine = [r for r in runs if r["noise"] == level]
        if not mine:
            continue
        gains = np.array([json.loads(r["params"])["gain"] for r in mine])
        ratio = np.array([float(r["ratio"]) for r in mine])
        order = np.argsort(gains)
        label = f"measured, {level.replace('_', '-')} noise"
        open_ = dict(mfc="none", ms=5) if level == "paper" else dict(ms=3)  # under the mid line
        ax.plot(
            gains[order], ratio[order], marker=marker, color=color, lw=0.6, label=label, **open_
        )
    ax.set(xlabel="gain g", ylabel="error ratio to tracking only", xlim=(0, 1), ylim=(0, None))
    ax.set_title("validation fields, 10-60 s position error", fontsize=6)
    ax.legend(fontsize=6, frameon=False)
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
