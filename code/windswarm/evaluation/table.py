"""The ablation table and its comparison with the paper (:mod:`windswarm.evaluation.table`)
=======================================================================================

``python -m windswarm.evaluation.table --results results/eval/*.nc results/eval/*/seed*.nc
--out-dir figures`` writes

- ``ablation_table.tex``, ``.md``, ``.csv``: position error (m) at the table times
  (``evaluation.table_times``, the paper's 0, 10, ..., 60 s) and over the whole episode,
  a mean-Re row, one row per method: the paper's rows (Table I) first, then the
  classical controllers, then the classical estimators of
  :mod:`windswarm.evaluation.baselines` (their constants chosen on validation, named in the
  label), then the learned variants beyond the paper, then the drag predictors of
  :mod:`windswarm.studies.drag_predictor` (cooperative and without neighbours, their
  constants named in the label), in separate blocks. Each cell is
  the estimate and half the width of its 95 % CI; the CSV has both ends. One estimator
  for the whole table (``evaluation.estimator``: the mean by default) and one CI unit
  (``evaluation.ci_unit``: the wind field by default); the caption says which.
  Non-finite scores are refused, naming the file. The lowest error of each column is
  bold, among the methods that do not read the true drag (the oracle is the floor, not a
  rival).
- ``paper_comparison.md``: the mean (the paper's statistic) next to the paper's Table I
  value in each cell, and each method's error as a ratio to tracking only, ours (with a
  paired bootstrap CI) and the paper's.

Methods absent from the results are left out; the files must share one protocol
(:func:`windswarm.evaluation.results.load_results`).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from windswarm.cli import command_help
from windswarm.evaluation import bootstrap, metrics
from windswarm.evaluation.protocol import LABELS
from windswarm.evaluation.results import ResultsError, load_results, summarize, time_index

# ---- the paper's Table I (Patiño et al., RA-L 2023): mean position error, m
PAPER_TIMES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
PAPER_TABLE = {
    "mlp_base": (0.092, 0.362, 0.338, 0.419, 0.414, 0.418, 0.591),
    "mlp_wider": (0.105, 0.418, 0.340, 0.533, 0.405, 0.431, 0.607),
    "mlp_deeper": (0.089, 0.367, 0.282, 0.438, 0.410, 0.457, 0.631),
    "tracking": (0.282, 0.803, 0.699, 1.020, 0.939, 0.932, 1.325),
    "no_relpos": (0.092, 0.287, 0.235, 0.325, 0.316, 0.340, 0.509),
    "full": (0.128, 0.194, 0.173, 0.191, 0.228, 0.241, 0.311),
}
PAPER_RE = (3.9e6, 4.3e6, 4.4e6, 5.6e6, 5.2e6, 5.3e6, 6.6e6)

# the tuned rows of windswarm.evaluation.baselines at the profile's (the paper's) noise
ESTIMATORS = ("residual", "decoded_tracking_reward", "decoded_tracking_position")
ESTIMATORS += ("extrapolating", "lowpass_observer", "fused_observer")
# the learned drag predictors (windswarm.studies.drag_predictor.LEARNED), at the same noise
PREDICTORS = ("drag_predictor", "drag_predictor_noneigh")
BLOCKS = (
    ("paper", "Methods of the paper (Table I)", tuple(PAPER_TABLE)),
    ("classical", "Classical controllers (not in the paper)", ("observer", "integral", "oracle")),
    ("estimators", "Classical estimators beyond the observer (tuned on validation)", ESTIMATORS),
    (
        "beyond",
        "Learned variants beyond the paper",
        ("residual_dob", "full_prevcomp", "mlp_base_prevcomp"),
    ),
    (
        "predictors",
        "Learned drag predictors beyond the paper (supervised, epoch chosen on validation)",
        PREDICTORS,
    ),
)
PRIVILEGED = ("oracle",)  # reads the true drag: shown as the floor, never bold
VARIABLE = "position_error"


@dataclass
class Table:
    """The ablation table's numbers.

    Attributes
    ----------
    columns : list of str
        ``"0 s"``, ..., and ``"episode"`` (the mean over the whole episode).
    times : array
        Record time read for each time column, s.
    reynolds : array
        Mean Re over the episodes for each column (time mean for ``"episode"``).
    rows : list of (block, name)
    estimates : dict of str to Estimate
        Arrays over ``columns``.
    bold : dict of str to array of bool
    estimator : str
    labels : dict of str to str
        Row label of each method (:func:`row_label`).
    """

    columns: list[str]
    times: np.ndarray
    reynolds: np.ndarray
    rows: list[tuple[str, str]]
    estimates: dict[str, bootstrap.Estimate]
    bold: dict[str, np.ndarray]
    estimator: str
    labels: dict[str, str]


def ordered_rows(names: list[str]) -> list[tuple[str, str]]:
    """(block, name) for each name, in the order of :data:`BLOCKS`; unknown names last."""
    known = {name for _, _, members in BLOCKS for name in members}
    rows = [(block, n) for block, _, members in BLOCKS for n in members if n in names]
    return rows + [("beyond", n) for n in names if n not in known]


def row_label(name: str, results: dict[str, xr.Dataset]) -> str:
    """The table label of ``name``: the shipped method's, or for a tuned estimator or a drag
    predictor (the ``estimators`` and ``predictors`` blocks) its record's, which names the
    constants (chosen on validation)."""
    if name in (*ESTIMATORS, *PREDICTORS) and name in results:
        return str(results[name].attrs.get("label") or name)
    return LABELS.get(name, name)


def _estimator(results: dict[str, xr.Dataset], names: list[str]) -> str:
    stats = results[names[0]].attrs["stats"]
    if stats["estimator"] != "auto":
        return stats["estimator"]
    counts = {n: results[n].sizes["seed"] for n in names if results[n].attrs["learned"]}
    return bootstrap.choose_estimator(counts, stats["iqm_min_seeds"])


def _units(results: dict[str, xr.Dataset]) -> tuple[str, int, int]:
    """The CI unit ("field" or "episode"), the number of units and episodes per unit."""
    first = next(iter(results.values()))
    episodes = first.sizes["episode"]
    if first.attrs["stats"]["ci_unit"] != "field":
        return "episode", episodes, 1
    fields = len(np.unique(first["field_id"].values))
    return "field", fields, episodes // fields


def _paired(results: dict[str, xr.Dataset], x: np.ndarray) -> np.ndarray:
    """Scores ``(S, E, ...)`` -> per CI unit: field means with the field unit."""
    first = next(iter(results.values()))
    if first.attrs["stats"]["ci_unit"] != "field":
        return x
    return metrics.cluster_means(x, first["field_id"].values)


def build_table(results: dict[str, xr.Dataset], times: list[float]) -> Table:
    """Estimates of the position error at ``times`` s and over the episode, per method."""
    rows = ordered_rows(list(results))
    names = [name for _, name in rows]
    estimator = _estimator(results, names)
    at, read = summarize(results, VARIABLE, names, times=times, estimator=estimator)
    whole, _ = summarize(results, VARIABLE, names, episode_mean=True, estimator=estimator)
    estimates = {}
    for name in names:
        a, w = at[name], whole[name]
        estimates[name] = bootstrap.Estimate(
            *(np.append(getattr(a, f), getattr(w, f)) for f in ("point", "low", "high")),
            a.estimator,
            a.ci_method,
            a.n_seeds,
            a.n_units,
        )
    first = results[names[0]]
    re = first["reynolds"].mean("episode").values
    reynolds = np.append(re[[time_index(first["time"].values, t) for t in times]], re.mean())
    columns = [f"{t:g} s" for t in times] + ["episode"]

    shown = {n: np.round(e.point, 3) for n, e in estimates.items()}
    rivals = np.array([shown[n] for n in names if n not in PRIVILEGED])
    best = rivals.min(axis=0)
    tie = (rivals == best).all(axis=0)  # e.g. the 0 s column, where every robot is on target
    bold = {n: (shown[n] == best) & ~tie & (n not in PRIVILEGED) for n in names}
    labels = {n: row_label(n, results) for n in names}
    return Table(columns, read, reynolds, rows, estimates, bold, estimator, labels)


# ---- writers


def _cell(e: bootstrap.Estimate, j: int) -> str:
    return f"{e.point[j]:.3f} ± {(e.high[j] - e.low[j]) / 2:.3f}"


def _re_text(value: float, tex: bool) -> str:
    mantissa, exponent = f"{value:.1e}".split("e")
    if tex:
        return f"${mantissa} \\times 10^{{{int(exponent)}}}$"
    return f"{mantissa}e{int(exponent)}"


def _describe(table: Table, results: dict[str, xr.Dataset]) -> str:
    first = next(iter(results.values())).attrs
    stats = first["stats"]
    what = {"mean": "mean", "iqm": "interquartile mean (IQM)"}[table.estimator]
    seeds = sorted({e.n_seeds for n, e in table.estimates.items() if results[n].attrs["learned"]})
    unit, n_units, per_unit = _units(results)
    if unit == "field":
        over = (
            f"{first['episodes']} {first['split']} episodes ({n_units} wind fields x {per_unit} "
            "starts) shared by every method; the CI unit is the wind field: the episodes of a "
            "field are averaged first"
        )
    else:
        over = (
            f"{first['episodes']} {first['split']} episodes shared by every method; the CI unit "
            "is the episode (treated as independent)"
        )
    return (
        f"Position error (m) of n = {first['n']} robots, k = {first['k']}, over {over}. "
        f"{what.capitalize()} over seeds and {unit}s of the robot-mean error, ± half the width "
        f"of its {100 * stats['confidence']:g} % CI (Student t over the {n_units} {unit}s for "
        f"one seed, else a seed x {unit} bootstrap, {stats['bootstrap_reps']} replicates). "
        f"Learned methods: {'/'.join(map(str, seeds)) or '-'} training seed(s); classical "
        f"controllers have none. 'episode' is the mean over the whole episode; the last time "
        f"column reads the last step ({table.times[-1]:.2f} s). Bold: lowest error among the "
        f"methods that do not read the true drag (the oracle is the floor)."
    )


def write_csv(table: Table, path: Path) -> None:
    """Long format: one line per method and column, with both CI ends."""
    fields = [
        "block",
        "method",
        "label",
        "column",
        "time_s",
        "estimator",
        "ci_method",
        "n_seeds",
        "n_units",
        "point",
        "ci_low",
        "ci_high",
        "bold",
        "reynolds",
    ]
    with open(path, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(fields)
        for block, name in table.rows:
            e = table.estimates[name]
            for j, column in enumerate(table.columns):
                time = f"{table.times[j]:.4f}" if j < len(table.times) else ""
                writer.writerow(
                    [
                        block,
                        name,
                        table.labels[name],
                        column,
                        time,
                        e.estimator,
                        e.ci_method,
                        e.n_seeds,
                        e.n_units,
                        f"{e.point[j]:.6f}",
                        f"{e.low[j]:.6f}",
                        f"{e.high[j]:.6f}",
                        int(table.bold[name][j]),
                        f"{table.reynolds[j]:.6g}",
                    ]
                )


def write_markdown(table: Table, results: dict[str, xr.Dataset], path: Path) -> None:
    """A GitHub-flavoured Markdown table, one section row per block."""
    titles = {block: title for block, title, _ in BLOCKS}
    lines = ["# Ablation: position error (m)", "", _describe(table, results), ""]
    lines.append("| method | " + " | ".join(table.columns) + " |")
    lines.append("|---|" + "---|" * len(table.columns))
    lines.append("| *mean Re* | " + " | ".join(_re_text(r, False) for r in table.reynolds) + " |")
    block = None
    for row_block, name in table.rows:
        if row_block != block:
            block = row_block
            lines.append(f"| ***{titles[block]}*** |" + " |" * len(table.columns))
        e, cells = table.estimates[name], []
        for j in range(len(table.columns)):
            cell = _cell(e, j)
            cells.append(f"**{cell}**" if table.bold[name][j] else cell)
        lines.append(f"| {table.labels[name]} | " + " | ".join(cells) + " |")
    path.write_text("\n".join(lines) + "\n")


def write_tex(table: Table, results: dict[str, xr.Dataset], path: Path) -> None:
    """A ``table*`` for IEEEtran with booktabs (``\\usepackage{booktabs}``)."""
    titles = {block: title for block, title, _ in BLOCKS}
    ncol = len(table.columns)
    header = " & ".join(
        ["\\textbf{Method}"] + [c.replace(" s", "\\,s") for c in table.columns[:-1]] + ["episode"]
    )
    lines = [
        "% generated by windswarm.evaluation.table from the evaluation files; do not edit",
        "\\begin{table*}[t]",
        "\\centering",
        "\\small",
        "\\setlength{\\tabcolsep}{3.5pt}",
        f"\\begin{{tabular}}{{l{'c' * ncol}}}",
        "\\toprule",
        header + " \\\\",
        "$\\mathbf{Re}$ & " + " & ".join(_re_text(r, True) for r in table.reynolds) + " \\\\",
        "\\midrule",
    ]
    block = None
    for row_block, name in table.rows:
        if row_block != block:
            if block is not None:
                lines.append("\\midrule")
            block = row_block
            lines.append(f"\\multicolumn{{{ncol + 1}}}{{l}}{{\\emph{{{titles[block]}}}}} \\\\")
        e, cells = table.estimates[name], []
        for j in range(ncol):
            cell = _cell(e, j).replace("±", "$\\pm$")
            cells.append(f"\\textbf{{{cell}}}" if table.bold[name][j] else cell)
        label = table.labels[name].replace("_", "\\_")
        lines.append(f"{label} & " + " & ".join(cells) + " \\\\")
    caption = _describe(table, results).replace("%", "\\%").replace("±", "$\\pm$")
    lines += [
        "\\bottomrule",
        "\\end{tabular}",
        f"\\caption{{{caption}}}",
        "\\label{tab:ablation}",
        "\\end{table*}",
    ]
    path.write_text("\n".join(lines) + "\n")


# ---- the comparison with the paper


@dataclass
class _Comparison:
    """What every section of ``paper_comparison.md`` reads.

    Attributes
    ----------
    results : dict of str to Dataset
    fits : list of float
        The paper's table times the episodes reach, s.
    rows : list of int
        Record row of each of ``fits``.
    later : list of int
        Indices into ``fits`` of the instants after 0 s that the 10-60 s average takes,
        when the episodes reach 60 s (else empty: no average).
    columns : list of str
        The paper's times and the average, as column titles.
    names : list of str
        The paper's methods that were evaluated, in Table I's order.
    """

    results: dict[str, xr.Dataset]
    fits: list[float]
    rows: list[int]
    later: list[int]
    columns: list[str]
    names: list[str]

    @classmethod
    def of(cls, results: dict[str, xr.Dataset]) -> _Comparison:
        time = next(iter(results.values()))["time"].values
        fits = [t for t in PAPER_TIMES if t <= time[-1] + 1.01 * (time[1] - time[0])]
        # the 10-60 s average of both tables, when the episodes reach 60 s
        later = [j for j, t in enumerate(fits) if t > 0] if len(fits) == len(PAPER_TIMES) else []
        return cls(
            results,
            fits,
            [time_index(time, t) for t in fits],
            later,
            [f"{t:g} s" for t in PAPER_TIMES] + ["10-60 s avg"],
            [n for n in PAPER_TABLE if n in results],
        )

    def ours(self, name: str) -> np.ndarray:
        """(S, E, len(fits) [+ 1]): the error at the instants [, their average], m."""
        x = self.results[name][VARIABLE].transpose("seed", "episode", "time").values
        x = x[:, :, self.rows]
        if not self.later:
            return x
        return np.concatenate([x, x[:, :, self.later].mean(axis=2, keepdims=True)], axis=2)

    def paper(self, name: str) -> np.ndarray:
        """The paper's values at the instants [, their average], m."""
        values = np.array(PAPER_TABLE[name])[: len(self.fits)]
        return np.append(values, values[self.later].mean()) if self.later else values

    def pad(self, cells: list[str]) -> list[str]:
        """``cells`` with a dash for each paper time (and the average) the episodes miss."""
        return cells + ["—"] * (len(self.columns) - len(cells))


def _comparison_means(c: _Comparison) -> list[str]:
    """The title, the note and the section of mean errors, ours / the paper's."""
    first = next(iter(c.results.values()))
    lines = [
        "# Our ablation next to the paper's Table I",
        "",
        "Generated by `windswarm.evaluation.table` from the evaluation files. Every cell is "
        "**ours / paper**. Ours is the mean (the paper's statistic) over "
        f"{first.attrs['episodes']} {first.attrs['split']} episodes and the training seeds of "
        "the robot-mean "
        f"position error, n = {first.attrs['n']}, k = {first.attrs['k']}; the paper's values are "
        "its Table I (Patiño et al., RA-L 2023). '10-60 s avg' averages the six instants "
        "10, ..., 60 s of each table the same way.",
        "",
        "## Mean position error (m)",
        "",
        "| method | seeds | " + " | ".join(c.columns) + " |",
        "|---|---|" + "---|" * len(c.columns),
    ]
    re = first["reynolds"].mean("episode").values[c.rows]
    re_paper = [PAPER_RE[PAPER_TIMES.index(t)] for t in c.fits]
    re_cells = [
        f"{_re_text(a, False)} / {_re_text(b, False)}" for a, b in zip(re, re_paper, strict=True)
    ]
    lines.append("| *mean Re* | | " + " | ".join(c.pad(re_cells)) + " |")
    for name in c.names:
        mean = metrics.aggregate_mean(c.ours(name))
        cells = [f"{a:.3f} / {b:.3f}" for a, b in zip(mean, c.paper(name), strict=True)]
        ds = c.results[name]
        seeds = ds.sizes["seed"] if ds.attrs["learned"] else "—"
        lines.append(f"| {LABELS[name]} | {seeds} | " + " | ".join(c.pad(cells)) + " |")
    return lines


def _comparison_ratios(c: _Comparison) -> list[str]:
    """The section of ratios to tracking only, ours with a paired CI / the paper's."""
    results = c.results
    stats = next(iter(results.values())).attrs["stats"]
    lines = [
        "",
        "## Ratio to tracking only (dimensionless)",
        "",
        f"Ours with its {100 * stats['confidence']:g} % CI from a bootstrap paired over the "
        f"shared {_units(results)[0]}s (the same draw for both methods; seeds of the learned "
        "method redrawn too); below 1 means better than tracking only. Each column's ratio "
        "divides the two methods' means at that instant; '10-60 s avg' divides their averages "
        "of the six instants 10, 20, ..., 60 s (not the whole-episode mean). At 0 s every robot "
        "of ours starts on its target, so no ratio exists.",
        "",
        "| method | " + " | ".join(c.columns) + " |",
        "|---|" + "---|" * len(c.columns),
    ]
    if "tracking" not in results:
        return lines + ["| (tracking only was not evaluated) |" + " |" * len(c.columns)]
    base = _paired(results, c.ours("tracking"))
    for name in c.names:
        if name == "tracking":
            continue
        rng = np.random.default_rng(stats["seed"])
        point, ci = bootstrap.ratio_ci(
            _paired(results, c.ours(name)),
            base,
            metrics.aggregate_mean,
            stats["bootstrap_reps"],
            rng,
            stats["confidence"],
        )
        theirs = c.paper(name) / c.paper("tracking")
        cells = []
        for j in range(len(point)):
            mine = (
                "—"
                if not np.isfinite(point[j])
                else (f"{point[j]:.2f} [{ci[0, j]:.2f}, {ci[1, j]:.2f}]")
            )
            cells.append(f"{mine} / {theirs[j]:.2f}")
        lines.append(f"| {LABELS[name]} | " + " | ".join(c.pad(cells)) + " |")
    return lines


def _comparison_differences(c: _Comparison) -> list[str]:
    """The section on what differs from the paper's protocol."""
    first = next(iter(c.results.values()))
    time = first["time"].values
    swarm = json.loads(first.attrs["swarm_config"])
    lines = [
        "",
        "## What differs from the paper's protocol",
        "",
        f"- Sensor noise {swarm['noise_position']} m, {swarm['noise_velocity']} m/s, "
        f"{swarm['noise_pressure']} Pa; pressure model `{swarm['pressure_model']}`; "
        f"compensation bound per axis: the drag of a {swarm['force_bound_wind']:g} m/s wind "
        "(docs/fidelity.md).",
        "- Our robots start on their targets with the true state recorded, so every method's "
        "error at 0 s is 0; the paper's 0 s values are not, for reasons the paper does not "
        "give.",
        "- Our Re is that of our winds, bounded to 15 m/s as the paper states; the authors' "
        "fields were not rescaled and their forcing was stronger, hence their larger Re "
        "(docs/studies.md).",
        "- The error is averaged over all robots of the team (the authors' ablation script "
        "used the 9 interior robots of the 5 x 5 grid).",
    ]
    if len(c.fits) == len(PAPER_TIMES):
        lines.append(f"- The 60 s column reads the last step, {time[-1]:.2f} s (the authors' 899).")
    else:
        lines.append(f"- The episodes end at {time[-1]:.2f} s: later paper times are '—'.")
    return lines


def write_comparison(results: dict[str, xr.Dataset], path: Path) -> None:
    """Our mean next to the paper's Table I, and both as ratios to tracking only."""
    c = _Comparison.of(results)
    lines = _comparison_means(c) + _comparison_ratios(c) + _comparison_differences(c)
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Entry point: write the ablation table (.tex, .md, .csv) and paper_comparison.md."""
    parser = argparse.ArgumentParser(**command_help("ablation-table"))
    parser.add_argument("--results", nargs="+", required=True, help="evaluation .nc files")
    parser.add_argument("--out-dir", required=True, type=Path, help="folder, e.g. figures")
    parser.add_argument(
        "--times", nargs="+", type=float, help="table times, s (default: evaluation.table_times)"
    )
    args = parser.parse_args(argv)

    try:
        results = load_results(args.results, [VARIABLE])
    except ResultsError as exc:
        print(f"windswarm ablation-table: {exc}", file=sys.stderr)
        return 2
    first = next(iter(results.values())).attrs
    times = args.times or json.loads(first["eval_config"])["table_times"]
    table = build_table(results, times)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_tex(table, results, args.out_dir / "ablation_table.tex")
    write_markdown(table, results, args.out_dir / "ablation_table.md")
    write_csv(table, args.out_dir / "ablation_table.csv")
    write_comparison(results, args.out_dir / "paper_comparison.md")
    print((args.out_dir / "ablation_table.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
