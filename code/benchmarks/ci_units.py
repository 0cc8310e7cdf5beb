"""Episode against wind field as the CI unit, measured on evaluation files (docs/statistics.md).

    python code/benchmarks/ci_units.py --results results/eval/full/seed0.nc \\
        [--group results/eval/full/seed*.nc] [--first 20]

For each file (one checkpoint or classical controller): the episode-mean position errors,
their correlation between the starts of one field (Pearson over the fields, each pair of
starts), and the 95 % half-width of the mean with the episode as the unit (Student t over
all episodes, as the pipeline did before) and with the field as the unit (Student t over
the field means). ``--group`` adds the seed x unit bootstrap of several seeds of one
method, both ways. ``--first E`` keeps episodes 0 .. E-1 only (``--first 20`` is the old
protocol's layout: 2 starts in each of 10 fields, which the first 20 episodes reproduce).
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
import xarray as xr

from windswarm.evaluation import bootstrap, metrics


def episode_errors(path: str, first: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Episode-mean position error (m) and field id of each episode of one file."""
    with xr.open_dataset(path) as ds:
        err = ds["position_error"].isel(method=0, seed=0).mean(("robot", "time")).values
        fields = ds["field_id"].values
    return (err[:first], fields[:first]) if first else (err, fields)


def within_field_correlation(err: np.ndarray, fields: np.ndarray) -> list[float]:
    """Pearson r over the fields between the j-th and k-th start, for every pair (j, k)."""
    ids = np.unique(fields)
    starts = np.array([err[fields == f] for f in ids])  # (F, S), episode order = start order
    return [
        float(np.corrcoef(starts[:, j], starts[:, k])[0, 1])
        for j, k in itertools.combinations(range(starts.shape[1]), 2)
    ]


def half(low, high) -> float:
    return float(high - low) / 2


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", nargs="*", default=[], help="one file per row")
    p.add_argument("--group", nargs="*", default=[], help="seeds of one method, bootstrapped")
    p.add_argument("--first", type=int, help="keep the first E episodes")
    p.add_argument("--reps", type=int, default=10000)
    args = p.parse_args()
    print("| file | episodes | fields | mean (m) | r within field | half-width: episode | field |")
    print("|---|---|---|---|---|---|---|")
    for path in args.results:
        err, fields = episode_errors(path, args.first)
        x = err[None, :]
        _, lo_e, hi_e = metrics.t_interval(x)
        _, lo_f, hi_f = metrics.t_interval(metrics.cluster_means(x, fields))
        r = within_field_correlation(err, fields)
        print(
            f"| {path} | {err.size} | {np.unique(fields).size} | {err.mean():.4f} | "
            f"{min(r):.2f}-{max(r):.2f} | {half(lo_e, hi_e):.4f} | {half(lo_f, hi_f):.4f} |"
        )
    if args.group:
        loaded = [episode_errors(path, args.first) for path in args.group]
        x = np.array([e for e, _ in loaded])  # (S, E)
        fields = loaded[0][1]
        est = {}
        for unit, clusters in (("episode", None), ("field", fields)):
            est[unit] = bootstrap.interval_estimates(
                {"m": x}, "mean", args.reps, 0, clusters=clusters
            )["m"]
        print(
            f"\n{len(args.group)} seeds, seed x unit bootstrap ({args.reps} replicates), mean "
            f"{float(est['field'].point):.4f} m: half-width by episode "
            f"{half(est['episode'].low, est['episode'].high):.4f} m, by field "
            f"{half(est['field'].low, est['field'].high):.4f} m"
        )


if __name__ == "__main__":
    main()
