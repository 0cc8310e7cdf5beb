"""``figures/position_velocity_error.pdf``: Experiment 1, position and velocity error over
time of the full model against tracking only, with 95 % CI bands (the paper's Fig. 4)."""

from __future__ import annotations

import argparse
import sys

from windswarm.cli import command_help
from windswarm.evaluation.results import load_results, summarize
from windswarm.plots import _methods, _style

PANELS = (("position_error", "position error (m)"), ("velocity_error", "velocity error (m/s)"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-position-velocity-error"))
    parser.add_argument("--results", nargs="+", required=True, help="evaluation .nc files")
    parser.add_argument("--methods", nargs="+", default=["full", "tracking"])
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    results = load_results(args.results, [var for var, _ in PANELS])
    fig, axes = _style.figure(aspect=1.05, nrows=2, sharex=True)
    for ax, (var, ylabel), tag in zip(axes, PANELS, "ab", strict=True):
        estimates, time = summarize(results, var, args.methods)
        for name, est in estimates.items():
            _methods.band(ax, time, est, _methods.color(name), _methods.label(name))
        ax.set_ylabel(ylabel)
        ax.set_ylim(bottom=0)
        _methods.panel_tag(ax, f"({tag})")
    axes[0].set_title(_methods.statistic_note(estimates, results), loc="right", fontsize=6)
    axes[0].legend(loc="best")
    axes[1].set_xlabel("time (s)")
    axes[1].set_xlim(time[0], time[-1])
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
