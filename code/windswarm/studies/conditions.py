"""The conditions study's table (:mod:`windswarm.studies.conditions`)
====================================================================

``figures/conditions_table.{md,csv}``: for each condition of ``config/studies/conditions.yaml``
(ours, each of the authors' as-run factors alone, all of them together), the error of the
full model, the Base MLP, tracking only and the observer, and each learned model's ratio to
tracking only in the same condition, with 95 % intervals over the test fields
(:mod:`windswarm.studies.scores`)::

    windswarm conditions-table --study config/studies/conditions.yaml \\
        --record ours:full:results/eval/full/seed0.nc ... --out figures/conditions_table

Each ``--record CONDITION:METHOD:PATH`` names one evaluation file; the seeds of a method
are stacked from several records.

.. autosummary::

   Row           one (condition, method) estimate
   build_rows    records -> rows
   write_csv, write_markdown
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from windswarm.cli import command_help
from windswarm.evaluation.results import ResultsError
from windswarm.evaluation.table import PAPER_TABLE
from windswarm.integrity import atomic_write_text
from windswarm.studies.profiles import load_study
from windswarm.studies.scores import field_scores, instants, interval, ratio_interval

METHODS = {"full": "Full GCNN", "mlp_base": "Base MLP", "tracking": "tracking only"}
METHODS["observer"] = "observer"
LEARNED = ("full", "mlp_base")
# the section-1 baselines a condition's winds may add (the study file's winds.*.baselines)
BASELINES = {
    "residual": "residual u = -g eps_hat",
    "decoded_tracking_reward": "decoded tracking (reward-tuned)",
    "decoded_tracking_position": "decoded tracking (position-tuned)",
    "extrapolating": "extrapolating observer",
}
RELEASE_2 = "release 2 (wind_data)"  # the winds of a condition that names none


def paper_ratio(method: str) -> float:
    """The paper's Table I: the method's mean of 10, ..., 60 s over tracking only's."""
    later = slice(1, None)  # PAPER_TIMES 10, ..., 60 s
    return float(np.mean(PAPER_TABLE[method][later]) / np.mean(PAPER_TABLE["tracking"][later]))


@dataclass
class Row:
    """One method under one condition. Errors in m; ratios dimensionless."""

    condition: str
    label: str
    method: str
    winds: str
    robots: str
    seeds: int
    fields: int
    error: float
    error_low: float
    error_high: float
    ratio: float = float("nan")
    ratio_low: float = float("nan")
    ratio_high: float = float("nan")
    # the full model's row only: its error over the Base MLP's, paired over the fields
    vs_mlp: float = float("nan")
    vs_mlp_low: float = float("nan")
    vs_mlp_high: float = float("nan")
    instants: str = ""
    source: str = ""


def _stack(paths: list[str], robots: str) -> tuple[np.ndarray, np.ndarray, str]:
    """Scores of the seeds of one method (seeds, fields), the fields and the instants."""
    parts, fields, when = [], None, ""
    for path in paths:
        scores, ids, attrs = field_scores(path, robots)
        if fields is not None and not np.array_equal(ids, fields):
            raise ResultsError(f"{path}: other fields than {paths[0]}")
        fields, when = ids, " ".join(f"{t:g}" for t in instants(attrs))
        parts.append(scores)
    return np.concatenate(parts, axis=0), fields, when


def build_rows(
    study: dict,
    records: dict[tuple[str, str], list[str]],
    reps: int = 10000,
    seed: int = 0,
    allow_missing: bool = False,
    study_winds: tuple[str, ...] = (),
) -> list[Row]:
    """Estimates of every (condition, method) of ``study``.

    ``allow_missing`` leaves out the conditions without any record (a study under way);
    a condition in a wind release not in ``study_winds`` is left out (``workflow.study_winds``).

    Raises
    ------
    ResultsError
        Naming the condition and method whose record is missing, or the file at fault.
    """
    rows = []
    for condition, spec in study["conditions"].items():
        if spec.get("winds") is not None and spec["winds"] not in study_winds:
            continue
        robots, skip = spec.get("robots", "all"), set(spec.get("skip", []))
        winds_spec = study.get("winds", {}).get(spec.get("winds"), {})
        winds = winds_spec.get("label", spec.get("winds")) if spec.get("winds") else RELEASE_2
        methods = list(METHODS) + list(winds_spec.get("baselines", []))
        missing = [m for m in methods if (condition, m) not in records and m not in skip]
        if allow_missing and len(missing) == len(methods) - len(skip):
            continue
        if missing:
            raise ResultsError(f"condition {condition!r}: no record for {missing}")
        scores = {m: _stack(records[condition, m], robots) for m in methods if m not in skip}
        base_scores, fields, _ = scores["tracking"]
        for method, (x, ids, when) in scores.items():
            if not np.array_equal(ids, fields):
                raise ResultsError(f"condition {condition!r}: {method} ran in other fields")
            row = Row(
                condition,
                spec.get("label", condition),
                method,
                winds,
                robots,
                x.shape[0],
                x.shape[1],
                *interval(x, reps, seed),
                instants=when,
                source=" ".join(records[condition, method]),
            )
            if method != "tracking":
                row.ratio, row.ratio_low, row.ratio_high = ratio_interval(
                    x, base_scores, reps, seed
                )
            if method == "full" and "mlp_base" in scores:  # the paper's ordering, with its CI
                row.vs_mlp, row.vs_mlp_low, row.vs_mlp_high = ratio_interval(
                    x, scores["mlp_base"][0], reps, seed
                )
            rows.append(row)
        for method in skip:  # not run: a row of NaN, shown as such
            nan = float("nan")
            rows.append(Row(condition, spec.get("label", condition), method, winds, robots, 0,
                            len(fields), nan, nan, nan, source="not run"))  # fmt: skip
    return rows


def write_text(path: Path, text: str) -> None:
    """Write a table atomically (temporary file, then rename), its folder created."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)


def write_csv(rows: list[Row], path: Path) -> None:
    """One line per (condition, method), every field of :class:`Row`."""
    names = list(asdict(rows[0]))
    lines = [",".join(names)]
    for row in rows:
        values = asdict(row)
        lines.append(
            ",".join(
                f"{v:.6g}" if isinstance(v, float) else f'"{v}"' if " " in str(v) else str(v)
                for v in values.values()
            )
        )
    write_text(path, "\n".join(lines) + "\n")


def _cell(row: Row, ratio: bool) -> str:
    if row.seeds == 0:
        return "not run"
    if ratio:
        return f"{row.ratio:.2f} [{row.ratio_low:.2f}, {row.ratio_high:.2f}]"
    return f"{row.error:.3f} [{row.error_low:.3f}, {row.error_high:.3f}]"


def _vs_mlp_cell(row: Row) -> str:
    if np.isnan(row.vs_mlp):
        return "—"
    return f"{row.vs_mlp:.2f} [{row.vs_mlp_low:.2f}, {row.vs_mlp_high:.2f}]"


def _by_winds(rows: list[Row]) -> dict[str, dict[str, dict[str, Row]]]:
    """winds -> condition -> method -> row, in the study's order."""
    by: dict[str, dict[str, dict[str, Row]]] = defaultdict(lambda: defaultdict(dict))
    for row in rows:
        by[row.winds][row.condition][row.method] = row
    return by


def _main_table(conditions: dict[str, dict[str, Row]]) -> list[str]:
    lines = [
        "| condition | robots | seeds | full (m) | Base MLP (m) | tracking only (m) "
        "| observer (m) | full / tracking | Base MLP / tracking | full / Base MLP |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in conditions.values():
        lines.append(
            f"| {r['full'].label} | {r['full'].robots} "
            f"| {max(r['full'].seeds, r['mlp_base'].seeds)} "  # a model may be skipped
            f"| {_cell(r['full'], False)} "
            f"| {_cell(r['mlp_base'], False)} | {_cell(r['tracking'], False)} "
            f"| {_cell(r['observer'], False)} | **{_cell(r['full'], True)}** "
            f"| {_cell(r['mlp_base'], True)} | {_vs_mlp_cell(r['full'])} |"
        )
    return lines


def _baselines_table(conditions: dict[str, dict[str, Row]]) -> list[str]:
    """Error and ratio to tracking only of the section-1 baselines, where a condition has them."""
    names = [b for b in BASELINES if any(b in r for r in conditions.values())]
    if not names:
        return []
    head = " | ".join(f"{BASELINES[b]}" for b in names)
    lines = [
        "",
        "Section-1 baselines (constants chosen on release 2's validation fields, "
        "`runs/default/results/baselines/choices.csv`): error (m), and ratio to tracking only.",
        "",
        f"| condition | {head} |",
        "|---|" + "---|" * len(names),
    ]
    for r in conditions.values():
        cells = [f"{_cell(r[b], False)}; {_cell(r[b], True)}" if b in r else "—" for b in names]
        lines.append(f"| {r['tracking'].label} | " + " | ".join(cells) + " |")
    return lines


def write_markdown(rows: list[Row], path: Path) -> None:
    """The table a reader reads: errors, then ratios to tracking only, one table per winds."""
    first = rows[0]
    when = first.instants.replace(" ", ", ")
    lines = [
        "# Conditions study: from ours to the authors' as-run conditions",
        "",
        "Generated by `windswarm conditions-table` (docs/studies.md). Each condition is the "
        "default profile with one factor set to the authors' as-run value "
        "(config/studies/conditions.yaml; 'sum' is the paper's text), its learned models "
        "trained anew under it (the seeds column); 'all as-run' sets every factor. Score: the "
        f"robot-mean position error averaged over the instants {when} s of each episode (the "
        "README's '10-60 s avg'), then over the 3 episodes of each of the "
        f"{first.fields} test fields. Brackets: 95 % intervals with the **test field** as the "
        "unit (Student t over the field means; the ratio's from a bootstrap paired over the "
        f"fields). The paper's ratios (Table I): full {paper_ratio('full'):.2f}, Base MLP "
        f"{paper_ratio('mlp_base'):.2f}.",
    ]
    for winds, conditions in _by_winds(rows).items():
        lines += ["", f"## Winds: {winds}", ""]
        lines += _main_table(conditions) + _baselines_table(conditions)
    write_text(path, "\n".join(lines) + "\n")


def parse_records(items: list[str]) -> dict[tuple[str, str], list[str]]:
    """``CONDITION:METHOD:PATH`` arguments -> {(condition, method): [path, ...]}."""
    records: dict[tuple[str, str], list[str]] = defaultdict(list)
    for item in items:
        parts = item.split(":", 2)
        if len(parts) != 3:
            raise ValueError(f"--record {item!r}: expected CONDITION:METHOD:PATH")
        records[parts[0], parts[1]].append(parts[2])
    return dict(records)


def main(argv: list[str] | None = None) -> int:
    """``windswarm conditions-table``: figures/conditions_table.{md,csv}."""
    p = argparse.ArgumentParser(**command_help("conditions-table"))
    p.add_argument("--study", required=True, help="config/studies/conditions.yaml")
    p.add_argument("--record", nargs="+", required=True, help="CONDITION:METHOD:PATH")
    p.add_argument("--out", required=True, type=Path, help="stem: writes .md and .csv")
    p.add_argument("--reps", type=int, default=10000, help="bootstrap replicates")
    p.add_argument(
        "--allow-missing", action="store_true", help="leave out conditions without records"
    )
    p.add_argument(
        "--study-winds", nargs="*", default=[], help="wind releases run (workflow.study_winds)"
    )
    args = p.parse_args(argv)
    study, records = load_study(args.study), parse_records(args.record)
    rows = build_rows(
        study, records, args.reps, allow_missing=args.allow_missing,
        study_winds=tuple(args.study_winds),
    )  # fmt: skip
    write_csv(rows, args.out.with_suffix(".csv"))
    write_markdown(rows, args.out.with_suffix(".md"))
    print(f"wrote {args.out}.md and .csv ({len(rows)} rows)")
    return 0
