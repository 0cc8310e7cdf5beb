"""``figures/sensitivity_k.pdf``: Experiment 2, position error over time of the full model
trained and tested with k neighbours, k in {2, 4, 8, 12, 16}, n = 25, with 95 % CI bands
(the paper's Fig. 6). Each result is grouped under its ``--name`` and read its k from the
file."""

from __future__ import annotations

import argparse
import sys

import matplotlib.pyplot as plt
import numpy as np

from windswarm.cli import command_help
from windswarm.evaluation.results import load_results, summarize
from windswarm.plots import _methods, _style


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-sensitivity-k"))
    parser.add_argument("--results", nargs="+", required=True, help="evaluation .nc files")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    results = load_results(args.results, ["position_error"])
    names = sorted(results, key=lambda name: results[name].attrs["k"])
    estimates, time = summarize(results, "position_error", names)
    colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(names)))

    fig, ax = _style.figure()
    for name, c in zip(names, colors, strict=True):
        attrs = results[name].attrs
        _methods.band(ax, time, estimates[name], c, f"k = {attrs['k']}")
    ax.set_title(_methods.statistic_note(estimates, results), loc="right", fontsize=6)
    ax.set(xlabel="time (s)", ylabel="position error (m)", xlim=(time[0], time[-1]))
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper left", ncol=len(names), columnspacing=0.8, handlelength=1.2)
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
