"""The budget study's table (:mod:`windswarm.studies.budget`)
============================================================

``figures/budget_table.{md,csv}``: the full model and the Base MLP after 1, 2, 4, ... times
the default training budget (snapshots of one run per model and seed, ``train.snapshots``),
scored on the **validation** fields (a design question: the test fields serve the frozen
evaluation only), beside tracking only and the observer on the same fields::

    windswarm budget-table --record full:1:results/studies/budget/eval/full/x1/seed0.nc ...
        --record tracking:0:... --out figures/budget_table

Each ``--record METHOD:MULTIPLE:PATH`` names one evaluation file (multiple 0 for a
classical controller). Updates and transitions are read from the record and its
checkpoint's sidecar.

.. autosummary::

   BudgetRow    one (method, multiple) estimate
   build_rows   records -> rows
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from windswarm.cli import command_help
from windswarm.evaluation.results import ResultsError
from windswarm.studies.conditions import METHODS, paper_ratio, parse_records, write_text
from windswarm.studies.scores import field_scores, instants, interval, ratio_interval

PAPER_UPDATES = 5_000_000
"""The paper's training: 5e6 environment steps with one update each."""


@dataclass
class BudgetRow:
    """One method after one budget. Error in m; ratio dimensionless.

    ``seed_errors`` and ``seed_ratios`` hold each training seed's mean over the fields and
    its ratio to tracking only's, space-separated in seed order: the spread the pooled
    interval summarises.
    """

    method: str
    multiple: int
    updates: int
    transitions: int
    seeds: int
    fields: int
    error: float
    error_low: float
    error_high: float
    ratio: float
    ratio_low: float
    ratio_high: float
    seed_errors: str
    seed_ratios: str
    instants: str


def _updates(path: str, attrs: dict) -> int:
    ckpt = attrs.get("checkpoint", "")
    sidecar = Path(ckpt).with_suffix(".json") if ckpt else None
    if sidecar is None or not sidecar.is_file():
        raise ResultsError(f"{path}: its checkpoint's sidecar {sidecar} is missing")
    return int(json.loads(sidecar.read_text())["updates"])


def build_rows(
    records: dict[tuple[str, str], list[str]], reps: int = 10000, seed: int = 0
) -> list[BudgetRow]:
    """Estimates of every (method, multiple) of ``records``, tracking only's included.

    Raises
    ------
    ResultsError
        When tracking only is missing, or a record ran in other fields.
    """
    if ("tracking", "0") not in records:
        raise ResultsError("budget-table: no record of tracking only (tracking:0:PATH)")
    base, fields, _ = _scores(records["tracking", "0"])
    rows = []
    for (method, multiple), paths in sorted(
        records.items(), key=lambda kv: (kv[0][0], int(kv[0][1]))
    ):
        x, ids, attrs = _scores(paths)
        if not np.array_equal(ids, fields):
            raise ResultsError(f"{paths[0]}: other fields than tracking only's")
        updates, transitions = 0, 0
        if int(multiple) > 0:
            updates, transitions = _updates(paths[0], attrs), int(attrs["global_step"])
        ratio = ratio_interval(x, base, reps, seed) if method != "tracking" else (1.0, 1.0, 1.0)
        per_seed = x.mean(axis=1)
        rows.append(
            BudgetRow(
                method,
                int(multiple),
                updates,
                transitions,
                x.shape[0],
                x.shape[1],
                *interval(x, reps, seed),
                *ratio,
                " ".join(f"{e:.6g}" for e in per_seed),
                " ".join(f"{e / base.mean():.6g}" for e in per_seed),
                " ".join(f"{t:g}" for t in instants(attrs)),
            )
        )
    return rows


def _scores(paths: list[str]) -> tuple[np.ndarray, np.ndarray, dict]:
    """Scores of one method's records stacked over seeds, the fields, the first's attrs."""
    parts, ids, first = [], None, None
    for path in paths:
        x, ids, attrs = field_scores(path)
        first = first or attrs
        parts.append(x)
    return np.concatenate(parts, axis=0), ids, first


def write_csv(rows: list[BudgetRow], path: Path) -> None:
    """One line per (method, multiple)."""
    names = list(BudgetRow.__dataclass_fields__)
    lines = [",".join(names)]
    for row in rows:
        values = [getattr(row, n) for n in names]
        lines.append(",".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in values))
    write_text(path, "\n".join(lines) + "\n")


def write_markdown(rows: list[BudgetRow], path: Path) -> None:
    """Error and ratio to tracking only against the budget, per learned method."""
    by = defaultdict(list)
    for row in rows:
        by[row.method].append(row)
    fields = rows[0].fields
    when = rows[0].instants.replace(" ", ", ")
    lines = [
        "# Budget study: error against training budget",
        "",
        "Generated by `windswarm budget-table` (docs/studies.md). One run per model and seed "
        "to its largest budget, with a snapshot at each smaller one (nothing in a run depends "
        "on its length, so a snapshot is the shorter run). Scored on the "
        f"**{fields} validation fields** (3 episodes each; never trained on): the robot-mean "
        f"position error averaged over the instants {when} s, 95 % intervals with the "
        "field as the unit (Student t for one seed; for several, a bootstrap of the seeds "
        "and then the fields; the ratio's paired over the fields), and each seed's ratio "
        "beside them. The paper trained "
        f"{PAPER_UPDATES:.0e} updates; its ratios: full {paper_ratio('full'):.2f}, Base MLP "
        f"{paper_ratio('mlp_base'):.2f}.",
        "",
        "| method | budget | updates | transitions | seeds | error (m) | ratio to tracking "
        "| ratio per seed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for method, group in by.items():
        for r in group:
            budget = f"{r.multiple}x" if r.multiple else "—"
            lines.append(
                f"| {METHODS.get(method, method)} | {budget} | {r.updates or '—'} "
                f"| {r.transitions or '—'} | {r.seeds} "
                f"| {r.error:.3f} [{r.error_low:.3f}, {r.error_high:.3f}] "
                f"| {r.ratio:.2f} [{r.ratio_low:.2f}, {r.ratio_high:.2f}] "
                f"| {', '.join(f'{float(v):.2f}' for v in r.seed_ratios.split())} |"
            )
    write_text(path, "\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    """``windswarm budget-table``: figures/budget_table.{md,csv}."""
    p = argparse.ArgumentParser(**command_help("budget-table"))
    p.add_argument("--record", nargs="+", required=True, help="METHOD:MULTIPLE:PATH")
    p.add_argument("--out", required=True, type=Path, help="stem: writes .md and .csv")
    p.add_argument("--reps", type=int, default=10000, help="bootstrap replicates")
    args = p.parse_args(argv)
    rows = build_rows(parse_records(args.record), args.reps)
    write_csv(rows, args.out.with_suffix(".csv"))
    write_markdown(rows, args.out.with_suffix(".md"))
    print(f"wrote {args.out}.md and .csv ({len(rows)} rows)")
    return 0
