"""``figures/training_curves.pdf``: return, held-out error, critic loss and temperature.

``windswarm plot-training-curves --curves checkpoints/*/seed*.curves.csv --out
figures/training_curves.pdf``; each CSV is one run written by :mod:`windswarm.training.sac`
(``checkpoints/<model>/seed<s>.curves.csv``, or ``{model}__seed{seed}.csv``). One colour
per model, one line per seed. The held-out error panel names the wind split it was
measured on (``train.eval_split`` in each run's sidecar ``seed<s>.json``: ``val``, the
validation fields, by default; runs without a sidecar count as unknown).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from windswarm.cli import command_help
from windswarm.plots import _methods, _style

PANELS = (
    ("charts/episode_return", "training return per robot"),
    ("charts/eval_position_error", "held-out position error (m)"),
    ("losses/qf_loss", "critic loss"),
    ("losses/alpha", r"temperature $\alpha$"),
)


def read_curve(path: str | Path) -> dict[str, list[tuple[int, float]]]:
    """Column -> [(global_step, value)] of one CSV, blank cells skipped."""
    series: dict[str, list[tuple[int, float]]] = {key: [] for key, _ in PANELS}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for key in series:
                if row.get(key):
                    series[key].append((int(row["global_step"]), float(row[key])))
    return series


def eval_split(path: Path) -> str:
    """``train.eval_split`` of the run whose curves are ``path`` (from its sidecar)."""
    sidecar = path.with_name(path.name.replace(".curves.csv", ".json"))
    if path.name.endswith(".curves.csv") and sidecar.is_file():
        return str(json.loads(sidecar.read_text()).get("train", {}).get("eval_split", "test"))
    return "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-training-curves"))
    parser.add_argument("--curves", nargs="+", required=True, help="{model}__seed{seed}.csv")
    parser.add_argument("--out", required=True, help="figures/training_curves.pdf")
    args = parser.parse_args(argv)

    fig, axes = _style.figure(_style.TEXT_WIDTH, 0.5, nrows=2, ncols=2, sharex=True)
    fig.subplots_adjust(wspace=0.3)
    labelled: set[str] = set()
    splits: set[str] = set()
    for path in sorted(args.curves):
        path = Path(path)
        splits.add(eval_split(path))
        # checkpoints/<model>/seed<s>.curves.csv (workflow) or <model>__seed<s>.csv
        model = (
            path.parent.name if path.name.endswith(".curves.csv") else path.stem.split("__seed")[0]
        )
        color = _methods.color(model)
        label = None if model in labelled else _methods.label(model)
        labelled.add(model)
        for ax, (key, _) in zip(axes.flat, PANELS, strict=True):
            points = read_curve(path)[key]
            if points:
                steps, values = zip(*points, strict=True)
                ax.plot(
                    steps,
                    values,
                    color=color,
                    alpha=0.8,
                    label=label,
                    marker="o" if key == "charts/eval_position_error" else None,
                    ms=2,
                )
    names = {"val": "validation", "test": "test", "train": "train", "unknown": "unknown"}
    for ax, (key, title) in zip(axes.flat, PANELS, strict=True):
        if key == "charts/eval_position_error":
            title += f"\n{' + '.join(names.get(x, x) for x in sorted(splits))} fields"
        ax.set_ylabel(title)
        if key in ("losses/qf_loss", "losses/alpha"):
            ax.set_yscale("log")
    for ax in axes[-1]:
        ax.set_xlabel("transitions (team graphs)")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.0),
               ncols=max(1, math.ceil(len(labels) / 2)), frameon=False)  # fmt: skip
    _style.save(fig, args.out)
    print(f"{args.out}: {len(args.curves)} run(s) of {len(labelled)} model(s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
