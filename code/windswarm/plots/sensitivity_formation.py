"""``figures/sensitivity_formation.pdf``: Experiment 2, heat map of the episode-mean position
error of the full model trained with n_train robots and tested with n_test robots,
n in {9, 16, ..., 100}, k = 12 (the paper's Fig. 7). Each file is one (train, test) cell
under its own ``--name``; the training n is read from the checkpoint's sidecar record."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from windswarm.cli import command_help
from windswarm.evaluation.results import load_results, summarize
from windswarm.plots import _methods, _style


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(**command_help("plot-sensitivity-formation"))
    parser.add_argument("--results", nargs="+", required=True, help="evaluation .nc files")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    args = parser.parse_args(argv)

    results = load_results(args.results, ["position_error"])
    estimates, _ = summarize(results, "position_error", episode_mean=True)
    train = sorted({int(ds.attrs["train_n"]) for ds in results.values()})
    test = sorted({int(ds.attrs["n"]) for ds in results.values()})
    grid = np.full((len(train), len(test)), np.nan)
    for name, ds in results.items():
        cell = train.index(int(ds.attrs["train_n"])), test.index(int(ds.attrs["n"]))
        if np.isfinite(grid[cell]):
            raise ValueError(
                f"{name}: a second result for train n {train[cell[0]]}, test n "
                f"{test[cell[1]]} (give the seeds of one cell the same --name)"
            )
        grid[cell] = float(estimates[name].point)

    fig, ax = _style.figure(aspect=0.85)
    image = ax.imshow(grid, origin="lower", cmap="viridis_r", aspect="auto")
    for (i, j), value in np.ndenumerate(grid):
        if np.isfinite(value):
            dark = value > np.nanmean(grid)
            ax.text(
                j,
                i,
                f"{value:.2f}",
                ha="center",
                va="center",
                fontsize=5.5,
                color="white" if dark else "black",
            )
    ax.set_xticks(range(len(test)), [str(n) for n in test])
    ax.set_yticks(range(len(train)), [str(n) for n in train])
    ax.set(xlabel="robots at test, $n^{test}$", ylabel="robots in training, $n^{train}$")
    ax.grid(False)
    ax.set_title(_methods.statistic_note(estimates, results, ci=False), loc="right", fontsize=6)
    fig.colorbar(image, ax=ax, label="mean position error (m)", pad=0.02)
    _style.save(fig, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
