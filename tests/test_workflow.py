"""The Snakemake DAG: single targets plan only what they need; shipped models are reused."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
import yaml

from windswarm.config import PROJECT_ROOT, load_config, section
from windswarm.wind.config import WindConfig

DEFAULT = PROJECT_ROOT / "config" / "default.yaml"


def plan(workdir: Path, target: str, profile: Path = DEFAULT) -> dict[str, int]:
    """Rule -> job count of ``snakemake -n <target>`` run in ``workdir``."""
    snakemake = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    cmd = [*snakemake.split(), "-n", "--snakefile", str(PROJECT_ROOT / "Snakefile"),
           "--directory", str(workdir), f"--configfile={profile}", target]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    table = out.stdout.split("Job stats:", 1)[1].split("\n\n", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


@pytest.fixture
def workdir(tmp_path):
    """A fresh working directory holding the committed wind manifests (release 2's and
    those of the releases the studies add, wind_data/authors), as a clean clone."""
    for folder in ("wind_data", "wind_data/authors"):
        (tmp_path / folder).mkdir()
        for name in ("index.csv", "SHA256SUMS"):
            shutil.copy(PROJECT_ROOT / folder / name, tmp_path / folder / name)
    return tmp_path


def test_ablation_figure_plans_only_its_own_jobs(workdir):
    jobs = plan(workdir, "figures/ablation.pdf")
    jobs.pop("total")
    # beyond the paper's rows: the tuned estimators at the paper's noise and the learned drag
    # predictor with its no-neighbour ablation (3 seeds each, from one supervised data set)
    assert set(jobs) == {"generate_wind", "verify_wind_field", "train_agent",
                         "evaluate_agent", "evaluate_classical", "plot_ablation",
                         "evaluate_baselines", "collect_drag_predictor_data",
                         "train_drag_predictor", "evaluate_drag_predictor"}  # fmt: skip
    assert jobs["plot_ablation"] == jobs["evaluate_baselines"] == 1
    assert jobs["train_agent"] == jobs["evaluate_agent"] == 18  # 5 x 3 seeds + 3 variants
    assert jobs["evaluate_classical"] == 3
    assert jobs["train_drag_predictor"] == 6 and jobs["collect_drag_predictor_data"] == 1
    assert jobs["evaluate_drag_predictor"] == 1


def test_shipped_checkpoints_are_evaluated_not_retrained(workdir):
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    jobs = plan(workdir, "figures/ablation.pdf")
    wind = section(load_config(DEFAULT), "wind", WindConfig)
    # only the 10 test winds are regenerated and checked against the committed index
    assert jobs.get("generate_wind") == jobs.get("verify_wind_field") == len(wind.test_ids())
    assert "train_agent" not in jobs and "check_wind_index" not in jobs
    assert jobs["evaluate_agent"] == 18


def test_conditions_figure_trains_each_condition_and_its_own_baseline(workdir):
    jobs = plan(workdir, "figures/conditions.pdf")
    # release 2: 10 trained conditions x the full model + 8 x the Base MLP (sum and layers
    # change only the graph), and 'ours' for both: the study's common protocol (all 50 train
    # fields) differs from the default profile's validation split, so its baseline is its
    # own; 'interior' rescores it. Release authors-1 (workflow.study_winds): ours (2 seeds),
    # noise, pressure, noise + pressure and all as-run (2 seeds) x both models
    assert jobs["train_condition"] == jobs["evaluate_condition"] == 20 + 14
    assert "train_agent" not in jobs and "evaluate_agent" not in jobs
    assert jobs["evaluate_classical"] == 2  # tracking only and the observer, as in the default
    # the 6 release-2 conditions with a new simulator, and the 5 of the authors' winds
    assert jobs["evaluate_condition_classical"] == 2 * (6 + 5)
    assert jobs["evaluate_condition_baselines"] == 4 * 5  # the section-1 baselines there
    assert jobs["generate_study_wind"] == 60 and jobs["verify_study_wind_field"] == 60
    assert jobs["study_profile_condition"] == 11 + 5


def test_budget_figure_runs_one_training_per_model_with_snapshots(workdir):
    jobs = plan(workdir, "figures/budget.pdf")
    # one run per model and seed (2 each) to 16x, scored at 1, 2, 4, 8 and 16x
    assert jobs["train_budget_full"] == jobs["train_budget_mlp_base"] == 2
    assert jobs["evaluate_budget"] == 2 * 2 * 5
    assert jobs["evaluate_budget_classical"] == 2
    assert "train_agent" not in jobs


def test_shipped_study_checkpoints_are_evaluated_not_retrained(workdir):
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    jobs = plan(workdir, "figures/conditions.pdf")
    assert "train_condition" not in jobs and "train_agent" not in jobs
    assert jobs["evaluate_condition"] == 20 + 14  # release 2 and the authors' winds
    jobs = plan(workdir, "figures/budget.pdf")
    assert not any(rule.startswith("train_budget") for rule in jobs)
    assert jobs["evaluate_budget"] == 2 * 2 * 5


def test_all_is_the_paper_and_the_studies_have_their_own_target(workdir):
    shutil.copytree(PROJECT_ROOT / "checkpoints", workdir / "checkpoints")
    paper = plan(workdir, "all")
    assert not any("condition" in rule or "budget" in rule for rule in paper)
    assert paper["check_reference"] == 1 and "check_reference_studies" not in paper
    studies = plan(workdir, "studies")
    assert studies["check_reference_studies"] == 1 and "check_reference" not in studies
    assert studies["make_conditions_table"] == studies["make_budget_table"] == 1
    assert not any(rule.startswith("train") for rule in studies)


# ---- the workflow runs from any path (issue 26, item 6)

TINY = {
    "profile": "tiny",
    "seed": 0,
    "device": "cpu",
    "results_dir": "results/tiny",
    # 3 fields of 32 x 32 (8.5 s), as tests/conftest.py's: 1 test field, 2 train fields
    "wind": {"n_fields": 3, "n_test": 1, "sim_grid": 32, "store_grid": 32, "spinup": 1.0,
             "window": 8.0, "margin": 0.5, "steps_per_frame": 8},
    "swarm": {"n": 4, "k": 3, "episode_steps": 20},
    "train": {"total_timesteps": 160, "num_envs": 4, "learning_starts": 80, "batch_size": 8,
              "update_ratio": 0.25, "log_every": 80, "checkpoint_every": 80, "eval_every": 0,
              "val_fields": 1},
    "evaluation": {"episodes": 2, "batch_envs": 2, "n": 4, "k": 3, "bootstrap_reps": 100,
                   "table_times": [0, 1], "k_values": [3], "n_values": [4]},
    "workflow": {"studies": [], "train_seeds": [0], "extra_seeds": [0],
                 "sensitivity_seeds": [0]},
}  # fmt: skip


def test_one_rule_of_each_stage_runs_from_a_path_with_a_space_and_an_accent(tmp_path):
    # before: {params.config} and the paths were unquoted, so no generate, train or
    # evaluate rule ran from such a clone (the dry run passed)
    clone = tmp_path / "my clone é"
    clone.mkdir()
    shutil.copy(PROJECT_ROOT / "Snakefile", clone / "Snakefile")
    for folder in ("rules", "config", "report"):
        shutil.copytree(PROJECT_ROOT / folder, clone / folder)
    # the winds and checkpoints at absolute paths with the space: every rule's inputs and
    # outputs carry it, not only the profile's path
    profile = {
        **TINY,
        "wind_dir": str(clone / "wind data"),
        "checkpoint_dir": str(clone / "ckpt s"),
    }
    config = clone / "config" / "tiny profile.yaml"
    config.write_text(yaml.safe_dump(profile))
    targets = [
        "figures/wind_spectra.pdf",  # wind: generate, index, verify; figures: a plot
        "figures/scenario.pdf",  # swarm: the simulator's figure
        str(clone / "ckpt s" / "full" / "seed0.pt"),  # training
        "results/tiny/eval/classical/tracking.nc",  # evaluation: classical
        "results/tiny/eval/full/seed0.nc",  # evaluation: the trained model
    ]
    snakemake = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    cmd = [*snakemake.split(), "--cores", "2", f"--configfile={config}", "--", *targets]
    run = subprocess.run(cmd, cwd=clone, capture_output=True, text=True, timeout=1200)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    for target in targets:
        assert Path(clone, target).stat().st_size > 0, target
    stats = (run.stdout + run.stderr).split("Job stats:", 1)[1].split("\n\n", 1)[0]
    jobs = {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", stats, re.M)}
    assert jobs["generate_wind"] == 3 and jobs["train_agent"] == 1
    assert jobs["evaluate_agent"] == jobs["evaluate_classical"] == jobs["plot_scenario"] == 1
    with xr.open_dataset(clone / "results/tiny/eval/full/seed0.nc") as ds:
        assert ds.attrs["checkpoint"] == str(clone / "ckpt s" / "full" / "seed0.pt")
