"""``figures/control_signal.pdf``: Experiment 1, magnitude of the control force: the total of
ours (solid blue), its trajectory-tracking component (dotted blue) and tracking only
(green), with 95 % CI bands (the paper's Fig. 5)."""

from __future__ import annotations

import argparse
import sys

from windswarm.cli import command_help
from windswarm.evaluation.results import load_results, summarize
from windswarm.plots import _methods, _style


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-control-signal"))
    parser.add_argument("--results", nargs="+", required=True, help="evaluation .nc files")
    parser.add_argument("--ours", default="full", help="the learned method (default full)")
    parser.add_argument("--baseline", default="tracking")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    results = load_results(args.results, ["control_magnitude", "tracking_magnitude"])
    names = [args.ours, args.baseline]
    total, time = summarize(results, "control_magnitude", names)
    tracking, _ = summarize(results, "tracking_magnitude", [args.ours])
    ours, base = _methods.color(args.ours), _methods.color(args.baseline)

    fig, ax = _style.figure()
    _methods.band(ax, time, total[args.ours], ours, f"{_methods.label(args.ours)}: total")
    _methods.band(ax, time, tracking[args.ours], ours, "its tracking component", ls=":", lw=1.3)
    _methods.band(ax, time, total[args.baseline], base, _methods.label(args.baseline))
    ax.set_title(_methods.statistic_note(total, results), loc="right", fontsize=6)
    ax.set(xlabel="time (s)", ylabel="control force magnitude (N)", xlim=(time[0], time[-1]))
    ax.set_ylim(bottom=0)
    ax.legend(loc="best")
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
