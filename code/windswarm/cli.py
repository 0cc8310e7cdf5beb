"""The ``windswarm`` command line (:mod:`windswarm.cli`)
=====================================================

``windswarm <command> [options]`` (also ``python -m windswarm``). Each command lives in
the stage that owns it and is imported only when called, so ``windswarm verify`` does not
pay for importing torch. Its help (``windswarm <command> --help``) takes its name,
description and example from this module: a command builds its parser with
``argparse.ArgumentParser(**command_help("<command>"))``.
"""

from __future__ import annotations

import argparse
import importlib
import subprocess
import sys
import textwrap
from importlib import metadata
from pathlib import Path

# command -> ("module:function", one-line summary); each function takes argv (list[str])
# and returns an exit code. Describe a new command in DETAILS too.
COMMANDS: dict[str, tuple[str, str]] = {
    "generate-wind": ("windswarm.wind.commands:generate_wind", "simulate one wind field"),
    "index-wind": ("windswarm.wind.commands:index_wind", "write index.csv and SHA256SUMS"),
    "verify": ("windswarm.wind.commands:verify", "check files against index and SHA256SUMS"),
    "fetch": ("windswarm.wind.fetch:fetch_command", "download the canonical wind files"),
    "pack": ("windswarm.wind.fetch:pack_command", "wind release archive and its manifest"),
    "export-zarr": ("windswarm.wind.zarrstore:export_zarr_command", "a split as one Zarr store"),
    "wind-stats": ("windswarm.wind.catalog:statistics_command", "wind statistics for ML"),
    "plot-re-evolution": ("windswarm.plots.re_evolution:main", "figures/re_evolution.pdf"),
    "plot-wind-snapshots": ("windswarm.plots.wind_snapshots:main", "figures/wind_snapshots.pdf"),
    "plot-wind-spectra": ("windswarm.plots.wind_spectra:main", "figures/wind_spectra.pdf"),
    "plot-scenario": ("windswarm.plots.scenario:main", "figures/scenario.pdf (paper Fig. 1)"),
    "rollout": ("windswarm.swarm.commands:rollout", "run a controller, write an xarray record"),
    "train": ("windswarm.training.commands:train", "train a SAC agent"),
    "plot-training-curves": ("windswarm.plots.training_curves:main", "figures/training_curves.pdf"),
    "evaluate": ("windswarm.evaluation.commands:evaluate", "frozen evaluation of a method"),
    "study-profile": ("windswarm.studies.profiles:main", "the profile of one run of a study"),
    "conditions-table": ("windswarm.studies.conditions:main", "figures/conditions_table.*"),
    "plot-conditions": ("windswarm.plots.conditions:main", "figures/conditions.pdf"),
    "budget-table": ("windswarm.studies.budget:main", "figures/budget_table.*"),
    "plot-budget": ("windswarm.plots.budget:main", "figures/budget.pdf"),
    "export-results": (
        "windswarm.evaluation.commands:export_results",
        "compact per-episode results (runs/default/results/)",
    ),
    "check-reference": (
        "windswarm.evaluation.reference:check_main",
        "compare evaluations with checkpoints/reference_eval.json",
    ),
    "ship-checkpoints": (
        "windswarm.evaluation.reference:main",
        "checkpoints/SHA256SUMS and reference_eval.json",
    ),
    "ablation-table": ("windswarm.evaluation.table:main", "figures/ablation_table.*"),
    "plot-position-velocity-error": (
        "windswarm.plots.position_velocity_error:main",
        "figures/position_velocity_error.pdf (Exp. 1)",
    ),
    "plot-control-signal": ("windswarm.plots.control_signal:main", "figures/control_signal.pdf"),
    "plot-sensitivity-k": ("windswarm.plots.sensitivity_k:main", "figures/sensitivity_k.pdf"),
    "plot-sensitivity-formation": (
        "windswarm.plots.sensitivity_formation:main",
        "figures/sensitivity_formation.pdf",
    ),
    "plot-ablation": ("windswarm.plots.ablation:main", "figures/ablation.pdf (Exp. 3)"),
}

# packages of the full install only (pyproject's `full` extra), named when missing
FULL_ONLY = {"torch", "numba", "fluidsim", "fluidfft", "pyfftw", "scipy", "matplotlib", "yaml",
             "jsonschema", "tqdm", "torchrl", "tensordict", "pettingzoo", "gymnasium"}  # fmt: skip

# command -> (one-paragraph description, example line); plain text
DETAILS: dict[str, tuple[str, str]] = {
    "generate-wind": (
        "Simulate one turbulent wind field with fluidsim's 2-D Navier-Stokes solver, as the "
        "profile's wind section says, and write it as a CF netCDF file (u, v, static p, "
        "vorticity, Reynolds number; 0.1 s frames). The field's seeds derive from the profile "
        "seed and the field id, so the same profile and id give the same field. The file "
        "appears only when complete.",
        "windswarm generate-wind --config config/smoke.yaml --id 0 "
        "--out wind_data/smoke/wind_000.nc",
    ),
    "index-wind": (
        "Write index.csv (one line per field: id, split, seeds, Re, max speed, sha256) and "
        "SHA256SUMS for a folder of wind files. A recorded index is a reference: when "
        "regenerated files do not match it, the command refuses and names each field that "
        "differs (--force to write a new reference).",
        "windswarm index-wind wind_data/smoke/wind_*.nc --data-dir wind_data/smoke",
    ),
    "verify": (
        "Check wind files against index.csv and SHA256SUMS (and, with --checkpoints, the "
        "shipped checkpoints against their SHA256SUMS). Prints one line per file and exits "
        "non-zero naming every missing, truncated, altered or malformed file (--present: only "
        "the files that are there, for a fetched subset).",
        "windswarm verify wind_data --checkpoints checkpoints",
    ),
    "fetch": (
        "Download the wind release into any folder instead of regenerating it: its SHA256SUMS "
        "(the committed one, --manifest, or the server's when its sha256 is the release's), "
        "index.csv, fingerprints.nc4 and the wind files (all, --ids or --split), each checked: "
        "an interrupted transfer is resumed, a file whose checksum differs or an HTML page is "
        "refused, named and not kept. The canonical release is not published yet: give --url "
        "(or wind.url in the profile) of a folder serving the files.",
        "windswarm fetch --split test --url http://127.0.0.1:8000 --dest winds",
    ),
    "pack": (
        "For maintainers: check every wind file of a folder against its SHA256SUMS and write "
        "the release archive (wind files, index.csv, SHA256SUMS, data card; fixed owners and "
        "times, so the same files give the same archive) and its sha256 manifest.",
        "windswarm pack wind_data --out dist",
    ),
    "export-zarr": (
        "Write the fields of a wind folder (all, --split or --ids) as one consolidated Zarr "
        "store with a leading field dimension, which plain xarray opens lazily without dask "
        "(xr.open_zarr). Needs zarr; the netCDF files stay the release.",
        "windswarm export-zarr wind_data --split test --out winds_test.zarr",
    ),
    "wind-stats": (
        "Mean, standard deviation, minimum and maximum of u, v, p, vorticity and the speed "
        "per field, per split and over all fields (float64, every node and frame), as CSV, "
        "for the normalisation of learned models: use the train row.",
        "windswarm wind-stats wind_data --out wind_data/statistics.csv",
    ),
    "plot-re-evolution": (
        "Plot the mean Reynolds number of the flow over time for every field of a wind "
        "folder, train and test fields apart, beside the paper's values.",
        "windswarm plot-re-evolution --data-dir wind_data --out figures/re_evolution.pdf",
    ),
    "plot-wind-snapshots": (
        "Plot snapshots of one wind field: vorticity with velocity arrows at a few instants.",
        "windswarm plot-wind-snapshots --wind wind_data/wind_000.nc "
        "--out figures/wind_snapshots.pdf",
    ),
    "plot-wind-spectra": (
        "Plot the kinetic energy spectra E(k) of wind fields at 0, 20, 40 and 60 s (mean over "
        "the fields and over +-0.5 s; the start and end of a shorter window), with the k^-3 "
        "slope of the 2-D enstrophy cascade and the slope fitted over shells 4-12.",
        "windswarm plot-wind-spectra --wind wind_data/wind_000.nc wind_data/wind_001.nc "
        "--out figures/wind_spectra.pdf",
    ),
    "plot-scenario": (
        "Plot the paper's Fig. 1: 36 robots holding a 6 x 6 formation with trajectory "
        "tracking only in one wind field, at four instants, with the wind as arrows.",
        "windswarm plot-scenario --config config/default.yaml --wind wind_data/wind_000.nc "
        "--out figures/scenario.pdf",
    ),
    "rollout": (
        "Run a compensation controller in the swarm simulator for a number of episodes (one "
        "batch; episode i in field i mod F of the split) and write the full record (errors, "
        "forces, positions, reward, Re) as netCDF. The controller is a built-in name "
        "(tracking, observer, integral, oracle) or the import path package.module:Class of "
        "your own CompensationController.",
        "windswarm rollout --config config/default.yaml --controller observer --noise code "
        "--out results/rollout/observer.nc",
    ),
    "train": (
        "Train one learned model (a name of windswarm.agents.MODELS) with soft actor-critic on "
        "the training winds, as the profile's train and swarm sections say; write the "
        "checkpoint, its JSON sidecar and the training curve. Killed and started again with "
        "the same arguments, it resumes from its last periodic save.",
        "windswarm train --config config/smoke.yaml --model full --seed 0 "
        "--out checkpoints/smoke/full/seed0.pt",
    ),
    "plot-training-curves": (
        "Plot the training curves (return over environment steps) of the trained models, one "
        "colour per method, mean and range over seeds.",
        "windswarm plot-training-curves --curves checkpoints/*/seed*.curves.csv "
        "--out figures/training_curves.pdf",
    ),
    "study-profile": (
        "Write the complete profile of one run of a study (config/studies/*.yaml): the base "
        "profile with the study's dotted keys changed, validated by the profile schema, so "
        "that train and evaluate run it unchanged. A condition that changes nothing keeps "
        "the base's checkpoints; a budget run gets train.snapshots at each smaller multiple.",
        "windswarm study-profile --base config/default.yaml --study "
        "config/studies/conditions.yaml --condition noise --out /tmp/noise.yaml",
    ),
    "conditions-table": (
        "The conditions study's table: per condition, the error of the full model, the Base "
        "MLP, tracking only and the observer (mean of the instants 10, ..., 60 s; 95 % "
        "interval over the test fields) and each learned model's ratio to tracking only "
        "(bootstrap paired over the fields). Writes STEM.md and STEM.csv.",
        "windswarm conditions-table --study config/studies/conditions.yaml --record "
        "ours:full:results/eval/full/seed0.nc ... --out figures/conditions_table",
    ),
    "plot-conditions": (
        "figures/conditions.pdf from figures/conditions_table.csv: ratios to tracking only "
        "per condition with the paper's marked, and every method's error.",
        "windswarm plot-conditions --table figures/conditions_table.csv "
        "--out figures/conditions.pdf",
    ),
    "budget-table": (
        "The budget study's table: error and ratio to tracking only on the validation fields "
        "after each multiple of the default budget, with the updates read from each "
        "checkpoint's sidecar. Writes STEM.md and STEM.csv.",
        "windswarm budget-table --record full:1:results/studies/budget/eval/full/x1/seed0.nc "
        "tracking:0:results/studies/budget/eval/classical/tracking.nc --out figures/budget_table",
    ),
    "plot-budget": (
        "figures/budget.pdf from figures/budget_table.csv: validation error and ratio to "
        "tracking only against SAC updates (log axis), the paper's 5e6 updates marked.",
        "windswarm plot-budget --table figures/budget_table.csv --out figures/budget.pdf",
    ),
    "evaluate": (
        "Run the frozen evaluation protocol on one method and write its per-step, per-robot "
        "record as netCDF: the same test episodes (fields, starts, sensor noise) for every "
        "method. The method is a built-in classical controller, a model of "
        "windswarm.agents.registry with its --checkpoint, your own controller by import path "
        "(package.module:Class or file.py:Class; its class declares name, label and "
        "learned), or a checkpoint of your own network through --factory package.module:build.",
        "windswarm evaluate --config config/default.yaml --method "
        "code/examples/custom_controller.py:HalfObserver --out results/eval/half_observer.nc",
    ),
    "export-results": (
        "Write compact per-episode results of evaluation files: the robot-mean position error "
        "of every method, training seed and episode at the table times and over the episode "
        "(CSV), with the protocol they were evaluated under (protocol.json). A new method's "
        "row can then be estimated beside these without rerunning them "
        "(windswarm.evaluation.results.load_compact and combine). A study's records are keyed "
        "by its own dimensions: --key-attr COL=ATTR reads them from the files' attributes, "
        "--record KEY:...:PATH with --record-keys names them (the conditions and budget "
        "studies); --variables adds one CSV per recorded variable (e.g. "
        "compensation_magnitude, N) and --robots interior scores the 9 interior robots. "
        "Refuses to replace earlier results unless --overwrite.",
        "windswarm export-results --results results/eval/classical/*.nc "
        "results/eval/*/seed*.nc --out-dir runs/default/results",
    ),
    "check-reference": (
        "Compare fresh evaluations of the shipped checkpoints with the committed "
        "checkpoints/reference_eval.json, within the tolerance of "
        "windswarm.evaluation.reference, and write a report naming each checkpoint's status.",
        "windswarm check-reference --checkpoint-dir checkpoints --results "
        "results/eval/*/seed*.nc --report results/reference_check.md",
    ),
    "ship-checkpoints": (
        "Write checkpoints/SHA256SUMS and a new committed reference_eval.json (per-episode "
        "errors of each shipped checkpoint) from their evaluations. It replaces a committed "
        "reference, so it refuses without --write; --add only adds the checkpoints the "
        "reference does not list (newly shipped ones), keeping every committed entry and "
        "refusing while SHA256SUMS does not hold.",
        "windswarm ship-checkpoints --write --checkpoint-dir checkpoints "
        "--results results/eval/*/seed*.nc",
    ),
    "ablation-table": (
        "Write the ablation table (ablation_table.tex, .md and .csv: position error at the "
        "table times and over the episode, with 95 % CIs, one row per method) and "
        "paper_comparison.md (every cell next to the paper's Table I, and ratios to tracking "
        "only) from evaluation files that share one protocol.",
        "windswarm ablation-table --results results/eval/classical/*.nc "
        "results/eval/*/seed*.nc --out-dir figures",
    ),
    "plot-position-velocity-error": (
        "Plot Experiment 1 (the paper's Fig. 4): position and velocity error over time of the "
        "full model against tracking only, with 95 % CI bands.",
        "windswarm plot-position-velocity-error --results results/eval/full/seed*.nc "
        "results/eval/classical/tracking.nc --out figures/position_velocity_error.pdf",
    ),
    "plot-control-signal": (
        "Plot the control force magnitude of Experiment 1 (the paper's Fig. 5): the full "
        "model's total force and its tracking component against tracking only.",
        "windswarm plot-control-signal --results results/eval/full/seed*.nc "
        "results/eval/classical/tracking.nc --out figures/control_signal.pdf",
    ),
    "plot-sensitivity-k": (
        "Plot Experiment 2 (the paper's Fig. 6): position error over time of the full model "
        "trained and tested with k neighbours, one curve per k.",
        "windswarm plot-sensitivity-k --results results/eval/sensitivity_k/k*/seed*.nc "
        "--out figures/sensitivity_k.pdf",
    ),
    "plot-sensitivity-formation": (
        "Plot Experiment 2 (the paper's Fig. 7): heat map of the episode-mean position error "
        "of the full model trained with n_train robots and tested with n_test robots.",
        "windswarm plot-sensitivity-formation --results "
        "results/eval/sensitivity_n/train*/test*/seed*.nc --out figures/sensitivity_formation.pdf",
    ),
    "plot-ablation": (
        "Plot Experiment 3 (the paper's Fig. 8): (a) position error over time of the ablation "
        "methods with the classical controllers, log scale; (b) the episode-mean error of "
        "every evaluated method with its 95 % CI.",
        "windswarm plot-ablation --results results/eval/classical/*.nc "
        "results/eval/*/seed*.nc --out figures/ablation.pdf",
    ),
}


def command_help(name: str) -> dict:
    """Keyword arguments of ``argparse.ArgumentParser`` for command ``name``.

    Gives its ``prog`` ("windswarm <name>"), its description and an example line.
    """
    summary = COMMANDS[name][1] if name in COMMANDS else ""
    description, example = DETAILS.get(name, (summary, ""))
    return {
        "prog": f"windswarm {name}",
        "description": textwrap.fill(description, width=88),
        "epilog": f"example:\n  {example}" if example else None,
        "formatter_class": argparse.RawDescriptionHelpFormatter,
    }


def version() -> str:
    """``windswarm <version>`` and, in a git checkout, the commit."""
    try:
        text = f"windswarm {metadata.version('windswarm')}"
    except metadata.PackageNotFoundError:
        text = "windswarm (not installed)"
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{text} (commit {commit})" if commit else text


def _usage() -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {help_}" for name, (_, help_) in COMMANDS.items())
    return (
        "usage: windswarm <command> [options]\n"
        "       windswarm --version\n\n"
        f"commands:\n{rows}\n\n"
        "windswarm <command> --help describes a command and gives an example.\n"
    )


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``windswarm``: dispatch to the command's function."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if argv[0] in ("-V", "--version"):
        print(version())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"windswarm: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module, func = COMMANDS[name][0].split(":")
    # a parser that sets no prog of its own is still named after its command
    saved, sys.argv[0] = sys.argv[0], f"windswarm {name}"
    try:
        return int(getattr(importlib.import_module(module), func)(rest) or 0)
    except ModuleNotFoundError as exc:
        # the light install (pip install .) reads, verifies and fetches winds; the rest
        # needs the full set
        if (exc.name or "").split(".")[0] not in FULL_ONLY:
            raise
        print(
            f"windswarm {name}: needs {exc.name}, which the light install leaves out; "
            "install the full set with `pip install -r environment.txt`",
            file=sys.stderr,
        )
        return 1
    finally:
        sys.argv[0] = saved


if __name__ == "__main__":
    sys.exit(main())
