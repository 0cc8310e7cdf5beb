"""The learned methods' ratios to tracking only with the crossed seed x field interval.

    python code/benchmarks/crossed_intervals.py [--results runs/default/results] \\
        [--out runs/default/results/crossed_intervals.md]

Reads the committed compact per-episode results (``windswarm export-results``), scores
each episode by the headline statistic (the robot-mean position error averaged over the
instants 10, ..., 60 s), averages the episodes of each field, and prints, for every method
with several training seeds, its ratio to tracking only with the seed x field bootstrap of
the tables and with :func:`windswarm.evaluation.bootstrap.crossed_ratio_interval`
(docs/statistics.md explains why they differ).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from windswarm.evaluation import bootstrap, metrics
from windswarm.integrity import atomic_write_text

INSTANTS = (10, 20, 30, 40, 50, 60)  # s


def field_scores(results: Path) -> dict[str, np.ndarray]:
    """Headline score of each method, (seeds, fields) in field-id order, m."""
    df = pd.read_csv(results / "position_error.csv")
    df["score"] = df[[f"position_error_{t}s" for t in INSTANTS]].mean(axis=1)
    means = df.groupby(["name", "seed", "field_id"])["score"].mean()
    return {
        name: g.unstack("field_id").sort_index(axis=1).values for name, g in means.groupby("name")
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--results", type=Path, default=Path("runs/default/results"))
    parser.add_argument(
        "--out", type=Path, default=Path("runs/default/results/crossed_intervals.md")
    )
    parser.add_argument("--reps", type=int, default=10000)
    args = parser.parse_args(argv)
    scores = field_scores(args.results)
    tracking = scores["tracking"]
    lines = [
        "# Ratios to tracking only: seed x field bootstrap against the crossed model",
        "",
        f"Written by `python code/benchmarks/crossed_intervals.py` from `{args.results}`; "
        "headline statistic, field means, 95 % intervals. 'bootstrap': the tables' seed x "
        f"field bootstrap ({args.reps} replicates, seed 0); 'crossed': "
        "`bootstrap.crossed_ratio_interval` (two-way random effects, Satterthwaite df).",
        "",
        "| method | seeds | per-seed ratios | ratio | bootstrap | crossed | crossed df |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, x in sorted(scores.items()):
        if x.shape[0] < 2:
            continue
        point, boot = bootstrap.ratio_ci(
            x, tracking, metrics.aggregate_mean, args.reps, np.random.default_rng(0)
        )
        ratio, low, high, dof = bootstrap.crossed_ratio_interval(x, tracking)
        per_seed = ", ".join(f"{r:.3f}" for r in x.mean(axis=1) / tracking.mean())
        lines.append(
            f"| {name} | {x.shape[0]} | {per_seed} | {ratio:.3f} | [{boot[0]:.3f}, {boot[1]:.3f}] "
            f"| [{low:.3f}, {high:.3f}] | {dof:.1f} |"
        )
    text = "\n".join(lines) + "\n"
    print(text, end="")
    atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
